//! Shared helpers of the tasks.

/// A task failure: printed, then the process exits with `code`.
#[derive(Debug)]
pub struct Failure {
    /// Exit code (1 runtime, 2 usage).
    pub code: u8,
    /// Message.
    pub message: String,
}

impl Failure {
    /// A usage error (exit code 2).
    pub fn usage(message: impl Into<String>) -> Self {
        Self { code: 2, message: message.into() }
    }

    /// A runtime failure (exit code 1).
    pub fn runtime(message: impl Into<String>) -> Self {
        Self { code: 1, message: message.into() }
    }
}
