//! Which state, at which revision, a prediction or an innovation belongs to.
//!
//! A [`PredictedMeasurement`](crate::PredictedMeasurement) or a
//! [`JointInnovation`](crate::JointInnovation) is only valid for the state it
//! was computed from, as that state was then: applied after a `predict`, or
//! to another state of the same dimension, it would silently corrupt the
//! estimate. So every [`SlamState`](crate::SlamState) carries a
//! [`StateStamp`] — an id given when it is made and a revision that changes
//! with every operation that changes the state (`predict`, `update`,
//! `augment`, `add_prior_feature`) — and what it computes carries the stamp
//! of the moment. `update`, `joint_innovation_from`, `posterior_marginal`
//! and `posterior_view` refuse a stamp that is not the state's own with
//! [`EkfError::StaleInnovation`](crate::EkfError::StaleInnovation).
//!
//! A clone keeps the id and the revision: it *is* the same estimate, and the
//! hypothesis tree relies on that — it computes a child's innovation on the
//! parent and applies it to a copy. Ids and revisions come from one
//! process-wide counter, each value handed out once, so two copies that then
//! change differently (one updated, one augmented) get different revisions
//! and can no longer take each other's innovations. The values themselves mean
//! nothing beyond equality (they depend on the order in which threads make
//! and change states); nothing that is written out depends on them.

use std::sync::atomic::{AtomicU64, Ordering};

/// The process-wide source of ids and revisions (0 is never handed out).
static COUNTER: AtomicU64 = AtomicU64::new(1);

fn next_value() -> u64 {
    COUNTER.fetch_add(1, Ordering::Relaxed)
}

/// The identity and revision of a [`SlamState`](crate::SlamState) (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct StateStamp {
    id: u64,
    revision: u64,
}

impl StateStamp {
    /// The stamp of a predicted measurement built by hand rather than by a
    /// state (its gate, [`PredictedMeasurement::mahalanobis_sq`](crate::PredictedMeasurement::mahalanobis_sq),
    /// works; no state accepts it).
    pub const DETACHED: StateStamp = StateStamp { id: 0, revision: 0 };

    /// A new state's stamp: a fresh id at a fresh revision.
    pub(crate) fn fresh() -> Self {
        let id = next_value();
        StateStamp { id, revision: next_value() }
    }

    /// The state changed: a fresh revision, same id.
    pub(crate) fn bump(&mut self) {
        self.revision = next_value();
    }

    /// The state's id (kept by clones).
    #[inline]
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The state's revision (kept by clones; changed by every operation that changes the state).
    #[inline]
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// True for [`StateStamp::DETACHED`].
    #[inline]
    pub fn is_detached(&self) -> bool {
        self.id == 0
    }
}

impl std::fmt::Display for StateStamp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.is_detached() {
            write!(f, "no state (detached)")
        } else {
            write!(f, "state {} at revision {}", self.id, self.revision)
        }
    }
}
