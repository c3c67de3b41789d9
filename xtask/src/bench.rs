//! `cargo xtask bench` (being built).

use crate::util::Failure;

/// Runs the task.
pub fn main(_args: &[String]) -> Result<(), Failure> {
    Err(Failure::runtime("cargo xtask bench is not available yet"))
}
