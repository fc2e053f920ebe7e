//! Where steering frames go: SocketCAN on the vehicle, a candump log file, or memory in tests.
//!
//! A failed send (buffer full, bus off, interface down) is retried until the frame's deadline,
//! counted, and returned as an error; nothing here panics.

use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use super::CanFrame;

/// Why a frame was not sent.
#[derive(Debug, thiserror::Error)]
pub enum SinkError {
    /// The interface does not exist or cannot be opened.
    #[error("no CAN interface {iface}: {source}")]
    NoInterface {
        /// Interface name (`can0`).
        iface: String,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// The frame could not be written before its deadline.
    #[error("CAN send failed after {attempts} attempts: {source}")]
    Send {
        /// How many times it was tried.
        attempts: u32,
        /// The last reason.
        #[source]
        source: std::io::Error,
    },
}

/// Counters of a sink's sends, for the run's summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SendStats {
    /// Frames written.
    pub sent: u64,
    /// Extra attempts made for frames that failed at first.
    pub retries: u64,
    /// Frames given up at their deadline.
    pub failed: u64,
}

/// A destination for CAN frames.
pub trait CanSink {
    /// One attempt to write `frame`.
    ///
    /// # Errors
    /// The operating system's reason.
    fn try_send(&mut self, frame: &CanFrame) -> std::io::Result<()>;

    /// Flushes buffered frames (log files).
    ///
    /// # Errors
    /// The operating system's reason.
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// Sends `frame`, retrying until `deadline`, and counts what happened in `stats`.
///
/// # Errors
/// [`SinkError::Send`] with the last reason when the deadline passed.
pub fn send_within(
    sink: &mut dyn CanSink,
    frame: &CanFrame,
    deadline: Duration,
    stats: &mut SendStats,
) -> Result<(), SinkError> {
    let start = Instant::now();
    let mut attempts = 0u32;
    loop {
        attempts += 1;
        match sink.try_send(frame) {
            Ok(()) => {
                stats.sent += 1;
                stats.retries += u64::from(attempts - 1);
                return Ok(());
            }
            Err(e) => {
                if !transient(&e) || start.elapsed() >= deadline {
                    stats.failed += 1;
                    stats.retries += u64::from(attempts - 1);
                    return Err(SinkError::Send {
                        attempts,
                        source: e,
                    });
                }
                // A full transmit queue drains in well under a millisecond at 500 kbit/s.
                std::thread::sleep(Duration::from_micros(200));
            }
        }
    }
}

/// Whether a failed send may succeed if tried again within the period: a full transmit queue
/// (`EAGAIN`, `ENOBUFS`) or an interrupted call. A full disk, a closed pipe or an interface
/// that is down fails the frame at once, so that the loop keeps its rate.
fn transient(e: &std::io::Error) -> bool {
    const ENOBUFS: i32 = 105;
    matches!(
        e.kind(),
        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted
    ) || e.raw_os_error() == Some(ENOBUFS)
}

/// Keeps frames in memory (tests, the simulator).
#[derive(Debug, Default, Clone)]
pub struct MemorySink {
    /// Frames in send order.
    pub frames: Vec<CanFrame>,
    /// Fail this many attempts before accepting (for testing retries).
    pub fail_next: u32,
}

impl CanSink for MemorySink {
    fn try_send(&mut self, frame: &CanFrame) -> std::io::Result<()> {
        if self.fail_next > 0 {
            self.fail_next -= 1;
            return Err(std::io::Error::new(
                std::io::ErrorKind::WouldBlock,
                "transmit buffer full",
            ));
        }
        self.frames.push(frame.clone());
        Ok(())
    }
}

/// Writes frames in the text format of can-utils' `candump -l`:
/// `(1436509052.249713) can0 2E4#81FA24008D000000`, readable by `canplayer` and `log2asc`.
///
/// Each frame is one write of its whole line, flushed, so a frame counts as sent only once the
/// operating system took it: a full disk or a closed pipe fails that frame (and is counted),
/// and at most the failing frame's line is lost or cut.
#[derive(Debug)]
pub struct CandumpLog<W: Write> {
    out: W,
    iface: String,
    line: String,
}

impl CandumpLog<std::fs::File> {
    /// Creates (truncates) the log file at `path`; frames are logged as sent on `iface`.
    ///
    /// # Errors
    /// When the file cannot be created.
    pub fn create(path: &Path, iface: &str) -> std::io::Result<Self> {
        Ok(Self::new(std::fs::File::create(path)?, iface))
    }
}

impl<W: Write> CandumpLog<W> {
    /// A log over any writer.
    pub fn new(out: W, iface: &str) -> Self {
        Self {
            out,
            iface: iface.to_string(),
            line: String::with_capacity(64),
        }
    }

