//! Source positions of values inside a RON document, for validation messages.
//!
//! serde forgets where a value came from, so after `ron` has parsed a document successfully we
//! scan it once more with this small structural reader and look up the line and column of the
//! value a validation message is about (`birdseye.m_per_px`, `elements[3].length_m`); and the
//! other way, the field a position lies in, to name the field of ron's own error about a value
//! of the wrong type ([`name_position`]).
//!
//! Hand-written: neither `ron` nor serde offer spans of deserialized values. One crate for the
//! whole workspace, since fuzzy-engine, lane-vision and park-sim may not depend on each other:
//! rulesets (`rules[0].cells[3].1[5]`), cameras and pipelines (`birdseye.m_per_px`, a field
//! inside `Some((offset_m: 0.2))`), scenarios and tracks (`elements[3].length_m`), and the
//! controller's own files all locate their values here.
//!
//! Also the workspace's one bounded reader of input files ([`input`]), for the same reason:
//! every crate depends on this one.

#![deny(missing_docs)]

pub mod input;

/// A 1-based line and column in a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Position {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub column: usize,
}

/// One step of a path into a RON document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Seg {
    /// A named field of a struct.
    Field(&'static str),
    /// An element of a list or tuple.
    Index(usize),
}

/// The path as written in messages: `elements[3].length_m`.
#[must_use]
pub fn path_name(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Field(name) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(name);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

/// A value that failed validation: where it is in the document and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// The value's path from the document's root.
    pub path: Vec<Seg>,
    /// What is wrong, with the value.
    pub message: String,
}

impl Problem {
    /// A problem of the value at `path`.
    #[must_use]
    pub fn new(path: Vec<Seg>, message: impl Into<String>) -> Self {
        Self {
            path,
            message: message.into(),
        }
    }

    /// The same problem one level down, under `parent` (`vehicle` + `wheelbase_m`).
    #[must_use]
    pub fn under(mut self, parent: &[Seg]) -> Self {
        self.path.splice(0..0, parent.iter().cloned());
        self
    }

    /// The field's name as messages write it.
    #[must_use]
    pub fn field(&self) -> String {
        path_name(&self.path)
    }
}

impl Problem {
    /// This problem at its line and column in `text`, the RON it was read from (`file` names
    /// it in messages).
    #[must_use]
    pub fn locate(&self, text: &str, file: &str) -> Located {
        let at = SourceMap::new(text).locate(&self.path);
        Located {
            file: file.to_string(),
            line: at.line,
            column: at.column,
            field: self.field(),
            message: self.message.clone(),
        }
    }
}

/// A [`Problem`] where its file has it: `file:line:column: field: message`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Located {
    /// File name.
    pub file: String,
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1.
    pub column: usize,
    /// The value's path (`birdseye.m_per_px`, `elements[3].length_m`).
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl std::fmt::Display for Located {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}: {}",
            self.file, self.line, self.column, self.field, self.message
        )
    }
}

impl std::error::Error for Located {}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.field(), self.message)
    }
}

/// Nesting deeper than this is not followed (ron itself refuses far less deep documents).
const MAX_DEPTH: usize = 256;

#[derive(Debug)]
enum Kind {
    Scalar,
    /// Named fields: the name, where the name is written, the value.
    Struct(Vec<(String, Position, Node)>),
    /// Elements, and how they are written.
    Seq(Vec<Node>, Brackets),
}

/// How a sequence is written: its elements are named differently in messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Brackets {
    /// `[a, b]`: elements by index.
    List,
    /// `(a, b)`, `Some(a)`, `Name(a)`: a tuple; with one element, the value it wraps.
    Parens,
    /// `{k: v}`: keys and values alternate; named by entry.
    Map,
}

#[derive(Debug)]
struct Node {
    pos: Position,
    /// Just past the value's last character.
    end: Position,
    kind: Kind,
}

/// The structure of a RON document with the position of every value.
#[derive(Debug)]
pub struct SourceMap {
    root: Option<Node>,
}

impl SourceMap {
    /// Scans `text`; a document the scanner cannot follow yields a map that finds nothing.
    #[must_use]
    pub fn new(text: &str) -> Self {
        let mut r = Reader {
            chars: text.chars().collect(),
            i: 0,
            line: 1,
            column: 1,
        };
        r.skip_trivia();
        while r.peek() == Some('#') {
            r.skip_attribute();
            r.skip_trivia();
        }
        Self { root: r.value(0) }
    }

