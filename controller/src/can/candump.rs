//! Frames in the text that can-utils write, one per line, as cantools' `decode` reads them:
//!
//! - `candump -l` files and `candump -L` output: `(1436509052.249713) can0 2E4#81FA24008D000000`
//!   (a trailing `R` or `T` direction mark is allowed);
//! - candump's default output, with or without a timestamp (`-t a|d|z|A`), `-a`'s ASCII column
//!   or `-x`'s direction columns: `  can0  2E4   [8]  81 FA 24 00 8D 00 00 00`;
//! - cansend's `ID#DATA` alone.
//!
//! Identifiers of 3 hex digits are standard, of 8 extended, as candump writes them. Remote,
//! CAN FD and error frames are recognised and set aside with the reason. Hand-written: the
//! formats are a few fixed columns, and `socketcan`'s own parser reads only `ID#DATA`.

use super::{CanError, CanFrame, CAN_ERR_FLAG};

/// A frame read from a line, with what candump wrote around it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoggedFrame {
    /// The timestamp as written, without its parentheses.
    pub timestamp: Option<String>,
    /// The interface (`can0`), when the line names one.
    pub iface: Option<String>,
    /// The frame.
    pub frame: CanFrame,
}

/// What a line of candump text holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Line {
    /// A data frame.
    Frame(LoggedFrame),
    /// A frame that carries nothing to decode (remote, CAN FD, error frame), and which.
    SetAside(String),
    /// Not a frame: a blank line, a comment, anything else.
    Other,
}

fn is_hex(t: &str) -> bool {
    !t.is_empty() && t.bytes().all(|b| b.is_ascii_hexdigit())
}

/// The identifier column of candump's default format: 3 hex digits standard, 8 extended.
fn identifier(t: &str, line: &str) -> Result<Result<(u32, bool), String>, CanError> {
    let bad = |why: &str| CanError::Frame(format!("'{}': {why}", line.trim()));
    if !is_hex(t) || !(t.len() == 3 || t.len() == 8) {
        return Err(bad(
            "the identifier must be 3 hex digits (standard) or 8 (extended)",
        ));
    }
    let id = u32::from_str_radix(t, 16).map_err(|_| bad("the identifier is not hexadecimal"))?;
    let extended = t.len() == 8;
    if extended && id & CAN_ERR_FLAG != 0 {
        return Ok(Err("an error frame".into()));
    }
    if (extended && id > 0x1FFF_FFFF) || (!extended && id > 0x7FF) {
        return Err(bad("the identifier is out of range"));
    }
    Ok(Ok((id, extended)))
}