    /// The writer, for tests.
    pub fn into_inner(self) -> W {
        self.out
    }
}

impl<W: Write> CanSink for CandumpLog<W> {
    fn try_send(&mut self, frame: &CanFrame) -> std::io::Result<()> {
        let t = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default();
        use std::fmt::Write as _;
        self.line.clear();
        let _ = writeln!(
            self.line,
            "({}.{:06}) {} {frame}",
            t.as_secs(),
            t.subsec_micros(),
            self.iface
        );
        self.out.write_all(self.line.as_bytes())?;
        self.out.flush()
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }
}

/// A Linux SocketCAN raw socket (crate `socketcan`).
pub struct SocketCanSink {
    socket: socketcan::CanSocket,
}

impl std::fmt::Debug for SocketCanSink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SocketCanSink")
    }
}

impl SocketCanSink {
    /// Opens `iface` (`can0`, `vcan0`) for writing, non-blocking so that a full queue is an
    /// error to retry rather than a stall of the control loop.
    ///
    /// # Errors
    /// [`SinkError::NoInterface`] with the operating system's reason.
    pub fn open(iface: &str) -> Result<Self, SinkError> {
        use socketcan::Socket;
        let no = |source| SinkError::NoInterface {
            iface: iface.to_string(),
            source,
        };
        let socket = socketcan::CanSocket::open(iface).map_err(no)?;
        socket.set_nonblocking(true).map_err(no)?;
        Ok(Self { socket })
    }
}

impl CanSink for SocketCanSink {
    fn try_send(&mut self, frame: &CanFrame) -> std::io::Result<()> {
        use socketcan::{EmbeddedFrame, ExtendedId, Id, Socket, StandardId};
        let invalid =
            |m: &str| std::io::Error::new(std::io::ErrorKind::InvalidInput, m.to_string());
        let id: Id = if frame.extended {
            ExtendedId::new(frame.id)
                .map(Id::Extended)
                .ok_or_else(|| invalid("extended identifier out of range"))?
        } else {
            u16::try_from(frame.id)
                .ok()
                .and_then(StandardId::new)
                .map(Id::Standard)
                .ok_or_else(|| invalid("standard identifier out of range"))?
        };
        let f = socketcan::CanFrame::new(id, &frame.data)
            .ok_or_else(|| invalid("more than 8 data bytes"))?;
        self.socket.write_frame(&f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> CanFrame {
        CanFrame {
            id: 0x2E4,
            extended: false,
            data: vec![0x81, 0xFA, 0x24, 0, 0x8D, 0, 0, 0],
        }
    }

    #[test]
    fn retries_until_accepted_and_counts() {
        let mut sink = MemorySink {
            fail_next: 3,
            ..MemorySink::default()
        };
        let mut stats = SendStats::default();
        send_within(&mut sink, &frame(), Duration::from_millis(50), &mut stats)
            .expect("sent after retries");
        assert_eq!(
            stats,
            SendStats {
                sent: 1,
                retries: 3,
                failed: 0
            }
        );
        assert_eq!(sink.frames.len(), 1);
    }

    #[test]
    fn gives_up_at_the_deadline() {
        let mut sink = MemorySink {
            fail_next: u32::MAX,
            ..MemorySink::default()
        };
        let mut stats = SendStats::default();
        let e = send_within(&mut sink, &frame(), Duration::from_millis(5), &mut stats)
            .expect_err("deadline");
        assert!(e.to_string().starts_with("CAN send failed after"), "{e}");
        assert_eq!(stats.failed, 1);
        assert!(stats.retries >= 1);
    }

    #[test]
    fn candump_log_lines() {
        let mut log = CandumpLog::new(Vec::new(), "can0");
        log.try_send(&frame()).expect("writes");
        let text = String::from_utf8(log.into_inner()).expect("utf-8");
        let (stamp, rest) = text.trim().split_once(' ').expect("two fields");
        assert!(
            stamp.starts_with('(') && stamp.ends_with(')') && stamp.contains('.'),
            "{stamp}"
        );
        assert_eq!(rest, "can0 2E4#81FA24008D000000");
    }

    #[test]
    fn missing_interface_is_named() {
        // This machine's kernel has no CAN support: opening any interface fails clearly.
        match SocketCanSink::open("can0") {
            Err(e) => assert!(e.to_string().starts_with("no CAN interface can0: "), "{e}"),
            Ok(_) => eprintln!("can0 exists here; the error path is not exercised"),
        }
    }
}
