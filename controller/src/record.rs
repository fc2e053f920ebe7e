//! Recording a run: `vpt run --record DIR` (and `vpt sim --record DIR`) keeps what the loop saw
//! and did, so that a drive on the vehicle becomes test data and can be replayed.
//!
//! A recording folder holds
//! - `NNNNN.png`: each camera frame, lossless, in the order taken (a frame that failed to read
//!   has no image);
//! - `camera.ron`: the camera description the run used (see [`crate::sidecar`]), so that `vpt
//!   run --frames DIR`, `vpt frame` and `vpt frames` measure it through the same camera;
//! - `run.csv`: one row per frame (columns in [`CSV_HEADER`]): time, the lane measurement, the
//!   controller's CTE, the command, the stop request, the CAN frame and the stage timings. Values
//!   the frame did not have (a lost lane's EOD, a bad frame's everything) are empty, not zero;
//!   numbers are written in full (Rust's shortest round-trip form), so a replay can be compared
//!   exactly;
//! - `run.mcap`: the same as an MCAP file (crate `mcap`; the format Foxglove Studio and ROS 2
//!   tools read) with JSON messages on four channels, each with a JSON schema: `/camera/image`
//!   (`foxglove.CompressedImage`, PNG), `/lane` (`vpt.LaneMeasurement`), `/control`
//!   (`vpt.Control`) and `/can` (`vpt.CanFrame`, including the final safe frame).
//!
//! Writing happens on a thread of its own behind a bounded queue, so a slow disk never stretches
//! the control period: a frame that finds the queue full is dropped from the recording and
//! counted, never waited for.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use base64::Engine as _;
use lane_vision::image::Rgb;
use lane_vision::LaneMeasurement;

use crate::can::CanFrame;
use crate::plugins::{Pose, ReferencePath};
use crate::run::{FrameRecord, FrameSource};

/// The columns of `run.csv`.
pub const CSV_HEADER: &str = "frame,time_s,bad,lost,eod_m,eoa_deg,curvature_per_m,windows_seen,\
windows_total,confidence,cte,command_deg,stopping,can,read_ms,vision_ms,control_ms,error";

/// Frames the writer thread may lag behind the loop before frames are dropped (about 3 s at
/// 20 Hz).
const QUEUE_FRAMES: usize = 64;

/// What a recording wrote, and what it lost.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordStats {
    /// Frames written (rows in `run.csv`).
    pub frames: u64,
    /// Frames dropped because the writer was behind.
    pub dropped: u64,
    /// Writes that failed (a full disk); the first error's text.
    pub write_errors: u64,
    /// The first failed write, when one failed.
    pub first_error: Option<String>,
}

impl RecordStats {
    /// The summary line, `recorded N frames to DIR (dropped D, write errors E: ...)`.
    pub fn report(&self, dir: &Path) -> String {
        let mut s = format!(
            "recorded {} frames to {} (dropped {}, write errors {})",
            self.frames,
            dir.display(),
            self.dropped,
            self.write_errors
        );
        if let Some(e) = &self.first_error {
            s.push_str(&format!(": {e}"));
        }
        s
    }
}

/// One frame on its way to the writer thread.
struct FrameItem {
    index: u64,
    wall_ns: u64,
    time_s: f64,
    image: Option<Rgb>,
    error: Option<String>,
    record: FrameRecord,
    can: Option<CanFrame>,
    read_s: f64,
}

enum Item {
    Frame(Box<FrameItem>),
    /// A CAN frame after the last camera frame (the final safe frame).
    Can(CanFrame, u64),
}

/// Refuses `dir` unless it is absent or an empty folder: frames and their `camera.ron`
/// written into a folder of other files (by `what`: "a recording", "vpt synth") would mix with
/// them and replace their camera.
///
/// # Errors
/// The folder's name and why.
pub fn ensure_new_or_empty(dir: &Path, what: &str) -> Result<(), String> {
    if dir.exists() {
        let mut entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        if entries.next().is_some() {
            return Err(format!(
                "{}: the folder is not empty; {what} needs a new or empty one",
                dir.display()
            ));
        }
    }
    Ok(())
}

/// A frame source that records what passes through it (wrap the run's source in one).
pub struct Recording<'a> {
    inner: &'a mut dyn FrameSource,
    tx: Option<SyncSender<Item>>,
    writer: Option<JoinHandle<RecordStats>>,
    dir: PathBuf,
    taken: Option<(Result<Rgb, String>, u64, f64, f64)>,
    can: Option<CanFrame>,
    index: u64,
    t0: Option<Instant>,
    dropped: u64,
}

fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

impl<'a> Recording<'a> {
    /// Starts recording `inner`'s frames into `dir` (created; it must be empty or new), with
    /// `camera_ron` (the camera description's text) as its `camera.ron`.
    ///
    /// # Errors
    /// A folder that holds files already, or one that cannot be created or written.
    pub fn start(
        inner: &'a mut dyn FrameSource,
        dir: &Path,
        camera_ron: &str,
    ) -> Result<Self, String> {
        let at = |e: std::io::Error| format!("{}: {e}", dir.display());
        ensure_new_or_empty(dir, "a recording")?;
        std::fs::create_dir_all(dir).map_err(at)?;
        crate::sidecar::write(dir, camera_ron)?;
        let csv = File::create(dir.join("run.csv")).map_err(at)?;
        let mcap_file = File::create(dir.join("run.mcap")).map_err(at)?;
        let writer =
            Writer::new(dir, csv, mcap_file).map_err(|e| format!("{}: {e}", dir.display()))?;
        let (tx, rx) = mpsc::sync_channel(QUEUE_FRAMES);
        let handle = std::thread::Builder::new()
            .name("vpt-record".into())
            .spawn(move || writer.run(rx))
            .map_err(at)?;
        Ok(Self {
            inner,
            tx: Some(tx),
            writer: Some(handle),
            dir: dir.to_path_buf(),
            taken: None,
            can: None,
            index: 0,
            t0: None,
            dropped: 0,
        })
    }

    fn push(&mut self, item: Item) {
        let Some(tx) = &self.tx else { return };
        match tx.try_send(item) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => self.dropped += 1,
            Err(TrySendError::Disconnected(_)) => {
                // The writer ended (it panicked): nothing more can be recorded.
                self.dropped += 1;
                self.tx = None;
            }
        }
    }

    /// Ends the recording: the writer drains its queue, finishes the MCAP file and reports.
    pub fn finish(mut self) -> RecordStats {
        if let Some(can) = self.can.take() {
            let index = self.index;
            self.push(Item::Can(can, index));
        }
        self.tx = None;
        let mut stats = self
            .writer
            .take()
            .and_then(|h| h.join().ok())
            .unwrap_or_else(|| RecordStats {
                write_errors: 1,
                first_error: Some("the recording's writer thread panicked".into()),
                ..RecordStats::default()
            });
        stats.dropped += self.dropped;
        stats
    }

    /// The recording's folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl FrameSource for Recording<'_> {
    fn next_frame(&mut self) -> Option<Result<Rgb, String>> {
        let start = Instant::now();
        let t0 = *self.t0.get_or_insert(start);
        let wall = wall_ns();
        let frame = self.inner.next_frame()?;
        let read_s = start.elapsed().as_secs_f64();
        self.taken = Some((frame.clone(), wall, (start - t0).as_secs_f64(), read_s));
        Some(frame)
    }

    /// Not passed on: a recording keeps whole frames, so a simulated source behind it draws
    /// every pixel (told nothing, it draws them all), not only those the pipeline reads.
    fn reads(&mut self, view: &lane_vision::ipm::BirdsEye) {
        let _ = view;
    }

    fn pose(&self) -> Option<Pose> {
        self.inner.pose()
    }

    fn path(&self) -> Option<&ReferencePath> {
        self.inner.path()
    }

    fn ideal_lane(&self) -> Option<LaneMeasurement> {
        self.inner.ideal_lane()
    }

    fn observe(&mut self, record: &FrameRecord) {
        self.inner.observe(record);
        let Some((frame, wall_ns, time_s, read_s)) = self.taken.take() else {
            return;
        };
        let (image, error) = match frame {
            Ok(img) => (Some(img), None),
            Err(e) => (None, Some(e)),
        };
        let item = FrameItem {
            index: self.index,
            wall_ns,
            time_s,
            image,
            error,
            record: *record,
            can: self.can.take(),
            read_s,
        };
        self.index += 1;
        self.push(Item::Frame(Box::new(item)));
    }

    fn sent(&mut self, frame: &CanFrame) {
        self.inner.sent(frame);
        self.can = Some(frame.clone());
    }
}

/// The channels of `run.mcap`.
struct Channels {
    image: u16,
    lane: u16,
    control: u16,
    can: u16,
}

