//! Helpers for tests of located validation messages, shared by lane-vision's and park-sim's
//! validation tests (park-sim includes this file by path).

use lane_vision::span::Located;

/// Line and column (from 1, in characters) of byte offset `at` of `text`.
pub fn line_column(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().unwrap_or("").chars().count() + 1;
    (line, column)
}

/// `text` with `from` replaced by `to` (`key: value`), and where the value now is.
pub fn edited(text: &str, from: &str, to: &str) -> (String, (usize, usize)) {
    let at = text
        .find(from)
        .unwrap_or_else(|| panic!("{from:?} not found"));
    let new = format!("{}{}{}", &text[..at], to, &text[at + from.len()..]);
    let value = at + to.find(": ").map_or(0, |k| k + 2);
    let position = line_column(&new, value);
    (new, position)
}

/// Asserts that `located` is in `file` at `at` and names `field`, and that its message reads
/// `file:line:column: field: ...`; returns what is wrong.
pub fn assert_located(located: &Located, file: &str, field: &str, at: (usize, usize)) -> String {
    assert_eq!(
        (
            located.file.as_str(),
            located.field.as_str(),
            (located.line, located.column)
        ),
        (file, field, at),
        "{located}"
    );
    assert!(
        located
            .to_string()
            .starts_with(&format!("{file}:{}:{}: {field}: ", at.0, at.1)),
        "{located}"
    );
    located.message.clone()
}
