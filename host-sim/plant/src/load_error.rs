//! The error of loading an arm: the file and what was wrong with it (field and line where
//! known). Its own module so `load` and `urdf` both use it without importing each other back.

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
