//! CAN frames described as data: signals with start bit, length, byte order, signedness, scale
//! and offset, an alive counter and a checksum, read from RON or from a vehicle's DBC file.
//!
//! Bit layout as DBC defines it: an Intel (little-endian) signal's start bit is its least
//! significant bit; a Motorola (big-endian) signal's start bit is its most significant bit in
//! the "sawtooth" numbering (bit 7 of byte 0 is bit 7, bit 0 of byte 1 is bit 8), and its bits
//! run towards bit 0 of each byte, then on to bit 7 of the next. Hand-written: `can-dbc` parses
//! DBC files but does not encode.

pub mod sink;

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// Byte order of a signal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ByteOrder {
    /// Intel: start bit is the least significant bit.
    LittleEndian,
    /// Motorola: start bit is the most significant bit (DBC sawtooth numbering).
    BigEndian,
}

/// One signal of a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalSpec {
    /// Name.
    pub name: String,
    /// DBC start bit.
    pub start_bit: u32,
    /// Length in bits, 1..=64.
    pub length: u32,
    /// Byte order.
    pub byte_order: ByteOrder,
    /// Two's complement when true.
    #[serde(default)]
    pub signed: bool,
    /// Physical value = raw x scale + offset.
    #[serde(default = "one")]
    pub scale: f64,
    /// Physical value = raw x scale + offset.
    #[serde(default)]
    pub offset: f64,
    /// The physical range `(minimum, maximum)` a value must lie in to be encoded (a DBC's
    /// `[min|max]`); none when only the bits bound it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<(f64, f64)>,
}

impl SignalSpec {
    /// The physical values the signal's bits can carry, `(lowest, highest)`.
    pub fn bit_range(&self) -> (f64, f64) {
        let (lo, hi) = if self.signed {
            (
                -(2f64.powi(self.length as i32 - 1)),
                2f64.powi(self.length as i32 - 1) - 1.0,
            )
        } else {
            (0.0, 2f64.powi(self.length as i32) - 1.0)
        };
        let (a, b) = (lo * self.scale + self.offset, hi * self.scale + self.offset);
        (a.min(b), a.max(b))
    }
}

fn one() -> f64 {
    1.0
}

/// How a frame's checksum byte is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ChecksumKind {
    /// Toyota: (frame length + both identifier bytes + the data bytes before the checksum)
    /// & 0xFF.
    ToyotaSum,
    /// XOR of the data bytes other than the checksum's.
    Xor,
}

/// The checksum field of a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChecksumSpec {
    /// The 8-bit signal that holds it.
    pub signal: String,
    /// How it is computed.
    pub kind: ChecksumKind,
}

/// A frame described as data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    /// Message name.
    pub name: String,
    /// Identifier (11-bit standard or 29-bit extended).
    pub id: u32,
    /// Extended (29-bit) identifier.
    #[serde(default)]
    pub extended: bool,
    /// Data length in bytes, 0..=8.
    pub dlc: u8,
    /// The signals.
    pub signals: Vec<SignalSpec>,
    /// The alive counter signal, incremented on every frame.
    #[serde(default)]
    pub counter: Option<String>,
    /// The checksum field.
    #[serde(default)]
    pub checksum: Option<ChecksumSpec>,
    /// Constant values of signals not set per frame (`SET_ME_1: 1`).
    #[serde(default)]
    pub constants: BTreeMap<String, f64>,
    /// What loading left out and why (a DBC range that contradicts its signal's type), for the
    /// user to read; not part of the description.
    #[serde(skip)]
    pub notes: Vec<String>,
}

/// The physical values of a received frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Decoded {
    /// `(signal, value)` in the description's order.
    pub values: Vec<(String, f64)>,
    /// Whether the checksum matches, when the frame has one.
    pub checksum_ok: Option<bool>,
}

impl Decoded {
    /// The value of signal `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<f64> {
        self.values.iter().find(|(k, _)| k == name).map(|(_, v)| *v)
    }
}

/// A CAN frame: identifier and data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CanFrame {
    /// Identifier.
    pub id: u32,
    /// Extended (29-bit) identifier.
    pub extended: bool,
    /// Data bytes.
    pub data: Vec<u8>,
}