    /// The position of the value at `path`, or of its deepest ancestor that exists.
    #[must_use]
    pub fn locate(&self, path: &[Seg]) -> Position {
        let Some(mut node) = self.root.as_ref() else {
            return Position { line: 1, column: 1 };
        };
        for seg in path {
            let next = match (seg, &node.kind) {
                (Seg::Field(name), Kind::Struct(fields)) => {
                    fields.iter().find(|(n, _, _)| n == name).map(|(_, _, v)| v)
                }
                (Seg::Index(i), Kind::Seq(items, _)) => items.get(*i),
                // `Some((a: 1))` and newtype variants wrap the struct in a one-element tuple:
                // a field is looked up inside it.
                (Seg::Field(name), Kind::Seq(items, _)) if items.len() == 1 => match &items[0].kind
                {
                    Kind::Struct(fields) => {
                        fields.iter().find(|(n, _, _)| n == name).map(|(_, _, v)| v)
                    }
                    _ => None,
                },
                _ => None,
            };
            match next {
                Some(n) => node = n,
                None => break,
            }
        }
        node.pos
    }

    /// The path, as messages write it, of the innermost field or element whose text holds
    /// `at`: a field's from its name to its value's end, an element's its value, a map entry's
    /// from its key to its value's end. `None` where `at` lies outside every field (before the
    /// first, or past a struct's last value, where ron reports a missing field), or the
    /// scanner could not follow the document. The value inside `Some(...)` or a newtype
    /// variant is looked into, as [`SourceMap::locate`] does, without an index of its own.
    #[must_use]
    pub fn path_at(&self, at: Position) -> Option<String> {
        let key = |p: Position| (p.line, p.column);
        let holds = |from: Position, to: Position| key(from) <= key(at) && key(at) < key(to);
        let mut node = self.root.as_ref()?;
        let mut path = String::new();
        loop {
            node = match &node.kind {
                Kind::Struct(fields) => {
                    let Some((name, _, value)) =
                        fields.iter().find(|(_, name_at, v)| holds(*name_at, v.end))
                    else {
                        break;
                    };
                    if !path.is_empty() {
                        path.push('.');
                    }
                    path.push_str(name);
                    value
                }
                Kind::Seq(items, Brackets::Parens) if items.len() == 1 => &items[0],
                Kind::Seq(items, Brackets::Map) => {
                    let Some(k) = (0..items.len() / 2)
                        .find(|&k| holds(items[2 * k].pos, items[2 * k + 1].end))
                    else {
                        break;
                    };
                    path.push_str(&format!("[{k}]"));
                    let (key_node, value) = (&items[2 * k], &items[2 * k + 1]);
                    if holds(value.pos, value.end) {
                        value
                    } else if holds(key_node.pos, key_node.end) {
                        key_node
                    } else {
                        break;
                    }
                }
                Kind::Seq(items, _) => {
                    let Some((i, item)) =
                        items.iter().enumerate().find(|(_, n)| holds(n.pos, n.end))
                    else {
                        break;
                    };
                    path.push_str(&format!("[{i}]"));
                    item
                }
                Kind::Scalar => break,
            };
        }
        (!path.is_empty()).then_some(path)
    }
}

/// RON's `message` about a document it could not read as its type, at `line` and `column` of
/// `text`, led by the path of the field it is about where [`SourceMap::path_at`] finds one:
/// `exposure.min_contrast: Expected float`. ron names a misspelled or missing field, but not
/// the field whose value has the wrong type.
///
/// A text nested deeper than [`NAMING_MAX_DEPTH`] (counted without recursion) is not scanned:
/// ron refuses such texts for their depth, and the scanner's recursion would need more stack
/// than a reader on a small thread has.
#[must_use]
pub fn name_position(
    text: &str,
    line: usize,
    column: usize,
    message: impl std::fmt::Display,
) -> String {
    let message = message.to_string();
    if nesting_depth(text) > NAMING_MAX_DEPTH {
        return message;
    }
    match SourceMap::new(text).path_at(Position { line, column }) {
        // ron names an unknown top-level field itself.
        Some(path) if !message.contains(&format!("named `{path}`")) => {
            format!("{path}: {message}")
        }
        _ => message,
    }
}

/// How deeply nested, in brackets of any kind, a text may be for [`name_position`] to name a
/// field in it: far deeper than any configuration, camera or ruleset file is written.
pub const NAMING_MAX_DEPTH: usize = 32;

