//! CAN frames described as data: signals with start bit, length, byte order, signedness, scale
//! and offset, an alive counter and a checksum, read from RON or from a vehicle's DBC file.
//!
//! Bit layout as DBC defines it: an Intel (little-endian) signal's start bit is its least
//! significant bit; a Motorola (big-endian) signal's start bit is its most significant bit in
//! the "sawtooth" numbering (bit 7 of byte 0 is bit 7, bit 0 of byte 1 is bit 8), and its bits
//! run towards bit 0 of each byte, then on to bit 7 of the next. Hand-written: `can-dbc` parses
//! DBC files but does not encode.
//!
//! A signal given no value is never sent as 0 by accident: [`FrameSpec::encode`] fills it from
//! a constant, the counter, the checksum or its start value (a DBC's `GenSigStartValue`), and
//! refuses the frame, naming the signals, when none of them applies (as cantools does).

pub mod candump;
pub mod dbc;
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
    /// Unit of the physical value (`deg`, `km/h`); empty when it has none.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub unit: String,
    /// Names of raw values (a DBC's `VAL_`: `3: "D"`), accepted by name on encoding and
    /// printed by name on decoding.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub choices: BTreeMap<i64, String>,
    /// The physical value sent when the signal is given none (a DBC's `GenSigStartValue`, a
    /// raw value there); without one an omitted signal is refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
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

    /// Decimal places of the signal's resolution: those of its scale and offset (0.0573 gives
    /// 4, 0.1 gives 1, 1 gives 0), at most 9.
    #[must_use]
    pub fn decimals(&self) -> usize {
        fn places(x: f64) -> usize {
            (0..9)
                .find(|&d| {
                    let v = x * 10f64.powi(d as i32);
                    (v - v.round()).abs() <= 1e-6 * v.abs().max(1.0)
                })
                .unwrap_or(9)
        }
        places(self.scale).max(places(self.offset))
    }

    /// The raw value that physical `value` is sent as (before it is checked against the bits).
    #[must_use]
    pub fn raw_of(&self, value: f64) -> f64 {
        ((value - self.offset) / self.scale).round()
    }

    /// A physical value as text: its value name when it has one, else the number at the
    /// signal's resolution followed by the unit (`-89.9610 deg`, `1500`).
    #[must_use]
    pub fn format_value(&self, value: f64) -> String {
        let raw = self.raw_of(value);
        if raw.abs() < 9.0e15 {
            if let Some(name) = self.choices.get(&(raw as i64)) {
                return name.clone();
            }
        }
        let text = self.format_number(value);
        if self.unit.is_empty() {
            text
        } else {
            format!("{text} {}", self.unit)
        }
    }

    /// A number at the signal's resolution (`-89.9610`, `1500`), without unit.
    #[must_use]
    pub fn format_number(&self, value: f64) -> String {
        let mut text = format!("{value:.*}", self.decimals());
        // -0.0 is 0.0 to whoever reads it.
        if text.starts_with('-') && text[1..].bytes().all(|b| b == b'0' || b == b'.') {
            text.remove(0);
        }
        text
    }

    /// Reads a physical value given as text: a number, or one of the signal's value names.
    ///
    /// # Errors
    /// Text that is neither, with the names the signal has.
    pub fn parse_value(&self, text: &str) -> Result<f64, String> {
        if let Ok(v) = text.trim().parse::<f64>() {
            return Ok(v);
        }
        if let Some((raw, _)) = self.choices.iter().find(|(_, n)| n.as_str() == text) {
            return Ok(*raw as f64 * self.scale + self.offset);
        }
        if self.choices.is_empty() {
            Err(format!(
                "'{text}' is not a number (the signal has no value names)"
            ))
        } else {
            let names: Vec<String> = self
                .choices
                .iter()
                .map(|(raw, n)| format!("{n} ({raw})"))
                .collect();
            Err(format!(
                "'{text}' is neither a number nor one of its value names: {}",
                names.join(", ")
            ))
        }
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

    /// Reads a frame as cansend takes it and `candump -l` writes it: `ID#DATA`, with an
    /// identifier of 3 hex digits (standard, up to 7FF) or 8 (extended, up to 1FFFFFFF), and
    /// 0 to 8 data bytes in hex, optionally separated by dots (`2E4#81.FA.24`). Remote
    /// (`ID#R`), CAN FD (`ID##...`) and error frames are refused, each by name.
    fn from_str(s: &str) -> Result<Self, CanError> {
        let bad = |why: &str| CanError::Frame(format!("'{s}' is not ID#DATA: {why}"));
        let (id, data) = s.trim().split_once('#').ok_or_else(|| bad("no '#'"))?;
        if !id.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(bad("the identifier is not hexadecimal"));
        }
        let extended = match id.len() {
            3 => false,
            8 => true,
            _ => {
                return Err(bad(
                    "the identifier must be 3 hex digits (standard) or 8 (extended)",
                ))
            }
        };
        let id =
            u32::from_str_radix(id, 16).map_err(|_| bad("the identifier is not hexadecimal"))?;
        if extended && id & CAN_ERR_FLAG != 0 {
            return Err(bad("it is an error frame (identifier flag 20000000)"));
        }
        if extended && id > 0x1FFF_FFFF {
            return Err(bad("an extended identifier has 29 bits (at most 1FFFFFFF)"));
        }
        if !extended && id > 0x7FF {
            return Err(bad("a standard identifier has 11 bits (at most 7FF)"));
        }
        if data.starts_with('#') {
            return Err(bad("CAN FD frames (ID##FLAGS DATA) are not supported"));
        }
        if data.starts_with(['R', 'r']) {
            return Err(bad("it is a remote frame, which carries no data"));
        }
        let data: String = data.chars().filter(|&c| c != '.').collect();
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

/// SocketCAN's error-frame flag in an identifier (`linux/can.h`), as candump logs it.
pub const CAN_ERR_FLAG: u32 = 0x2000_0000;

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
    /// A DBC file does not parse, at this place.
    #[error("{line}:{column}: {message}")]
    DbcAt {
        /// Line, from 1.
        line: usize,
        /// Column, from 1.
        column: usize,
        /// What is wrong, in words.
        message: String,
    },
    /// Signals that were given no value and have no constant or start value to fill them.
    #[error(
        "frame {frame}: no value for {}: give each as SIGNAL=VALUE (an omitted signal is \
         filled only from a constant of the description or a DBC start value, GenSigStartValue)",
        signals.join(", ")
    )]
    Missing {
        /// Frame name.
        frame: String,
        /// The signals, in the description's order.
        signals: Vec<String>,
    },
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

