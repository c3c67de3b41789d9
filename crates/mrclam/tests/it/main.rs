//! The integration tests of this crate in one binary: each module is one test file (one
//! binary per crate — every test binary compiled proptest and the generic code again and
//! linked the whole stack; docs/PERFORMANCE.md, issue 25).
#![allow(clippy::panic)]

mod support;

mod calibrate;
mod frames;
mod leak_guard;
mod malformed;
mod reader;
