//! Errors of reading a case: each names the file, the (dotted) key, the value and what was
//! expected, and where the key is written in the file, the line and column.
//!
//! toml's own errors (syntax, type, unknown or missing key) carry a byte span; the key at that
//! span is found by walking the document with `toml_edit` (which keeps the spans of keys and
//! values), or, when the text does not parse at all, from the line itself and the table header
//! above it.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A case file that cannot be used, and why.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {kind}", path.display(), Location(*position))]
pub struct CaseError {
    /// The case file.
    pub path: PathBuf,
    /// Line and column (1-based) of the offending key or value, when it is in the file.
    pub position: Option<(usize, usize)>,
    pub kind: CaseErrorKind,
}

/// What is wrong. Every check of `docs/CASE_FORMAT.md` produces one of these with its own
/// `expected` text.
#[derive(Debug, thiserror::Error)]
pub enum CaseErrorKind {
    #[error("cannot read the case file: {0}")]
    Read(std::io::Error),
    /// TOML syntax, a wrong type, an unknown or a missing key (the message is toml's).
    #[error("{}{message}", KeyPrefix(key.as_deref()))]
    Toml {
        key: Option<String>,
        message: String,
    },
    /// A value outside its physical or numerical range.
    #[error("`{key}` = {value}: expected {expected}")]
    Invalid {
        key: String,
        value: String,
        expected: String,
    },
    /// Two alternatives of which exactly one must be given.
    #[error("{}", exactly_one_message(first, second, *both))]
    ExactlyOne {
        first: String,
        second: String,
        /// `true`: both were given; `false`: neither.
        both: bool,
    },
}

impl CaseError {
    /// An error about `kind`, located at the key it names if the key is written in `text`.
    pub(crate) fn at_key(path: &Path, text: &str, kind: CaseErrorKind) -> Self {
        let key = match &kind {
            CaseErrorKind::Invalid { key, .. } => Some(key.as_str()),
            CaseErrorKind::ExactlyOne { first, second, .. } => {
                Some(if key_span(text, first).is_some() {
                    first.as_str()
                } else {
                    second.as_str()
                })
            }
            _ => None,
        };
        let position = key
            .and_then(|k| key_span(text, k))
            .map(|span| line_column(text, span.start));
        CaseError {
            path: path.to_path_buf(),
            position,
            kind,
        }
    }

    /// A toml error (syntax, type, unknown or missing key), with the dotted key it is about.
    pub(crate) fn from_toml(path: &Path, text: &str, err: &toml::de::Error) -> Self {
        let message = err.message().trim().to_string();
        let mut span = err.span();
        let key = match quoted_after(&message, "missing field") {
            // A missing key is reported with the span of its table (empty at the top level).
            Some(field) => match span.as_ref().and_then(|s| table_with_span(text, s)) {
                Some(table) => Some(format!("{table}.{field}")),
                None => {
                    span = None;
                    Some(field.to_string())
                }
            },
            None => span.as_ref().and_then(|s| key_at(text, s.start)),
        };
        CaseError {
            path: path.to_path_buf(),
            position: span.map(|s| line_column(text, s.start)),
            kind: CaseErrorKind::Toml { key, message },
        }
    }

    pub(crate) fn read(path: &Path, err: std::io::Error) -> Self {
        CaseError {
            path: path.to_path_buf(),
            position: None,
            kind: CaseErrorKind::Read(err),
        }
    }

    /// The dotted key the error is about, if any.
    pub fn key(&self) -> Option<&str> {
        match &self.kind {
            CaseErrorKind::Invalid { key, .. } => Some(key),
            CaseErrorKind::Toml { key, .. } => key.as_deref(),
            CaseErrorKind::ExactlyOne { first, .. } => Some(first),
            CaseErrorKind::Read(_) => None,
        }
    }
}

fn exactly_one_message(first: &str, second: &str, both: bool) -> String {
    if both {
        format!("`{first}` and `{second}` are both given: expected exactly one of them")
    } else {
        format!("neither `{first}` nor `{second}` is given: expected exactly one of them")
    }
}

struct Location(Option<(usize, usize)>);

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some((line, column)) => write!(f, ":{line}:{column}"),
            None => Ok(()),
        }
    }
}

struct KeyPrefix<'a>(Option<&'a str>);

impl fmt::Display for KeyPrefix<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(key) => write!(f, "`{key}`: "),
            None => Ok(()),
        }
    }
}

/// The text between the first pair of backquotes after `prefix` in `message`.
fn quoted_after<'a>(message: &'a str, prefix: &str) -> Option<&'a str> {
    let rest = &message[message.find(prefix)? + prefix.len()..];
    let start = rest.find('`')? + 1;
    let len = rest[start..].find('`')?;
    Some(&rest[start..start + len])
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

