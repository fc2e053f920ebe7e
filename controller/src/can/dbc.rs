//! A vehicle's DBC file as frame descriptions, found by message name or by identifier (as
//! cantools finds the message of a logged frame).
//!
//! Parsing is `can-dbc`'s; this module turns its messages into [`FrameSpec`]s. What it reads
//! of a signal: start bit, length, byte order, signedness, scale, offset, `[min|max]` (see
//! [`Database::parse`]), unit, the value names of its `VAL_` and its start value, the
//! `GenSigStartValue` attribute given to that signal (a raw value; the attribute's default of
//! `BA_DEF_DEF_` is not a start value, as in cantools). Signals are in cantools' order. A message the frame model cannot carry
//! (multiplexed or floating-point signals, more than 8 bytes, signals past its end) is kept
//! with the reason, so that the rest of the file stays usable.

use std::collections::BTreeMap;
use std::path::Path;

use super::{ByteOrder, CanError, FrameSpec, SignalSpec};

/// One `BO_` of a DBC file.
#[derive(Debug, Clone)]
pub struct DbcMessage {
    /// Message name.
    pub name: String,
    /// Identifier (11 or 29 bits).
    pub id: u32,
    /// Extended (29-bit) identifier.
    pub extended: bool,
    /// The line of its `BO_`, from 1 (0 when it was not found in the text).
    pub line: usize,
    /// The frame description, or why the message cannot be one.
    pub spec: Result<FrameSpec, CanError>,
}

/// The messages of a DBC file, in the file's order.
#[derive(Debug, Clone, Default)]
pub struct Database {
    /// The messages.
    pub messages: Vec<DbcMessage>,
}

/// A DBC number as a float (integers beyond 2^53 round, as in every DBC tool).
fn number(v: &can_dbc::NumericValue) -> f64 {
    match *v {
        can_dbc::NumericValue::Uint(u) => u as f64,
        can_dbc::NumericValue::Int(i) => i as f64,
        can_dbc::NumericValue::Double(d) => d,
    }
}

/// The range a DBC's `[min|max]` gives a signal, by the rule of [`Database::parse`].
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

/// A parse error of `can-dbc` in words, with its line and column where the parser gives them.
fn syntax_error(e: can_dbc::DbcError) -> CanError {
    match e {
        can_dbc::DbcError::Pest(p) => {
            let (line, column) = match p.line_col {
                pest::error::LineColLocation::Pos(at) => at,
                pest::error::LineColLocation::Span(at, _) => at,
            };
            // The grammar's rule names (`message_id`) read as words once unjoined.
            let message = p
                .variant
                .message()
                .replace("EOI", "the end of the file")
                .replace('_', " ");
            CanError::DbcAt {
                line,
                column,
                message: format!("the DBC does not parse: {message}"),
            }
        }
        other => CanError::Dbc(format!("the DBC does not parse: {other}")),
    }
}

/// `path` in front of an error: `file.dbc:12:1: ...` for a located one.
#[must_use]
pub fn at_file(path: &Path, e: CanError) -> CanError {
    match e {
        CanError::DbcAt { .. } => CanError::Dbc(format!("{}:{e}", path.display())),
        other => CanError::Dbc(format!("{}: {other}", path.display())),
    }
}

/// Where each `BO_ <id> <name>:` line is: `(id text, name) -> (line, column)`, from 1.
fn message_lines(text: &str) -> BTreeMap<(String, String), (usize, usize)> {
    let mut out = BTreeMap::new();
    for (k, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        if !trimmed.starts_with("BO_ ") {
            continue;
        }
        let mut words = trimmed.split_whitespace().skip(1);
        if let (Some(id), Some(name)) = (words.next(), words.next()) {
            let name = name.trim_end_matches(':').to_string();
            let column = line.len() - trimmed.len() + 1;
            out.entry((id.to_string(), name)).or_insert((k + 1, column));
        }
    }
    out
}

