//! Errors a user can act on: every message names the file and the problem in one line.

use std::path::Path;

/// What went wrong. `BadInput` is the user's file (exit code 2); `Internal` is ours (exit code 1).
#[derive(thiserror::Error, Debug)]
pub enum Error {
    /// The input cannot be rigged: unreadable, malformed, or not a human shape.
    #[error("{path}: {msg}")]
    BadInput { path: String, msg: String },
    /// Writing an output failed (disk full, permissions, existing file without --force).
    #[error("{path}: {msg}")]
    Output { path: String, msg: String },
    /// A bug or an unexpected state in slicerig itself.
    #[error("internal error: {0}")]
    Internal(String),
}

impl Error {
    pub fn bad_input(path: impl AsRef<Path>, msg: impl Into<String>) -> Self {
        Error::BadInput {
            path: path.as_ref().display().to_string(),
            msg: msg.into(),
        }
    }
    pub fn output(path: impl AsRef<Path>, msg: impl Into<String>) -> Self {
        Error::Output {
            path: path.as_ref().display().to_string(),
            msg: msg.into(),
        }
    }
    /// Process exit code: 2 for bad input, 1 for everything else.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::BadInput { .. } => 2,
            _ => 1,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