/// Reads one line of candump text.
///
/// # Errors
/// A line shaped like a frame (an `ID#DATA` column, or a `[length]` column) whose frame is
/// malformed, with the reason.
pub fn parse_line(line: &str) -> Result<Line, CanError> {
    let text = line.trim();
    // The timestamp: `(1436509052.249713)`, or `(2020-12-19 12:04:45.485261)` with `-tA`.
    let (timestamp, rest) = match text.strip_prefix('(') {
        Some(after) => match after.split_once(')') {
            Some((ts, rest)) => (Some(ts.to_string()), rest),
            None => return Ok(Line::Other),
        },
        None => (None, text),
    };
    let words: Vec<&str> = rest.split_whitespace().collect();
    // The log format: [iface] ID#DATA [R|T].
    let log = match words.as_slice() {
        [frame] if frame.contains('#') => Some((None, *frame)),
        [iface, frame] if frame.contains('#') => Some((Some(*iface), *frame)),
        [iface, frame, "R" | "T"] if frame.contains('#') => Some((Some(*iface), *frame)),
        _ => None,
    };
    if let Some((iface, frame)) = log {
        let (id, data) = frame.split_once('#').unwrap_or((frame, ""));
        if is_hex(id) && id.len() == 8 {
            if let Ok(v) = u32::from_str_radix(id, 16) {
                if v & CAN_ERR_FLAG != 0 {
                    return Ok(Line::SetAside("an error frame".into()));
                }
            }
        }
        if data.starts_with('#') {
            return Ok(Line::SetAside("a CAN FD frame (not supported)".into()));
        }
        if data.starts_with(['R', 'r']) {
            return Ok(Line::SetAside("a remote frame (no data)".into()));
        }
        let frame: CanFrame = frame.parse()?;
        return Ok(Line::Frame(LoggedFrame {
            timestamp,
            iface: iface.map(str::to_string),
            frame,
        }));
    }
    // The default format: iface [RX|TX flag flag] ID [len] bytes...
    let mut at = 1;
    if matches!(words.get(1), Some(&("RX" | "TX"))) {
        at = 4;
    }
    let (Some(id), Some(len)) = (words.get(at), words.get(at + 1)) else {
        return Ok(Line::Other);
    };
    let Some(len) = len.strip_prefix('[').and_then(|l| l.strip_suffix(']')) else {
        return Ok(Line::Other);
    };
    let bad = |why: &str| CanError::Frame(format!("'{text}': {why}"));
    if !len.bytes().all(|b| b.is_ascii_digit()) || len.is_empty() {
        return Err(bad("the length column is not a number"));
    }
    // candump writes a CAN FD frame's length with two digits: [08], [12], [64].
    if len.len() > 1 {
        return Ok(Line::SetAside("a CAN FD frame (not supported)".into()));
    }
    let len: usize = len.parse().map_err(|_| bad("the length is not a number"))?;
    if len > 8 {
        return Err(bad("a CAN frame has at most 8 data bytes"));
    }
    let (id, extended) = match identifier(id, text)? {
        Ok(v) => v,
        Err(why) => return Ok(Line::SetAside(why)),
    };
    let bytes = &words[at + 2..];
    if bytes.first() == Some(&"remote") {
        return Ok(Line::SetAside("a remote frame (no data)".into()));
    }
    if bytes.len() < len || !bytes[..len].iter().all(|b| b.len() == 2 && is_hex(b)) {
        return Err(bad(&format!("expected {len} data bytes in hexadecimal")));
    }
    let data = bytes[..len]
        .iter()
        .map(|b| u8::from_str_radix(b, 16))
        .collect::<Result<Vec<u8>, _>>()
        .map_err(|_| bad("the data is not hexadecimal"))?;
    Ok(Line::Frame(LoggedFrame {
        timestamp,
        iface: words.first().map(|s| (*s).to_string()),
        frame: CanFrame { id, extended, data },
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(line: &str) -> CanFrame {
        match parse_line(line) {
            Ok(Line::Frame(f)) => f.frame,
            other => panic!("{line:?}: {other:?}"),
        }
    }

    #[test]
    fn every_candump_format_gives_the_same_frame() {
        let want: CanFrame = "2E4#81FA24008D000000".parse().expect("frame");
        for line in [
            "(1436509052.249713) vcan0 2E4#81FA24008D000000",
            "(1436509052.249713) vcan0 2E4#81FA24008D000000 R",
            "  vcan0  2E4   [8]  81 FA 24 00 8D 00 00 00",
            "  vcan0  2E4   [8]  81 FA 24 00 8D 00 00 00   '..$.....'",
            " (000.000000)  vcan0  2E4   [8]  81 FA 24 00 8D 00 00 00",
            " (2020-12-19 12:04:45.485261)  vcan0  2E4   [8]  81 FA 24 00 8D 00 00 00",
            "  vcan0  RX - -  2E4   [8]  81 FA 24 00 8D 00 00 00",
            "2E4#81FA24008D000000",
            "2E4#81.FA.24.00.8D.00.00.00",
        ] {
            assert_eq!(frame(line), want, "{line}");
        }
        let e = frame("  vcan0  000002E4   [2]  81 FA");
        assert!(e.extended && e.id == 0x2E4, "{e:?}");
        let e = frame("(1.0) vcan0 000002E4#81FA");
        assert!(e.extended && e.id == 0x2E4, "{e:?}");
    }

    #[test]
    fn frames_without_data_are_set_aside_and_text_is_not_a_frame() {
        for line in [
            "(1.0) can0 2E4#R",
            "  can0  2E4   [8]  remote request",
            "(1.0) can0 20000080#0000000000000000",
            "  can0  20000004   [8]  00 00 00 00 00 00 00 00   ERRORFRAME",
            "(1.0) can0 14C##16A0FFE00606E02",
            "  can0  14C  [12]  A0 FF E0 06 06 E0 22 40 00 00 00 00",
        ] {
            assert!(
                matches!(parse_line(line), Ok(Line::SetAside(_))),
                "{line}: {:?}",
                parse_line(line)
            );
        }
        for line in ["", "# a comment", "hello world", "(unclosed", "a b c d"] {
            assert_eq!(parse_line(line), Ok(Line::Other), "{line}");
        }
        for line in [
            "(1.0) can0 2E4#8",
            "  can0  2E4   [8]  81 FA",
            "  can0  12   [1]  00",
            "(1.0) can0 800#00",
        ] {
            assert!(parse_line(line).is_err(), "{line}");
        }
    }
}
