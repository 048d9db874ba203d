//! The CLI's one error type: printed once, as one line, with exit status 2.

use std::path::Path;

use stewart_model::ModelError;

/// Everything a command can fail with.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The engine refused an input (names the field and its range).
    #[error("{0}")]
    Model(#[from] ModelError),
    /// The engine refused what a file holds: the path, then the engine's message.
    #[error("{path}: {source}")]
    InFile {
        /// The file.
        path: String,
        /// What is wrong in it.
        source: ModelError,
    },
    /// A flag's value or a combination of flags that the command cannot take.
    #[error("{0}")]
    Usage(String),
    /// A file could not be read or written.
    #[error("{0}")]
    Io(String),
    /// Standard output was closed by its reader (`stewart ... | head`): the command ends
    /// quietly, as Unix tools do.
    #[error("the output was closed")]
    BrokenPipe,
}

/// The exit status of a tool whose output was closed (128 + SIGPIPE, as a shell reports one
/// that the signal ended).
pub const BROKEN_PIPE_STATUS: u8 = 141;

/// Whether a panic's message is the standard library's "failed printing to stdout: Broken
/// pipe" (`println!` into a closed pipe).
pub fn is_broken_pipe_panic(message: &str) -> bool {
    message.contains("Broken pipe") || message.contains("os error 32")
}

impl CliError {
    /// Wraps an engine error about a file's contents.
    pub fn in_file(path: &Path) -> impl FnOnce(ModelError) -> Self + '_ {
        move |source| Self::InFile {
            path: path.display().to_string(),
            source,
        }
    }
}
