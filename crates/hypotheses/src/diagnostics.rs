//! What the tree counts: every rejected or uncomputable branch, per step and in all.

use serde::Serialize;

/// The counters, each named once: the struct, its [`Diagnostics::NAMES`]
/// (the per-mission CSV's and the JSON's column names), the sum and the
/// (name, value) pairs all come from this one list.
macro_rules! counters {
    (@count) => { 0 };
    (@count $head:ident $($tail:ident)*) => { 1 + counters!(@count $($tail)*) };
    ($(#[$meta:meta])* pub struct $name:ident { $($(#[$doc:meta])* $field:ident,)* }) => {
        $(#[$meta])*
        pub struct $name { $($(#[$doc])* pub $field: u64,)* }

        impl $name {
            /// How many counters there are.
            pub const COUNT: usize = counters!(@count $($field)*);
            /// The counters' names, in declaration order.
            pub const NAMES: [&'static str; Self::COUNT] = [$(stringify!($field)),*];

            /// Adds another set of counters to this one.
            pub fn accumulate(&mut self, o: &$name) {
                $(self.$field += o.$field;)*
            }

            /// The values in [`Self::NAMES`] order.
            pub fn values(&self) -> [u64; Self::COUNT] {
                [$(self.$field),*]
            }

            /// The counters from values in [`Self::NAMES`] order.
            pub fn from_values(values: [u64; Self::COUNT]) -> Self {
                let [$($field),*] = values;
                $name { $($field),* }
            }

            /// The counters as (name, value) pairs, for reports.
            pub fn entries(&self) -> [(&'static str, u64); Self::COUNT] {
                [$((stringify!($field), self.$field)),*]
            }
        }
    };
}

counters! {
    /// Counters of everything the tree rejected or could not compute; a
    /// numerical failure is a counted, rejected branch — never a NaN score.
    #[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
    pub struct Diagnostics {
        /// Children generated (joint assignments that passed the gates).
        children,
        /// Features the individual gate could not test: their measurement has no
        /// Jacobian (the feature at the robot's position, range < 1e-9 m — at the
        /// baseline the only cause seen, 78 times in 300 POS missions; presumably
        /// the seek phase, which steers the robot exactly onto its target's
        /// estimate), or a pairing's innovation covariance was not positive
        /// definite. Either way the pairing is not made.
        gate_failures,
        /// Joint assignments rejected because `S_J` could not be factored.
        joint_failures,
        /// Joint assignments rejected by the joint-compatibility gate.
        joint_rejections,
        /// Times the enumeration of joint assignments hit the safety cap.
        assignment_cap_hits,
        /// Children whose score was not finite (rejected).
        non_finite_scores,
        /// Children pruned by the minimum score.
        min_score_prunes,
        /// Children pruned by the Bhattacharyya test.
        bhattacharyya_prunes,
        /// Bhattacharyya coefficients that could not be computed (pair kept).
        bhattacharyya_failures,
        /// Children pruned by the cap `H`.
        cap_prunes,
        /// Survivors dropped because their EKF update or augmentation failed.
        update_failures,
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct StepReport {
    /// The step number (1 for the first step).
    pub step: u32,
    /// Children that passed the gates.
    pub children: usize,
    /// Hypotheses alive after pruning.
    pub survivors: usize,
    /// This step's counters.
    pub diagnostics: Diagnostics,
}
