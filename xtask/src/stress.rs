//! `cargo xtask stress` (being built).

use crate::util::Failure;

/// Runs the task.
pub fn main(_args: &[String]) -> Result<(), Failure> {
    Err(Failure::runtime("cargo xtask stress is not available yet"))
}