impl fmt::Display for CanFrame {
    /// As candump writes a frame: `2E4#81FA24008D000000` (8 hex digits for extended ids).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.extended {
            write!(f, "{:08X}#", self.id)?;
        } else {
            write!(f, "{:03X}#", self.id)?;
        }
        for b in &self.data {
            write!(f, "{b:02X}")?;
        }
        Ok(())
    }
}

impl std::str::FromStr for CanFrame {
    type Err = CanError;

    /// Reads candump's `ID#DATA`.
    fn from_str(s: &str) -> Result<Self, CanError> {
        let bad = |why: &str| CanError::Frame(format!("'{s}' is not ID#DATA: {why}"));
        let (id, data) = s.trim().split_once('#').ok_or_else(|| bad("no '#'"))?;
        let extended = id.len() > 3;
        let id =
            u32::from_str_radix(id, 16).map_err(|_| bad("the identifier is not hexadecimal"))?;
        // ASCII first: the byte pairs below are sliced by byte index.
        if !data.bytes().all(|b| b.is_ascii_hexdigit()) || data.len() % 2 != 0 || data.len() > 16 {
            return Err(bad("the data is not 0 to 8 bytes of hexadecimal"));
        }
        let data = (0..data.len() / 2)
            .map(|i| u8::from_str_radix(&data[2 * i..2 * i + 2], 16))
            .collect::<Result<Vec<u8>, _>>()
            .map_err(|_| bad("the data is not hexadecimal"))?;
        Ok(Self { id, extended, data })
    }
}

/// Errors of frame description, encoding and decoding.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CanError {
    /// The description is inconsistent.
    #[error("frame {frame}: {message}")]
    Spec {
        /// Frame name.
        frame: String,
        /// What is wrong.
        message: String,
    },
    /// A value cannot be encoded.
    #[error("frame {frame}, signal {signal}: {message}")]
    Value {
        /// Frame name.
        frame: String,
        /// Signal name.
        signal: String,
        /// What is wrong.
        message: String,
    },
    /// A DBC file could not be read or lacks the message.
    #[error("{0}")]
    Dbc(String),
    /// Text that is not a frame.
    #[error("{0}")]
    Frame(String),
}

/// The frame bits a signal occupies, most significant first.
fn bit_positions(s: &SignalSpec) -> Vec<u32> {
    let mut out = Vec::with_capacity(s.length as usize);
    match s.byte_order {
        ByteOrder::LittleEndian => {
            for i in (0..s.length).rev() {
                out.push(s.start_bit + i);
            }
        }
        ByteOrder::BigEndian => {
            let mut pos = s.start_bit;
            for _ in 0..s.length {
                out.push(pos);
                pos = if pos % 8 == 0 { pos + 15 } else { pos - 1 };
            }
        }
    }
    out
}

fn set_bit(data: &mut [u8], pos: u32, bit: bool) {
    let (byte, b) = ((pos / 8) as usize, pos % 8);
    if bit {
        data[byte] |= 1 << b;
    } else {
        data[byte] &= !(1 << b);
    }
}

fn get_bit(data: &[u8], pos: u32) -> bool {
    data[(pos / 8) as usize] & (1 << (pos % 8)) != 0
}

/// A DBC number as a float (integers beyond 2^53 round, as in every DBC tool).
fn number(v: &can_dbc::NumericValue) -> f64 {
    match *v {
        can_dbc::NumericValue::Uint(u) => u as f64,
        can_dbc::NumericValue::Int(i) => i as f64,
        can_dbc::NumericValue::Double(d) => d,
    }
}

/// The range a DBC's `[min|max]` gives a signal, by the rule of [`FrameSpec::from_dbc`].
fn dbc_range(s: &SignalSpec, min: f64, max: f64, notes: &mut Vec<String>) -> Option<(f64, f64)> {
    if min == 0.0 && max == 0.0 {
        return None;
    }
    let (lo, hi) = s.bit_range();
    // Half a step of slack: DBC writers round their limits to a few decimals.
    let slack = s.scale.abs() / 2.0;
    if !(min.is_finite() && max.is_finite()) || min > max || min < lo - slack || max > hi + slack {
        notes.push(format!(
            "signal {}: the DBC's range [{min}|{max}] does not fit its {}{}-bit type \
             (values [{lo}, {hi}]), so only the bits bound it",
            s.name,
            if s.signed { "signed " } else { "" },
            s.length
        ));
        return None;
    }
    Some((min, max))
}

