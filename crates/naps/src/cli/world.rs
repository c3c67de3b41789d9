//! `naps world` (owned by the scenario work; stub).
use super::Failure;

/// Arguments of `naps world`.
#[derive(Debug, clap::Args)]
pub(crate) struct Args {}

pub(crate) fn run(_args: Args) -> Result<(), Failure> {
    Err(Failure::runtime("naps world is not implemented yet"))
}
