//! The error of loading an arm: the file and what was wrong with it (field and line where
//! known). Its own module so `load` and `urdf` both use it without importing each other back;
//! [`field_line`] finds the line of a TOML field (drives files here, scenarios in host-sim).

use std::path::{Path, PathBuf};

/// A file that could not be turned into an arm.
#[derive(Debug)]
pub struct LoadError {
    /// The offending file.
    pub file: PathBuf,
    /// What was wrong (with field and line where known).
    pub message: String,
}

impl std::fmt::Display for LoadError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.message)
    }
}
impl std::error::Error for LoadError {}

pub(crate) fn err(file: &Path, message: impl Into<String>) -> LoadError {
    LoadError { file: file.to_path_buf(), message: message.into() }
}

/// The 1-based line of `field` (`key` at the top level, `table.key` in `[table]`,
/// `table[k].key` in the `k`-th `[[table]]`, from 0) in the TOML `text`: a line `key = …` in
/// that table. `None` if it is not written there (a default).
pub fn field_line(text: &str, field: &str) -> Option<usize> {
    let (table, key) = field.rsplit_once('.').unwrap_or(("", field));
    let (table, entry) = match table.strip_suffix(']').and_then(|t| t.rsplit_once('[')) {
        Some((t, k)) => (t, Some(k.parse::<usize>().ok()?)),
        None => (table, None),
    };
    let mut current = String::new();
    // Entries of the `[[table]]` array seen so far, and whether we are in the one asked for.
    let (mut seen, mut in_entry) = (0, entry.is_none());
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(header) = t.strip_prefix("[[").and_then(|h| h.split("]]").next()) {
            current = header.trim().to_string();
            in_entry = current == table && entry == Some(seen);
            seen += usize::from(current == table);
        } else if let Some(header) = t.strip_prefix('[').and_then(|h| h.split(']').next()) {
            current = header.trim().to_string();
            in_entry = entry.is_none();
        } else if in_entry
            && current == table
            && t.strip_prefix(key).is_some_and(|rest| rest.trim_start().starts_with('='))
        {
            return Some(i + 1);
        }
    }
    None
}