impl FrameSpec {
    /// Reads a frame description from RON text.
    ///
    /// # Errors
    /// ron's message with its position, or a failed [`FrameSpec::validate`].
    pub fn from_ron(text: &str) -> Result<Self, CanError> {
        let spec: Self =
            fuzzy_engine::ron_options()
                .from_str(text)
                .map_err(|e| CanError::Spec {
                    frame: "?".into(),
                    message: format!("{}:{}: {}", e.span.start.line, e.span.start.col, e.code),
                })?;
        spec.validate()?;
        Ok(spec)
    }

    /// Reads message `name` of a DBC text as a frame description.
    ///
    /// A signal's `[min|max]` becomes its [`SignalSpec::range`], enforced on encoding, with two
    /// exceptions: `[0|0]` is the DBC convention for "no range", and a range that reaches
    /// outside what the signal's bits can carry contradicts its declared type (the Prius'
    /// STEER_TORQUE_CMD is signed 16-bit with `[0|65535]`, while cantools' reference encodings
    /// send -1500 in it): such a range is not enforced, and [`FrameSpec::notes`] says so.
    ///
    /// # Errors
    /// A DBC that does not parse, or one without that message.
    pub fn from_dbc(dbc_text: &str, name: &str) -> Result<Self, CanError> {
        let dbc = can_dbc::Dbc::try_from(dbc_text)
            .map_err(|e| CanError::Dbc(format!("DBC does not parse: {e:?}")))?;
        let message = dbc
            .messages
            .iter()
            .find(|m| m.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = dbc
                    .messages
                    .iter()
                    .map(|m| m.name.as_str())
                    .take(20)
                    .collect();
                CanError::Dbc(format!(
                    "no message {name} in the DBC (first messages: {})",
                    names.join(", ")
                ))
            })?;
        let (id, extended) = match message.id {
            can_dbc::MessageId::Standard(id) => (u32::from(id), false),
            can_dbc::MessageId::Extended(id) => (id, true),
        };
        let mut notes = Vec::new();
        let signals = message
            .signals
            .iter()
            .map(|s| {
                let mut spec = SignalSpec {
                    name: s.name.clone(),
                    start_bit: s.start_bit as u32,
                    length: s.size as u32,
                    byte_order: match s.byte_order {
                        can_dbc::ByteOrder::LittleEndian => ByteOrder::LittleEndian,
                        can_dbc::ByteOrder::BigEndian => ByteOrder::BigEndian,
                    },
                    signed: matches!(s.value_type, can_dbc::ValueType::Signed),
                    scale: s.factor,
                    offset: s.offset,
                    range: None,
                };
                spec.range = dbc_range(&spec, number(&s.min), number(&s.max), &mut notes);
                spec
            })
            .collect();
        let spec = Self {
            name: message.name.clone(),
            id,
            extended,
            dlc: u8::try_from(message.size).unwrap_or(8),
            signals,
            counter: None,
            checksum: None,
            constants: BTreeMap::new(),
            notes,
        };
        spec.validate()?;
        Ok(spec)
    }

    /// Reads a DBC file's message.
    ///
    /// # Errors
    /// An unreadable file, or as [`FrameSpec::from_dbc`].
    pub fn from_dbc_file(path: &Path, name: &str) -> Result<Self, CanError> {
        let text =
            std::fs::read(path).map_err(|e| CanError::Dbc(format!("{}: {e}", path.display())))?;
        // DBC files are often Windows-1252; bytes outside ASCII only occur in comments.
        let text: String = text
            .iter()
            .map(|&b| if b.is_ascii() { b as char } else { '?' })
            .collect();
        Self::from_dbc(&text, name).map_err(|e| CanError::Dbc(format!("{}: {e}", path.display())))
    }

    /// Checks that every signal fits the frame and that counter and checksum name signals.
    ///
    /// # Errors
    /// The first inconsistency, named.
    pub fn validate(&self) -> Result<(), CanError> {
        let err = |message: String| CanError::Spec {
            frame: self.name.clone(),
            message,
        };
        if self.dlc > 8 {
            return Err(err(format!("dlc {} exceeds 8 bytes", self.dlc)));
        }
        let max_id = if self.extended { 0x1FFF_FFFF } else { 0x7FF };
        if self.id > max_id {
            return Err(err(format!(
                "identifier {:X} exceeds {} bits",
                self.id,
                if self.extended { 29 } else { 11 }
            )));
        }
        let bits = u32::from(self.dlc) * 8;
        for s in &self.signals {
            if s.length == 0 || s.length > 64 {
                return Err(err(format!("signal {} has length {}", s.name, s.length)));
            }
            if !(s.scale.is_finite() && s.scale != 0.0 && s.offset.is_finite()) {
                return Err(err(format!(
                    "signal {} has scale {} and offset {}",
                    s.name, s.scale, s.offset
                )));
            }
            if let Some((min, max)) = s.range {
                let (lo, hi) = s.bit_range();
                let slack = s.scale.abs() / 2.0;
                if !(min.is_finite() && max.is_finite() && min <= max)
                    || min < lo - slack
                    || max > hi + slack
                {
                    return Err(err(format!(
                        "signal {} has range ({min}, {max}), which is not an interval within \
                         the values its bits carry [{lo}, {hi}]",
                        s.name
                    )));
                }
            }
            // The start bit first: with it inside the frame (< 64) and the length at most 64,
            // the sums below cannot overflow (a start bit of 4294967295 did).
            if s.start_bit >= bits
                || (s.byte_order == ByteOrder::LittleEndian && s.start_bit + s.length > bits)
            {
                return Err(err(format!(
                    "signal {} runs past the {} bytes of the frame",
                    s.name, self.dlc
                )));
            }
            if s.byte_order == ByteOrder::BigEndian {
                let last = bit_positions(s).into_iter().max().unwrap_or(0);
                if last >= bits {
                    return Err(err(format!(
                        "signal {} runs past the {} bytes of the frame",
                        s.name, self.dlc
                    )));
                }
            }
        }
        // Two signals on one bit would each overwrite the other: a stop flag moved onto the
        // angle's bits sends a wrong angle and a wrong "safe" frame.
        let mut owner: [Option<&str>; 64] = [None; 64];
        for (k, s) in self.signals.iter().enumerate() {
            if self.signals[..k].iter().any(|o| o.name == s.name) {
                return Err(err(format!("signal {} is described twice", s.name)));
            }
            for pos in bit_positions(s) {
                let slot = &mut owner[pos as usize];
                if let Some(other) = slot {
                    return Err(err(format!(
                        "signals {other} and {} overlap at bit {pos}",
                        s.name
                    )));
                }
                *slot = Some(s.name.as_str());
            }
        }
        let find = |name: &str| self.signals.iter().find(|s| s.name == name);
        if let Some(c) = &self.counter {
            find(c)
                .ok_or_else(|| err(format!("counter signal {c} is not a signal of the frame")))?;
        }
        if let Some(c) = &self.checksum {
            let s = find(&c.signal).ok_or_else(|| {
                err(format!(
                    "checksum signal {} is not a signal of the frame",
                    c.signal
                ))
            })?;
            if s.length != 8
                || s.start_bit % 8
                    != if s.byte_order == ByteOrder::BigEndian {
                        7
                    } else {
                        0
                    }
            {
                return Err(err(format!(
                    "checksum signal {} must be one whole byte",
                    c.signal
                )));
            }
        }
        for name in self.constants.keys() {
            find(name)
                .ok_or_else(|| err(format!("constant {name} is not a signal of the frame")))?;
        }
        Ok(())
    }

    fn signal(&self, name: &str) -> Result<&SignalSpec, CanError> {
        self.signals.iter().find(|s| s.name == name).ok_or_else(|| {
            let names: Vec<&str> = self.signals.iter().map(|s| s.name.as_str()).collect();
            CanError::Value {
                frame: self.name.clone(),
                signal: name.to_string(),
                message: format!("no such signal (signals: {})", names.join(", ")),
            }
        })
    }

    /// Writes one physical value into `data`.
    ///
    /// # Errors
    /// An unknown signal, a non-finite value, or one whose raw value does not fit its bits.
    pub fn put(&self, data: &mut [u8], name: &str, value: f64) -> Result<(), CanError> {
        let s = self.signal(name)?;
        let err = |message: String| CanError::Value {
            frame: self.name.clone(),
            signal: name.to_string(),
            message,
        };
        if !value.is_finite() {
            return Err(err(format!("{value} is not a finite value")));
        }
        if let Some((min, max)) = s.range {
            if value < min || value > max {
                return Err(err(format!(
                    "{value} is outside the signal's range [{min}, {max}]"
                )));
            }
        }
        let raw = ((value - s.offset) / s.scale).round();
        let (lo, hi) = if s.signed {
            (
                -(2f64.powi(s.length as i32 - 1)),
                2f64.powi(s.length as i32 - 1) - 1.0,
            )
        } else {
            (0.0, 2f64.powi(s.length as i32) - 1.0)
        };
        if raw < lo || raw > hi {
            return Err(err(format!(
                "{value} is raw {raw}, outside the {}{}-bit range [{lo}, {hi}] (physical [{}, {}])",
                if s.signed { "signed " } else { "" },
                s.length,
                lo * s.scale + s.offset,
                hi * s.scale + s.offset
            )));
        }
        let bits = if s.length == 64 {
            raw as i64 as u64
        } else {
            (raw as i64 as u64) & ((1u64 << s.length) - 1)
        };
        for (k, pos) in bit_positions(s).into_iter().enumerate() {
            let bit = (bits >> (s.length as usize - 1 - k)) & 1 == 1;
            set_bit(data, pos, bit);
        }
        Ok(())
    }

    /// Reads one physical value from `data`.
    ///
    /// # Errors
    /// An unknown signal, or data too short.
    pub fn get(&self, data: &[u8], name: &str) -> Result<f64, CanError> {
        let s = self.signal(name)?;
        if data.len() < usize::from(self.dlc) {
            return Err(CanError::Frame(format!(
                "frame {}: {} data bytes, expected {}",
                self.name,
                data.len(),
                self.dlc
            )));
        }
        let mut raw: u64 = 0;
        for pos in bit_positions(s) {
            raw = (raw << 1) | u64::from(get_bit(data, pos));
        }
        let value = if s.signed && s.length < 64 && raw & (1 << (s.length - 1)) != 0 {
            raw as i64 - (1i64 << s.length)
        } else {
            raw as i64
        };
        let raw_f = if s.signed { value as f64 } else { raw as f64 };
        Ok(raw_f * s.scale + s.offset)
    }

    /// The checksum of `data` (with the checksum byte ignored).
    fn checksum(&self, kind: ChecksumKind, data: &[u8], byte: usize) -> u8 {
        match kind {
            ChecksumKind::ToyotaSum => {
                let mut sum = u32::from(self.dlc) + (self.id >> 8 & 0xFF) + (self.id & 0xFF);
                for &b in &data[..byte] {
                    sum += u32::from(b);
                }
                (sum & 0xFF) as u8
            }
            ChecksumKind::Xor => data
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != byte)
                .fold(0, |a, (_, b)| a ^ b),
        }
    }

    /// Encodes a frame from physical `values` (by signal name), the constants, the counter
    /// value and the checksum.
    ///
    /// # Errors
    /// As [`FrameSpec::put`].
    pub fn encode(&self, values: &[(&str, f64)], counter: u64) -> Result<CanFrame, CanError> {
        let mut data = vec![0u8; usize::from(self.dlc)];
        for (name, v) in &self.constants {
            self.put(&mut data, name, *v)?;
        }
        for (name, v) in values {
            self.put(&mut data, name, *v)?;
        }
        if let Some(c) = &self.counter {
            let len = self.signal(c)?.length;
            self.put(&mut data, c, (counter % (1u64 << len.min(63))) as f64)?;
        }
        if let Some(c) = &self.checksum {
            let s = self.signal(&c.signal)?;
            let byte = (s.start_bit / 8) as usize;
            data[byte] = self.checksum(c.kind, &data, byte);
        }
        Ok(CanFrame {
            id: self.id,
            extended: self.extended,
            data,
        })
    }

    /// Decodes every signal of `frame`, and whether its checksum is right (when it has one).
    ///
    /// # Errors
    /// A frame of another identifier or length.
    pub fn decode(&self, frame: &CanFrame) -> Result<Decoded, CanError> {
        if frame.id != self.id || frame.data.len() != usize::from(self.dlc) {
            return Err(CanError::Frame(format!(
                "frame {frame} is not {} ({:X}, {} bytes)",
                self.name, self.id, self.dlc
            )));
        }
        let values = self
            .signals
            .iter()
            .map(|s| self.get(&frame.data, &s.name).map(|v| (s.name.clone(), v)))
            .collect::<Result<Vec<_>, _>>()?;
        let ok = match &self.checksum {
            Some(c) => {
                let s = self.signal(&c.signal)?;
                let byte = (s.start_bit / 8) as usize;
                Some(frame.data[byte] == self.checksum(c.kind, &frame.data, byte))
            }
            None => None,
        };
        Ok(Decoded {
            values,
            checksum_ok: ok,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motorola_positions_follow_the_sawtooth() {
        let s = SignalSpec {
            name: "x".into(),
            start_bit: 15,
            length: 16,
            byte_order: ByteOrder::BigEndian,
            signed: true,
            scale: 1.0,
            offset: 0.0,
            range: None,
        };
        let p = bit_positions(&s);
        assert_eq!(&p[..9], &[15, 14, 13, 12, 11, 10, 9, 8, 23]);
        assert_eq!(p[15], 16);
        let s = SignalSpec {
            start_bit: 3,
            length: 12,
            byte_order: ByteOrder::LittleEndian,
            ..s
        };
        assert_eq!(bit_positions(&s).first(), Some(&14));
        assert_eq!(bit_positions(&s).last(), Some(&3));
    }

    #[test]
    fn candump_text_round_trips() {
        let f: CanFrame = "2E4#81FA24008D000000".parse().expect("frame");
        assert_eq!(f.id, 0x2E4);
        assert!(!f.extended);
        assert_eq!(f.data, [0x81, 0xFA, 0x24, 0x00, 0x8D, 0, 0, 0]);
        assert_eq!(f.to_string(), "2E4#81FA24008D000000");
        let e: CanFrame = "18DAF110#0102".parse().expect("extended frame");
        assert!(e.extended);
        assert_eq!(e.to_string(), "18DAF110#0102");
        assert!("2E4#8".parse::<CanFrame>().is_err());
        assert!("nothing".parse::<CanFrame>().is_err());
        // Found by tests/fuzz_inputs.rs: a non-ASCII character inside the data panicked.
        assert!("120#00\u{fffd}0".parse::<CanFrame>().is_err());
        assert!("120#+1".parse::<CanFrame>().is_err());
    }

    #[test]
    fn a_start_bit_past_the_frame_is_refused_not_an_overflow() {
        // Found by tests/fuzz_inputs.rs: start_bit + length overflowed u32.
        for order in ["LittleEndian", "BigEndian"] {
            let text = format!(
                "(name: \"F\", id: 0x120, dlc: 8, signals: [(name: \"A\", start_bit: 4294967295, length: 8, byte_order: {order})])"
            );
            let e = FrameSpec::from_ron(&text).expect_err(order);
            assert!(e.to_string().contains("runs past the 8 bytes"), "{e}");
        }
    }

    #[test]
    fn little_endian_signed_values_round_trip() {
        let spec = FrameSpec {
            name: "T".into(),
            id: 0x100,
            extended: false,
            dlc: 8,
            signals: vec![SignalSpec {
                name: "angle".into(),
                start_bit: 4,
                length: 14,
                byte_order: ByteOrder::LittleEndian,
                signed: true,
                scale: 0.1,
                offset: 0.0,
                range: None,
            }],
            counter: None,
            checksum: None,
            constants: BTreeMap::new(),
            notes: Vec::new(),
        };
        for v in [-819.2, -12.3, 0.0, 45.6, 819.1] {
            let f = spec.encode(&[("angle", v)], 0).expect("encodes");
            let d = spec.decode(&f).expect("decodes");
            assert!((d.values[0].1 - v).abs() < 1e-9, "{v} -> {d:?}");
        }
        let e = spec
            .encode(&[("angle", 900.0)], 0)
            .expect_err("out of range");
        assert!(
            e.to_string().contains("outside the signed 14-bit range"),
            "{e}"
        );
        assert!(spec.encode(&[("angle", f64::NAN)], 0).is_err());
    }
}