impl FrameSpec {
    /// Reads a frame description from RON text.
    ///
    /// # Errors
    /// ron's message with its position, or a failed [`FrameSpec::validate`].
    pub fn from_ron(text: &str) -> Result<Self, CanError> {
        let spec: Self = fuzzy_engine::ron_options().from_str(text).map_err(|e| {
            let (line, column) = (e.span.start.line, e.span.start.col);
            CanError::Spec {
                frame: "?".into(),
                message: format!(
                    "{line}:{column}: {}",
                    fuzzy_engine::span::name_position(text, line, column, &e.code)
                ),
            }
        })?;
        spec.validate()?;
        Ok(spec)
    }

    /// Reads message `name` of a DBC text as a frame description (see
    /// [`dbc::Database::parse`] for how a DBC's signals are read).
    ///
    /// # Errors
    /// A DBC that does not parse (with line and column), one without that message, or a
    /// message that is not a valid frame (with the line of its `BO_`).
    pub fn from_dbc(dbc_text: &str, name: &str) -> Result<Self, CanError> {
        dbc::Database::parse(dbc_text)?.message(name).cloned()
    }

    /// Reads a DBC file's message.
    ///
    /// # Errors
    /// An unreadable file, or as [`FrameSpec::from_dbc`], prefixed with the file's path.
    pub fn from_dbc_file(path: &Path, name: &str) -> Result<Self, CanError> {
        dbc::Database::from_file(path)?
            .message(name)
            .cloned()
            .map_err(|e| dbc::at_file(path, e))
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
            if let Some(v) = s.start {
                if !v.is_finite() {
                    return Err(err(format!("signal {} has start value {v}", s.name)));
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

    /// The signal called `name`.
    ///
    /// # Errors
    /// No such signal, with the names the frame has.
    pub fn signal(&self, name: &str) -> Result<&SignalSpec, CanError> {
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
    /// value and the checksum. A signal none of these gives is filled from its start value;
    /// one without a start value is refused (no signal is sent as 0 unless asked for).
    ///
    /// # Errors
    /// As [`FrameSpec::put`], and [`CanError::Missing`] naming every signal left without a
    /// value.
    pub fn encode(&self, values: &[(&str, f64)], counter: u64) -> Result<CanFrame, CanError> {
        let mut data = vec![0u8; usize::from(self.dlc)];
        for (name, v) in &self.constants {
            self.put(&mut data, name, *v)?;
        }
        for (name, v) in values {
            self.put(&mut data, name, *v)?;
        }
        let mut missing = Vec::new();
        for s in &self.signals {
            let filled = values.iter().any(|(n, _)| *n == s.name)
                || self.constants.contains_key(&s.name)
                || self.counter.as_deref() == Some(s.name.as_str())
                || self.checksum.as_ref().is_some_and(|c| c.signal == s.name);
            if filled {
                continue;
            }
            match s.start {
                Some(v) => self.put(&mut data, &s.name, v)?,
                None => missing.push(s.name.clone()),
            }
        }
        if !missing.is_empty() {
            return Err(CanError::Missing {
                frame: self.name.clone(),
                signals: missing,
            });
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
        if frame.id != self.id
            || frame.extended != self.extended
            || frame.data.len() != usize::from(self.dlc)
        {
            return Err(CanError::Frame(format!(
                "frame {frame} is not {} ({:X} {}, {} bytes)",
                self.name,
                self.id,
                if self.extended {
                    "extended"
                } else {
                    "standard"
                },
                self.dlc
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
            unit: String::new(),
            choices: BTreeMap::new(),
            start: None,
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
                unit: "deg".into(),
                choices: BTreeMap::new(),
                start: None,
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
