//! One error type for the library. Every variant says which input was bad and why;
//! `exit_code` maps it to the command line's convention (2 bad input, 1 run time,
//! 130 for a run the caller cancelled; the binary refines that by the signal).

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{file}: cannot read: {reason}")]
    Read { file: PathBuf, reason: String },

    #[error("{file}: {element}: {reason}")]
    Model { file: PathBuf, element: String, reason: String },

    #[error("{file}: {location}key `{key}`: {reason}")]
    Scenario { file: PathBuf, location: String, key: String, reason: String },

    /// A machine log's bad column or row (`at` is "row N (line L): " or empty).
    #[error("{file}: {at}column `{column}`: {reason}")]
    Log { file: PathBuf, at: String, column: String, reason: String },

    /// A point outside the workspace (the message says where and why).
    #[error("{0}")]
    Unreachable(String),

    #[error("invalid input: {0}")]
    Input(String),

    #[error("{file}: cannot write: {reason}")]
    Write { file: PathBuf, reason: String },

    #[error("run failed: {0}")]
    Runtime(String),

    /// The caller cancelled (a `CancelToken`): the work finished so far is kept.
    #[error("stopped: {0}")]
    Cancelled(String),
}

impl Error {
    /// 2 for bad input, 1 for failures at run time, 130 when cancelled.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Cancelled(_) => 130,
            Error::Runtime(_) | Error::Write { .. } => 1,
            _ => 2,
        }
    }

    pub fn model(file: &std::path::Path, element: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Model { file: file.to_path_buf(), element: element.into(), reason: reason.into() }
    }
}

pub type Result<T> = std::result::Result<T, Error>;