/// The deepest nesting of `(`, `[` and `{` in `text`, outside strings and comments, counted
/// in one pass without recursion.
fn nesting_depth(text: &str) -> usize {
    let (mut depth, mut deepest) = (0usize, 0usize);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '(' | '[' | '{' => {
                depth += 1;
                deepest = deepest.max(depth);
            }
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            '"' => {
                while let Some(c) = chars.next() {
                    match c {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        _ => {}
                    }
                }
            }
            '/' if chars.peek() == Some(&'/') => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
            }
            '/' if chars.peek() == Some(&'*') => {
                chars.next();
                let mut prev = ' ';
                for c in chars.by_ref() {
                    if prev == '*' && c == '/' {
                        break;
                    }
                    prev = c;
                }
            }
            _ => {}
        }
    }
    deepest
}

struct Reader {
    chars: Vec<char>,
    i: usize,
    line: usize,
    column: usize,
}

impl Reader {
    fn peek(&self) -> Option<char> {
        self.chars.get(self.i).copied()
    }

    fn peek_at(&self, k: usize) -> Option<char> {
        self.chars.get(self.i + k).copied()
    }

    fn bump(&mut self) -> Option<char> {
        let c = self.peek()?;
        self.i += 1;
        if c == '\n' {
            self.line += 1;
            self.column = 1;
        } else {
            self.column += 1;
        }
        Some(c)
    }

    fn pos(&self) -> Position {
        Position {
            line: self.line,
            column: self.column,
        }
    }

    fn skip_trivia(&mut self) {
        loop {
            match (self.peek(), self.peek_at(1)) {
                (Some(c), _) if c.is_whitespace() => {
                    self.bump();
                }
                (Some('/'), Some('/')) => {
                    while let Some(c) = self.bump() {
                        if c == '\n' {
                            break;
                        }
                    }
                }
                (Some('/'), Some('*')) => {
                    self.bump();
                    self.bump();
                    let mut depth = 1usize;
                    while depth > 0 {
                        match (self.bump(), self.peek()) {
                            (None, _) => return,
                            (Some('*'), Some('/')) => {
                                self.bump();
                                depth -= 1;
                            }
                            (Some('/'), Some('*')) => {
                                self.bump();
                                depth += 1;
                            }
                            _ => {}
                        }
                    }
                }
                _ => return,
            }
        }
    }