/// The writer thread's files.
struct Writer {
    dir: PathBuf,
    csv: BufWriter<File>,
    mcap: mcap::Writer<BufWriter<File>>,
    channels: Channels,
    sequence: u32,
    stats: RecordStats,
    last_wall_ns: u64,
}

const IMAGE_SCHEMA: &str = r#"{"title":"foxglove.CompressedImage","type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"frame_id":{"type":"string"},"data":{"type":"string","contentEncoding":"base64"},"format":{"type":"string"}}}"#;
const LANE_SCHEMA: &str = r#"{"title":"vpt.LaneMeasurement","type":"object","properties":{"frame":{"type":"integer"},"lost":{"type":"boolean"},"eod_m":{"type":"number"},"eoa_deg":{"type":"number"},"curvature_per_m":{"type":"number"},"windows_seen":{"type":"integer"},"windows_total":{"type":"integer"},"residual_m":{"type":"number"},"confidence":{"type":"number","description":"share of the windows that saw the line and agree with its fit, 0..=1"}}}"#;
const CONTROL_SCHEMA: &str = r#"{"title":"vpt.Control","type":"object","properties":{"frame":{"type":"integer"},"bad":{"type":"boolean"},"cte":{"type":["number","null"]},"command_deg":{"type":"number","description":"road-wheel angle, degrees, > 0 left"},"stopping":{"type":"boolean"},"read_ms":{"type":"number"},"vision_ms":{"type":"number"},"control_ms":{"type":"number"}}}"#;
const CAN_SCHEMA: &str = r#"{"title":"vpt.CanFrame","type":"object","properties":{"frame":{"type":"integer"},"id":{"type":"integer"},"extended":{"type":"boolean"},"data":{"type":"string","description":"the data bytes in hexadecimal"},"text":{"type":"string","description":"candump's ID#DATA"}}}"#;

/// A number for the CSV, empty when there is none or it is not finite.
fn num(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map_or_else(String::new, |x| x.to_string())
}

/// A finite number for JSON (NaN and infinities have no JSON form), else null.
pub(crate) fn json_num(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
}

