//! TOML errors as `Error::Scenario`, with the line and column of the span and the
//! key that serde was reading when it failed.

use std::path::Path;

use crate::error::Error;

/// Line and column (1-based) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

pub fn toml_error(path: &Path, text: &str, e: toml::de::Error) -> Error {
    spanned_error(path, text, e.span(), e.message())
}

/// An error at a byte span of the text: the line, column and key found there.
pub fn spanned_error(path: &Path, text: &str, span: Option<std::ops::Range<usize>>, message: &str) -> Error {
    let location = span.as_ref().map(|s| {
        let (l, c) = line_col(text, s.start);
        format!("line {l}, column {c}: ")
    });
    let key = span.map(|s| key_at(text, s.start)).unwrap_or_default();
    Error::Scenario {
        file: path.to_path_buf(),
        location: location.unwrap_or_default(),
        key: if key.is_empty() { "<document>".into() } else { key },
        reason: message.trim().to_string(),
    }
}

/// Best-effort dotted key at a byte offset: the enclosing [table] plus the key on that line.
fn key_at(text: &str, offset: usize) -> String {
    let before = &text[..offset.min(text.len())];
    let table = before
        .lines()
        .rev()
        .find_map(|l| {
            let t = l.trim();
            t.strip_prefix("[[").and_then(|r| r.strip_suffix("]]")).or_else(|| t.strip_prefix('[').and_then(|r| r.strip_suffix(']')))
        })
        .map(|s| s.trim().to_string());
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let key = line.split('=').next().filter(|_| line.contains('=')).map(|k| k.trim().trim_matches('"').to_string());
    match (table, key) {
        (Some(t), Some(k)) if !k.starts_with('[') => format!("{t}.{k}"),
        (Some(t), _) => t,
        (None, Some(k)) => k,
        (None, None) => String::new(),
    }
}

/// Adds the line and column of the key's value to an error that names a key path
/// (`a.b[2].c`) but no location, when the document has that key.
pub fn locate(e: Error, doc: &toml::de::DeTable<'_>, text: &str) -> Error {
    match e {
        Error::Scenario { file, location, key, reason } if location.is_empty() => {
            let location = value_span(doc, &key).map_or(String::new(), |s| {
                let (l, c) = line_col(text, s.start);
                format!("line {l}, column {c}: ")
            });
            Error::Scenario { file, location, key, reason }
        }
        other => other,
    }
}

/// [`locate`] in the text of a document (parsed here; an unparsable one leaves `e` as it is).
pub fn locate_in(e: Error, text: &str) -> Error {
    match toml::de::DeTable::parse(text) {
        Ok(doc) => locate(e, doc.get_ref(), text),
        Err(_) => e,
    }
}

/// The span of the value at a dotted key path with optional `[i]` indices.
fn value_span(doc: &toml::de::DeTable<'_>, path: &str) -> Option<std::ops::Range<usize>> {
    use toml::de::DeValue;
    let mut segments = path.split('.');
    let first = segments.next()?;
    let (name, mut indices) = split_indices(first);
    let mut at = doc.get(name)?;
    loop {
        for i in indices {
            let DeValue::Array(items) = at.get_ref() else { return Some(at.span()) };
            at = items.get(i)?;
        }
        let Some(segment) = segments.next() else { return Some(at.span()) };
        let (name, rest) = split_indices(segment);
        let DeValue::Table(t) = at.get_ref() else { return Some(at.span()) };
        at = t.get(name)?;
        indices = rest;
    }
}

/// `table[1][2]` → ("table", [1, 2]).
fn split_indices(segment: &str) -> (&str, Vec<usize>) {
    let name = segment.split('[').next().unwrap_or(segment);
    let indices = segment.split('[').skip(1).filter_map(|i| i.trim_end_matches(']').parse().ok()).collect();
    (name, indices)
}