    fn skip_attribute(&mut self) {
        let mut depth = 0usize;
        while let Some(c) = self.bump() {
            match c {
                '[' => depth += 1,
                ']' => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        return;
                    }
                }
                _ => {}
            }
        }
    }

    fn ident(&mut self) -> String {
        let mut s = String::new();
        while let Some(c) = self.peek() {
            if c.is_alphanumeric() || c == '_' {
                s.push(c);
                self.bump();
            } else {
                break;
            }
        }
        s
    }

    fn string(&mut self) {
        self.bump();
        while let Some(c) = self.bump() {
            match c {
                '\\' => {
                    self.bump();
                }
                '"' => return,
                _ => {}
            }
        }
    }

    fn raw_string(&mut self) {
        self.bump(); // r
        let mut hashes = 0usize;
        while self.peek() == Some('#') {
            self.bump();
            hashes += 1;
        }
        self.bump(); // opening quote
        while let Some(c) = self.bump() {
            if c == '"' && (0..hashes).all(|k| self.peek_at(k) == Some('#')) {
                for _ in 0..hashes {
                    self.bump();
                }
                return;
            }
        }
    }

    fn value(&mut self, depth: usize) -> Option<Node> {
        if depth > MAX_DEPTH {
            return None;
        }
        self.skip_trivia();
        let pos = self.pos();
        let c = self.peek()?;
        let kind = match c {
            '"' => {
                self.string();
                Kind::Scalar
            }
            'r' if matches!(self.peek_at(1), Some('#' | '"')) => {
                self.raw_string();
                Kind::Scalar
            }
            '\'' => {
                self.bump();
                if self.bump() == Some('\\') {
                    self.bump();
                }
                self.bump();
                Kind::Scalar
            }
            '[' => {
                self.bump();
                Kind::Seq(self.elements(']', depth)?, Brackets::List)
            }
            '{' => {
                self.bump();
                // Maps are located by entry index; keys and values alternate.
                Kind::Seq(self.map_entries(depth)?, Brackets::Map)
            }
            '(' => self.parens(depth)?,
            c if c.is_alphabetic() || c == '_' => {
                self.ident();
                self.skip_trivia();
                if self.peek() == Some('(') {
                    self.parens(depth)?
                } else {
                    Kind::Scalar
                }
            }
            _ => {
                while let Some(c) = self.peek() {
                    if c.is_alphanumeric() || matches!(c, '.' | '+' | '-' | '_') {
                        self.bump();
                    } else {
                        break;
                    }
                }
                if self.pos() == pos {
                    return None;
                }
                Kind::Scalar
            }
        };
        Some(Node {
            pos,
            end: self.pos(),
            kind,
        })
    }

    /// `( ... )`: named fields make a struct, anything else a tuple.
    fn parens(&mut self, depth: usize) -> Option<Kind> {
        self.bump();
        self.skip_trivia();
        let save = (self.i, self.line, self.column);
        let first = self.ident();
        self.skip_trivia();
        let is_struct =
            !first.is_empty() && self.peek() == Some(':') && self.peek_at(1) != Some(':');
        (self.i, self.line, self.column) = save;
        if !is_struct {
            return Some(Kind::Seq(self.elements(')', depth)?, Brackets::Parens));
        }
        let mut fields = Vec::new();
        loop {
            self.skip_trivia();
            if self.peek() == Some(')') {
                self.bump();
                return Some(Kind::Struct(fields));
            }
            let at = self.pos();
            let name = self.ident();
            if name.is_empty() {
                return None;
            }
            self.skip_trivia();
            if self.bump() != Some(':') {
                return None;
            }
            let v = self.value(depth + 1)?;
            fields.push((name, at, v));
            self.skip_trivia();
            match self.peek() {
                Some(',') => {
                    self.bump();
                }
                Some(')') => {}
                _ => return None,
            }
        }
    }

    fn elements(&mut self, close: char, depth: usize) -> Option<Vec<Node>> {
        let mut items = Vec::new();
        loop {
            self.skip_trivia();
            if self.peek() == Some(close) {
                self.bump();
                return Some(items);
            }
            items.push(self.value(depth + 1)?);
            self.skip_trivia();
            match self.peek() {
                Some(',') => {
                    self.bump();
                }
                Some(c) if c == close => {}
                _ => return None,
            }
        }
    }

    fn map_entries(&mut self, depth: usize) -> Option<Vec<Node>> {
        let mut items = Vec::new();
        loop {
            self.skip_trivia();
            if self.peek() == Some('}') {
                self.bump();
                return Some(items);
            }
            items.push(self.value(depth + 1)?);
            self.skip_trivia();
            if self.bump() != Some(':') {
                return None;
            }
            items.push(self.value(depth + 1)?);
            self.skip_trivia();
            match self.peek() {
                Some(',') => {
                    self.bump();
                }
                Some('}') => {}
                _ => return None,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Position, Seg, SourceMap};

    #[test]
    fn locates_fields_elements_and_tuples() {
        let text = "// header\n(\n  name: \"x\",\n  items: [\n    A(v: 1),\n    B(v: \"two\", w: [3, 4]),\n  ],\n  pairs: [(\"k\", [\"a\", \"b\"])],\n)";
        let map = SourceMap::new(text);
        assert_eq!(
            map.locate(&[Seg::Field("name")]),
            Position { line: 3, column: 9 }
        );
        assert_eq!(
            map.locate(&[
                Seg::Field("items"),
                Seg::Index(1),
                Seg::Field("w"),
                Seg::Index(1)
            ]),
            Position {
                line: 6,
                column: 24
            }
        );
        assert_eq!(
            map.locate(&[
                Seg::Field("pairs"),
                Seg::Index(0),
                Seg::Index(1),
                Seg::Index(1)
            ]),
            Position {
                line: 8,
                column: 23
            }
        );
        // A missing field falls back to its parent.
        assert_eq!(
            map.locate(&[Seg::Field("items"), Seg::Index(0), Seg::Field("nope")]),
            Position { line: 5, column: 5 }
        );
    }

    #[test]
    fn finds_fields_inside_some_and_names_paths() {
        let text = "(\n  ridge: Some((offset_m: 0.2, min_contrast: 40)),\n)";
        let map = SourceMap::new(text);
        let path = [Seg::Field("ridge"), Seg::Field("min_contrast")];
        assert_eq!(
            map.locate(&path),
            Position {
                line: 2,
                column: 45
            }
        );
        assert_eq!(super::path_name(&path), "ridge.min_contrast");
        assert_eq!(
            super::path_name(&[
                Seg::Field("elements"),
                Seg::Index(3),
                Seg::Field("length_m")
            ]),
            "elements[3].length_m"
        );
    }

    #[test]
    fn names_the_field_a_position_lies_in() {
        let text = "(\n  birdseye: (left_m: -4.0, m_per_px: \"x\"),\n  exposure: Some((gain: 4.0, min_contrast: \"0.2\")),\n  lines: [(name: \"left\"), (name: 3.0)],\n)";
        let map = SourceMap::new(text);
        let at = |line, column| map.path_at(Position { line, column });
        // On a value, on the space before it (where ron reports a wrong type), on its name.
        assert_eq!(at(2, 38).as_deref(), Some("birdseye.m_per_px"));
        assert_eq!(at(2, 37).as_deref(), Some("birdseye.m_per_px"));
        assert_eq!(at(2, 28).as_deref(), Some("birdseye.m_per_px"));
        assert_eq!(at(2, 14).as_deref(), Some("birdseye.left_m"));
        assert_eq!(at(2, 13).as_deref(), Some("birdseye"));
        // Inside `Some((...))`, with no index of its own.
        assert_eq!(at(3, 45).as_deref(), Some("exposure.min_contrast"));
        // An element of a list, and a field inside it.
        assert_eq!(at(4, 34).as_deref(), Some("lines[1].name"));
        // Before every field, and in a document the scanner cannot follow: nothing.
        assert_eq!(at(1, 1), None);
        assert_eq!(
            SourceMap::new("(a: [1, 2").path_at(Position { line: 1, column: 6 }),
            None
        );
        assert_eq!(
            super::name_position(text, 2, 37, "Expected float"),
            "birdseye.m_per_px: Expected float"
        );
        assert_eq!(super::name_position("(a: [1", 1, 5, "Expected"), "Expected");
    }

    #[test]
    fn past_a_value_its_parent_is_named_and_wrappers_keep_their_meaning() {
        let at = |text: &str, line, column| SourceMap::new(text).path_at(Position { line, column });
        // A struct's closing paren (where ron reports a missing field) is the struct's, not
        // its last field's; past the document's end, nothing.
        let text = "(\n  steering: (max_deg: 30.0, rate: 5.0),\n  speed: 2.0,\n)";
        assert_eq!(at(text, 2, 38).as_deref(), Some("steering"));
        assert_eq!(at(text, 2, 37).as_deref(), Some("steering.rate"));
        assert_eq!(at(text, 4, 2), None);
        // A list of one struct keeps its index; `Some(x)` and `Some((a, b))` add none.
        let text = "(lines: [(name: 3)], peak: Some(\"a\"), width: Some((2.5, x)))";
        assert_eq!(at(text, 1, 17).as_deref(), Some("lines[0].name"));
        assert_eq!(at(text, 1, 33).as_deref(), Some("peak"));
        assert_eq!(at(text, 1, 57).as_deref(), Some("width[1]"));
        // A map's entries by their index, key and value alike.
        let text = "(choices: {0: \"drive\", 1: 2}, k: 1)";
        assert_eq!(at(text, 1, 27).as_deref(), Some("choices[1]"));
        assert_eq!(at(text, 1, 15).as_deref(), Some("choices[0]"));
        // An unknown top-level field is named once, by ron.
        assert_eq!(
            super::name_position("(bogus: 1)", 1, 2, "Unexpected field named `bogus`"),
            "Unexpected field named `bogus`"
        );
    }

    #[test]
    fn a_text_nested_too_deep_is_not_scanned_for_a_name() {
        let deep = format!("(a: {}1{})", "[".repeat(40), "]".repeat(40));
        assert_eq!(super::nesting_depth(&deep), 41);
        assert_eq!(super::name_position(&deep, 1, 5, "too deep"), "too deep");
        // Brackets in strings and comments do not count.
        let text = "(a: \"((((\", // [[[[\n b: /* {{{ */ [1])";
        assert_eq!(super::nesting_depth(text), 2);
        assert_eq!(super::name_position(text, 2, 5, "Expected"), "b: Expected");
        // A deep text is answered on a small stack without overflowing it.
        let deep = format!("(a: {}1{})", "[".repeat(100_000), "]".repeat(100_000));
        let named = std::thread::Builder::new()
            .stack_size(64 * 1024)
            .spawn(move || super::name_position(&deep, 1, 5, "x"))
            .expect("thread")
            .join()
            .expect("no overflow");
        assert_eq!(named, "x");
    }

    #[test]
    fn survives_garbage() {
        let map = SourceMap::new("(a: [1, 2");
        assert_eq!(
            map.locate(&[Seg::Field("a")]),
            Position { line: 1, column: 1 }
        );
    }
}
