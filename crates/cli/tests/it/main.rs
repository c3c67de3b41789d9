//! The integration tests of this crate in one binary: each module is one test file (one
//! binary per crate — every test binary compiled proptest and the generic code again and
//! linked the whole stack; docs/PERFORMANCE.md, issue 25).
#![allow(clippy::panic, clippy::unwrap_used)]

#[path = "support/excerpt_run.rs"]
mod excerpt_run;

mod bad_configs;
mod cli_ablate;
mod cli_args;
mod cli_mrclam;
mod cli_outputs;
mod cli_replay;
mod cli_rescore;
mod cli_sweep;
mod cli_world_config;
mod doc_commands;
mod doc_numbers;
mod facade_deps;
mod output_fields;
