//! `cargo xtask reproduce` (being built).

use crate::util::Failure;

/// Runs the task.
pub fn main(_args: &[String]) -> Result<(), Failure> {
    Err(Failure::runtime("cargo xtask reproduce is not available yet"))
}
