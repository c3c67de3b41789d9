//! The integration tests of this crate in one binary: each module is one test file (one
//! binary per crate — every test binary compiled proptest and the generic code again and
//! linked the whole stack; docs/PERFORMANCE.md, issue 25).
#![allow(clippy::panic, clippy::unwrap_used)]

mod common;

mod construct;
mod gates;
mod golden;
mod mount;
mod predict_augment;
mod stamp;
mod update;
mod updated_copy;
