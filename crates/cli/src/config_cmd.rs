//! `naps config`: print the effective configuration, or check a file.
use super::common::Failure;
use naps_scenario::Config;
use std::path::PathBuf;

/// The help text after the options of `naps config`.
const AFTER_HELP: &str = "\
A configuration file names only the keys it changes; it is merged over the
embedded baseline (Table 4.1 of the thesis plus the [choice]s of docs/MODEL.md), so

    [world]
    visibility = 0.5

is a complete file. Unknown keys, values of the wrong type and values that
break a rule are errors that name the key (and, for a file, the line and
column); they exit with code 2.

Examples:
  naps config --print > my.toml          # the baseline, every key commented
  naps config --print --config my.toml   # my.toml merged over the baseline
  naps config --check my.toml            # prints 'ok' or the first error";

/// Arguments of `naps config` (help text in [`AFTER_HELP`]).
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("action").required(true).args(["print", "check"])))]
#[command(after_help = AFTER_HELP)]
pub(crate) struct Args {
    /// Print the full effective configuration as canonical TOML: every key, its
    /// value, and a comment giving its unit and source ("Table 4.1", or
    /// "[choice] docs/MODEL.md: reason" for a value the thesis does not give).
    #[arg(long)]
    print: bool,

    /// Validate FILE (merged over the baseline) and print "ok", or the error.
    #[arg(long, value_name = "FILE")]
    check: Option<PathBuf>,

    /// With --print: a configuration file to merge over the baseline first.
    #[arg(long, value_name = "FILE", requires = "print")]
    config: Option<PathBuf>,
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    if let Some(path) = &args.check {
        Config::from_file(path).map_err(Failure::config)?;
        println!("ok");
        return Ok(());
    }
    let config = match &args.config {
        Some(path) => Config::from_file(path).map_err(Failure::config)?,
        None => Config::baseline(),
    };
    print!("{}", config.to_toml_string());
    Ok(())
}