impl Writer {
    fn new(dir: &Path, csv: File, mcap_file: File) -> Result<Self, String> {
        let mut csv = BufWriter::new(csv);
        writeln!(csv, "{CSV_HEADER}").map_err(|e| e.to_string())?;
        let opts = mcap::WriteOptions::new()
            .profile("")
            .library(concat!("vpt ", env!("CARGO_PKG_VERSION")));
        let mut mcap = opts
            .create(BufWriter::new(mcap_file))
            .map_err(|e| e.to_string())?;
        let mut channel = |schema: &str, topic: &str| -> Result<u16, String> {
            let name = serde_json::from_str::<serde_json::Value>(schema)
                .ok()
                .and_then(|v| v["title"].as_str().map(str::to_string))
                .unwrap_or_default();
            let id = mcap
                .add_schema(&name, "jsonschema", schema.as_bytes())
                .map_err(|e| e.to_string())?;
            mcap.add_channel(id, topic, "json", &BTreeMap::new())
                .map_err(|e| e.to_string())
        };
        let channels = Channels {
            image: channel(IMAGE_SCHEMA, "/camera/image")?,
            lane: channel(LANE_SCHEMA, "/lane")?,
            control: channel(CONTROL_SCHEMA, "/control")?,
            can: channel(CAN_SCHEMA, "/can")?,
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            csv,
            mcap,
            channels,
            sequence: 0,
            stats: RecordStats::default(),
            last_wall_ns: 0,
        })
    }

    fn failed(&mut self, what: String) {
        self.stats.write_errors += 1;
        self.stats.first_error.get_or_insert(what);
    }

    fn message(&mut self, channel: u16, wall_ns: u64, value: &serde_json::Value) {
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: wall_ns,
            publish_time: wall_ns,
        };
        let data = value.to_string();
        if let Err(e) = self.mcap.write_to_known_channel(&header, data.as_bytes()) {
            self.failed(format!("run.mcap: {e}"));
        }
    }

    fn can_message(&mut self, frame: u64, can: &CanFrame, wall_ns: u64) {
        let hex: String = can.data.iter().map(|b| format!("{b:02X}")).collect();
        let value = serde_json::json!({
            "frame": frame,
            "id": can.id,
            "extended": can.extended,
            "data": hex,
            "text": can.to_string(),
        });
        self.message(self.channels.can, wall_ns, &value);
    }

    fn frame(&mut self, f: FrameItem) {
        let png = f.image.as_ref().map(|img| {
            let mut bytes = Vec::new();
            let enc = image::codecs::png::PngEncoder::new_with_quality(
                &mut bytes,
                image::codecs::png::CompressionType::Fast,
                image::codecs::png::FilterType::Adaptive,
            );
            image::ImageEncoder::write_image(
                enc,
                &img.data,
                img.width as u32,
                img.height as u32,
                image::ExtendedColorType::Rgb8,
            )
            .map(|()| bytes)
        });
        match png {
            Some(Ok(bytes)) => {
                let path = self.dir.join(format!("{:05}.png", f.index));
                if let Err(e) = std::fs::write(&path, &bytes) {
                    self.failed(format!("{}: {e}", path.display()));
                }
                let value = serde_json::json!({
                    "timestamp": {"sec": f.wall_ns / 1_000_000_000, "nsec": f.wall_ns % 1_000_000_000},
                    "frame_id": "camera",
                    "data": base64::engine::general_purpose::STANDARD.encode(&bytes),
                    "format": "png",
                });
                self.message(self.channels.image, f.wall_ns, &value);
            }
            Some(Err(e)) => self.failed(format!("frame {}: {e}", f.index)),
            None => {}
        }
        let r = &f.record;
        let m = r.measurement;
        let seen = m.filter(|m| !m.lost);
        if let Some(m) = m {
            let value = serde_json::json!({
                "frame": f.index,
                "lost": m.lost,
                "eod_m": json_num(m.eod_m),
                "eoa_deg": json_num(m.eoa_deg),
                "curvature_per_m": json_num(m.curvature_per_m),
                "windows_seen": m.windows_seen,
                "windows_total": m.windows_total,
                "residual_m": json_num(m.residual_m),
                "confidence": json_num(m.confidence),
            });
            self.message(self.channels.lane, f.wall_ns, &value);
        }
        let control = serde_json::json!({
            "frame": f.index,
            "bad": m.is_none(),
            "cte": r.cte.map_or(serde_json::Value::Null, json_num),
            "command_deg": json_num(r.command_deg),
            "stopping": r.stopping,
            "read_ms": json_num(f.read_s * 1e3),
            "vision_ms": json_num(r.vision_s * 1e3),
            "control_ms": json_num(r.control_s * 1e3),
        });
        self.message(self.channels.control, f.wall_ns, &control);
        if let Some(can) = &f.can {
            self.can_message(f.index, can, f.wall_ns);
        }
        let error = f
            .error
            .as_deref()
            .map(|e| format!("\"{}\"", e.replace('"', "'")))
            .unwrap_or_default();
        let row = format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            f.index,
            f.time_s,
            u8::from(m.is_none()),
            m.map_or(String::new(), |m| u8::from(m.lost).to_string()),
            num(seen.map(|m| m.eod_m)),
            num(seen.map(|m| m.eoa_deg)),
            num(seen.map(|m| m.curvature_per_m)),
            m.map_or(String::new(), |m| m.windows_seen.to_string()),
            m.map_or(String::new(), |m| m.windows_total.to_string()),
            num(m.map(|m| m.confidence)),
            num(r.cte),
            num(Some(r.command_deg)),
            u8::from(r.stopping),
            f.can.as_ref().map_or(String::new(), ToString::to_string),
            num(Some(f.read_s * 1e3)),
            num(Some(r.vision_s * 1e3)),
            num(Some(r.control_s * 1e3)),
            error,
        );
        if let Err(e) = writeln!(self.csv, "{row}") {
            self.failed(format!("run.csv: {e}"));
        }
        self.last_wall_ns = f.wall_ns;
        self.stats.frames += 1;
    }

    fn run(mut self, rx: Receiver<Item>) -> RecordStats {
        for item in rx {
            match item {
                Item::Frame(f) => self.frame(*f),
                Item::Can(can, frame) => {
                    let wall = wall_ns().max(self.last_wall_ns);
                    self.can_message(frame, &can, wall);
                }
            }
        }
        if let Err(e) = self.csv.flush() {
            self.failed(format!("run.csv: {e}"));
        }
        if let Err(e) = self.mcap.finish() {
            self.failed(format!("run.mcap: {e}"));
        }
        self.stats
    }
}