fn spec_of(dbc: &can_dbc::Dbc, message: &can_dbc::Message) -> Result<FrameSpec, String> {
    let (id, extended) = match message.id {
        can_dbc::MessageId::Standard(id) => (u32::from(id), false),
        can_dbc::MessageId::Extended(id) => (id, true),
    };
    let mut notes = Vec::new();
    let mut signals = Vec::with_capacity(message.signals.len());
    for s in &message.signals {
        if s.multiplexer_indicator != can_dbc::MultiplexIndicator::Plain {
            return Err(format!(
                "signal {} is multiplexed, and multiplexed messages are not supported",
                s.name
            ));
        }
        if dbc
            .extended_value_type_for_signal(message.id, &s.name)
            .is_some_and(|t| {
                !matches!(t, can_dbc::SignalExtendedValueType::SignedOrUnsignedInteger)
            })
        {
            return Err(format!(
                "signal {} is a floating-point value (SIG_VALTYPE_), which is not supported",
                s.name
            ));
        }
        let mut spec = SignalSpec {
            name: s.name.clone(),
            // Out-of-range numbers become u32::MAX, which validation refuses as past the frame.
            start_bit: u32::try_from(s.start_bit).unwrap_or(u32::MAX),
            length: u32::try_from(s.size).unwrap_or(u32::MAX),
            byte_order: match s.byte_order {
                can_dbc::ByteOrder::LittleEndian => ByteOrder::LittleEndian,
                can_dbc::ByteOrder::BigEndian => ByteOrder::BigEndian,
            },
            signed: matches!(s.value_type, can_dbc::ValueType::Signed),
            scale: s.factor,
            offset: s.offset,
            range: None,
            unit: s.unit.clone(),
            choices: dbc
                .value_descriptions_for_signal(message.id, &s.name)
                .unwrap_or_default()
                .iter()
                .map(|v| (v.id, v.description.clone()))
                .collect(),
            start: None,
        };
        if spec.length == 0 || spec.length > 64 {
            return Err(format!("signal {} has length {}", s.name, s.size));
        }
        spec.range = dbc_range(&spec, number(&s.min), number(&s.max), &mut notes);
        match dbc.signal_attribute(message.id, &s.name, "GenSigStartValue") {
            Some(can_dbc::AttributeValue::Uint(u)) => {
                spec.start = Some(*u as f64 * spec.scale + spec.offset);
            }
            Some(can_dbc::AttributeValue::Int(i)) => {
                spec.start = Some(*i as f64 * spec.scale + spec.offset);
            }
            Some(can_dbc::AttributeValue::Double(d)) => {
                spec.start = Some(d * spec.scale + spec.offset);
            }
            Some(can_dbc::AttributeValue::String(t)) => notes.push(format!(
                "signal {}: its GenSigStartValue \"{t}\" is not a number, so it has no start \
                 value",
                s.name
            )),
            None => {}
        }
        signals.push(spec);
    }
    // In cantools' order (by the position of the first bit, counted from byte 0's bit 0 for
    // little-endian signals and byte 0's bit 7 for big-endian ones), so that decoded values
    // read as cantools prints them.
    signals.sort_by_key(|s: &SignalSpec| match s.byte_order {
        ByteOrder::LittleEndian => u64::from(s.start_bit),
        ByteOrder::BigEndian => u64::from(s.start_bit / 8 * 8 + (7 - s.start_bit % 8)),
    });
    let spec = FrameSpec {
        name: message.name.clone(),
        id,
        extended,
        // A size past 255 becomes 255, which validation refuses as more than 8 bytes.
        dlc: u8::try_from(message.size).unwrap_or(u8::MAX),
        signals,
        counter: None,
        checksum: None,
        constants: BTreeMap::new(),
        notes,
    };
    spec.validate().map_err(|e| match e {
        CanError::Spec { message, .. } => message,
        other => other.to_string(),
    })?;
    Ok(spec)
}