fn floor_char_boundary(text: &str, mut offset: usize) -> usize {
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// One key of the document: its dotted name, the span of the key and of its value (for a
/// table, its header).
struct Entry {
    key: String,
    key_span: Option<Range<usize>>,
    item_span: Option<Range<usize>>,
}

fn entries(text: &str) -> Option<Vec<Entry>> {
    let doc = toml_edit::ImDocument::parse(text).ok()?;
    let mut out = Vec::new();
    walk_table(doc.as_table(), "", &mut out);
    Some(out)
}

fn walk_table(table: &toml_edit::Table, prefix: &str, out: &mut Vec<Entry>) {
    for (name, _) in table.iter() {
        if let Some((key, item)) = table.get_key_value(name) {
            walk_item(key, item, prefix, out);
        }
    }
}

fn walk_item(key: &toml_edit::Key, item: &toml_edit::Item, prefix: &str, out: &mut Vec<Entry>) {
    let dotted = if prefix.is_empty() {
        key.get().to_string()
    } else {
        format!("{prefix}.{}", key.get())
    };
    out.push(Entry {
        key: dotted.clone(),
        key_span: key.span(),
        item_span: item.span(),
    });
    match item {
        toml_edit::Item::Table(t) => walk_table(t, &dotted, out),
        // `[[capsule]]`: the k-th table's keys are `capsule[k].KEY`, k from 1.
        toml_edit::Item::ArrayOfTables(a) => {
            for (k, t) in a.iter().enumerate() {
                let element = format!("{dotted}[{}]", k + 1);
                out.push(Entry {
                    key: element.clone(),
                    key_span: None,
                    item_span: t.span(),
                });
                walk_table(t, &element, out);
            }
        }
        toml_edit::Item::Value(toml_edit::Value::InlineTable(t)) => {
            for (name, _) in t.iter() {
                if let Some((k, i)) = t.get_key_value(name) {
                    walk_item(k, i, &dotted, out);
                }
            }
        }
        _ => {}
    }
}

/// Where `key` (dotted) is written in `text`.
fn key_span(text: &str, key: &str) -> Option<Range<usize>> {
    let entries = entries(text)?;
    let e = entries.into_iter().find(|e| e.key == key)?;
    e.key_span.or(e.item_span)
}

/// The dotted name of the table whose span is exactly `span`.
fn table_with_span(text: &str, span: &Range<usize>) -> Option<String> {
    entries(text)?
        .into_iter()
        .find(|e| e.item_span.as_ref() == Some(span))
        .map(|e| e.key)
}

/// The dotted key whose key or value contains byte `offset`: the innermost one.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let Some(entries) = entries(text) else {
        return key_from_line(text, offset);
    };
    let contains = |s: &Option<Range<usize>>| s.as_ref().is_some_and(|s| s.contains(&offset));
    entries
        .into_iter()
        .filter(|e| contains(&e.key_span) || contains(&e.item_span))
        .max_by_key(|e| e.key.matches('.').count())
        .map(|e| e.key)
}

/// For text that does not parse: the key written on the line of `offset` (before `=`),
/// under the last `[table]` header above it.
fn key_from_line(text: &str, offset: usize) -> Option<String> {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let line_start = text[..offset].rfind('\n').map_or(0, |p| p + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |p| offset + p);
    let line = text[line_start..line_end].trim();
    let mut table = None;
    for l in text[..line_start].lines() {
        let l = l.trim();
        if l.starts_with('[') {
            if let Some(end) = l.find(']') {
                table = Some(l[1..end].trim_matches(['[', ' ']).to_string());
            }
        }
    }
    if line.starts_with('[') {
        let end = line.find(']')?;
        return Some(line[1..end].trim_matches(['[', ' ']).to_string());
    }
    let key = line.split('=').next()?.trim();
    if key.is_empty() || key.starts_with('#') || !line.contains('=') {
        return table;
    }
    Some(match table {
        Some(t) if !t.is_empty() => format!("{t}.{key}"),
        _ => key.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"x\"\n[capsule]\npoisson_ratio = 0.6\ninner = { a = 1 }\n";

    #[test]
    fn finds_keys_and_their_lines() {
        let span = key_span(TEXT, "capsule.poisson_ratio").unwrap();
        assert_eq!(line_column(TEXT, span.start), (3, 1));
        let value_offset = TEXT.find("0.6").unwrap();
        assert_eq!(
            key_at(TEXT, value_offset).as_deref(),
            Some("capsule.poisson_ratio")
        );
        let inner = TEXT.find("a = 1").unwrap();
        assert_eq!(key_at(TEXT, inner).as_deref(), Some("capsule.inner.a"));
    }

    #[test]
    fn falls_back_to_the_line_when_the_text_does_not_parse() {
        let text = "[fluid]\ndensity = 1000.0\nviscosity = = 1\n";
        let offset = text.find("= 1\n").unwrap();
        assert_eq!(key_at(text, offset).as_deref(), Some("fluid.viscosity"));
    }

    #[test]
    fn line_column_counts_characters() {
        assert_eq!(line_column("ab\ncdé f", 8), (2, 5));
    }
}
