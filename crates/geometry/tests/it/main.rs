//! The integration tests of naps-geometry, one binary: each module is one former test file.
//! (One binary per crate: every test binary compiles proptest and the crate's generic code
//! again and links the whole stack; docs/PERFORMANCE.md, issue 25.)

mod chi2;
mod footprint;
mod gaussian;
mod jacobians;
mod noise;
mod pose;
mod sector;
mod serde;
mod unicycle;
