//! The integration tests of this crate in one binary: each module is one test file (one
//! binary per crate — every test binary compiled proptest and the generic code again and
//! linked the whole stack; docs/PERFORMANCE.md, issue 25).
#![allow(clippy::panic, clippy::unwrap_used)]

mod common;
mod terms_support;

mod custom_method;
mod lazy_ni;
mod negative_terms;
mod numerics;
mod options;
mod pruning;
mod readings;
mod tree;
