//! `naps config` (owned by the scenario work; stub).
use super::Failure;

/// Arguments of `naps config`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {}

pub(crate) fn run(_args: Args) -> Result<(), Failure> {
    Err(Failure::runtime("naps config is not implemented yet"))
}