impl Database {
    /// Reads a DBC text.
    ///
    /// A signal's `[min|max]` becomes its [`SignalSpec::range`], enforced on encoding, with
    /// two exceptions: `[0|0]` is the DBC convention for "no range", and a range that reaches
    /// outside what the signal's bits can carry contradicts its declared type (the Prius'
    /// STEER_TORQUE_CMD is signed 16-bit with `[0|65535]`, while cantools' reference encodings
    /// send -1500 in it): such a range is not enforced, and [`FrameSpec::notes`] says so.
    ///
    /// # Errors
    /// A text that does not parse, with line and column where `can-dbc` gives them. A message
    /// that is not a valid frame is not an error here: its [`DbcMessage::spec`] says why.
    pub fn parse(text: &str) -> Result<Self, CanError> {
        let dbc = can_dbc::Dbc::try_from(text).map_err(syntax_error)?;
        let lines = message_lines(text);
        let messages = dbc
            .messages
            .iter()
            // Vector's holder of signals without a message, not a frame (cantools skips it).
            .filter(|m| m.name != "VECTOR__INDEPENDENT_SIG_MSG")
            .map(|m| {
                let (id, extended) = match m.id {
                    can_dbc::MessageId::Standard(id) => (u32::from(id), false),
                    can_dbc::MessageId::Extended(id) => (id, true),
                };
                let (line, column) = lines
                    .get(&(m.id.raw().to_string(), m.name.clone()))
                    .copied()
                    .unwrap_or((0, 0));
                let spec = spec_of(&dbc, m).map_err(|why| {
                    let message = format!("message {}: {why}", m.name);
                    if line > 0 {
                        CanError::DbcAt {
                            line,
                            column,
                            message,
                        }
                    } else {
                        CanError::Dbc(message)
                    }
                });
                DbcMessage {
                    name: m.name.clone(),
                    id,
                    extended,
                    line,
                    spec,
                }
            })
            .collect::<Vec<DbcMessage>>();
        // Two messages with one identifier: a receiver cannot tell them apart, and decoding
        // takes the first. The later one is not usable, and says whose identifier it took.
        let mut messages = messages;
        for k in 1..messages.len() {
            let (id, extended) = (messages[k].id, messages[k].extended);
            if let Some(first) = messages[..k]
                .iter()
                .find(|m| m.id == id && m.extended == extended)
            {
                let message = format!(
                    "message {}: its identifier 0x{id:03X} is message {}'s{}; frames with it \
                     decode as {}",
                    messages[k].name,
                    first.name,
                    if first.line > 0 {
                        format!(" (line {})", first.line)
                    } else {
                        String::new()
                    },
                    first.name
                );
                let line = messages[k].line;
                messages[k].spec = Err(if line > 0 {
                    CanError::DbcAt {
                        line,
                        column: 1,
                        message,
                    }
                } else {
                    CanError::Dbc(message)
                });
            }
        }
        Ok(Self { messages })
    }

    /// Reads a DBC file. DBC files are often Windows-1252; bytes outside ASCII (which occur
    /// in comments and value names) are read as `?`.
    ///
    /// # Errors
    /// An unreadable file, or as [`Database::parse`], prefixed with the file's path.
    pub fn from_file(path: &Path) -> Result<Self, CanError> {
        let text = ron_span::input::read_bounded(path, ron_span::input::MAX_TEXT_BYTES)
            .map_err(|e| CanError::Dbc(format!("{}: {e}", path.display())))?;
        let text: String = text
            .iter()
            .map(|&b| if b.is_ascii() { b as char } else { '?' })
            .collect();
        Self::parse(&text).map_err(|e| at_file(path, e))
    }

    /// The frame description of message `name`.
    ///
    /// # Errors
    /// No such message (with the first names the file has), or one that is not a valid frame.
    pub fn message(&self, name: &str) -> Result<&FrameSpec, CanError> {
        match self.messages.iter().find(|m| m.name == name) {
            Some(m) => m.spec.as_ref().map_err(Clone::clone),
            None => {
                let names: Vec<&str> = self
                    .messages
                    .iter()
                    .map(|m| m.name.as_str())
                    .take(20)
                    .collect();
                Err(CanError::Dbc(format!(
                    "no message {name} in the DBC (first messages: {})",
                    names.join(", ")
                )))
            }
        }
    }

    /// The message with this identifier: a standard and an extended identifier of the same
    /// number are different messages.
    #[must_use]
    pub fn by_id(&self, id: u32, extended: bool) -> Option<&DbcMessage> {
        self.messages
            .iter()
            .find(|m| m.id == id && m.extended == extended)
    }
}
