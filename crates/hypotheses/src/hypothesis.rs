//! One leaf of the tree: an EKF, its association history, its score.

use naps_ekf::SlamState;
use naps_geometry::{Mat3, Pose2, Vec2};
use naps_negative_info::grid::ScanGrid;
use serde::Serialize;
use std::sync::Arc;

/// Where a feature of a hypothesis' map came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureOrigin {
    /// Feature `k` of the a-priori map.
    Prior(usize),
    /// Created by the star branch from measurement `measurement` of step `step`.
    Created {
        /// The step.
        step: u32,
        /// The measurement's index in that step's scan.
        measurement: usize,
    },
}

/// What a hypothesis knows of one of its features beyond the EKF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureInfo {
    /// Where it came from.
    pub origin: FeatureOrigin,
    /// The visibility estimate `v̂_f` (IIR filter for the per-scan methods).
    pub visibility: f64,
    /// Number of detections `d_f` associated with it.
    pub detections: u32,
    /// The grid method's last NI term of this feature (0 for other methods).
    pub grid_term: f64,
}

/// What one measurement of a scan was associated with, under one hypothesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Association {
    /// Matched to this existing feature (index into the hypothesis' map).
    Matched(usize),
    /// The star branch: a new feature, created at this index.
    New(usize),
    /// The star branch under `Unmatched::Clutter`: a false alarm, no feature.
    Clutter,
}

/// The associations a hypothesis chose at one step; a persistent list, so
/// children share their parent's history instead of copying it.
#[derive(Debug)]
pub struct StepAssociations {
    /// The step.
    pub step: u32,
    /// One association per measurement of that step's scan, in scan order.
    pub associations: Box<[Association]>,
    parent: Option<Arc<StepAssociations>>,
}

/// The terms of a score, kept apart [docs/MODEL.md]: `Σ D`, `Σ N_f`, `Σ C_neg`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ScoreTerms {
    /// `Σ D_h,t`, with `D` of the jointly matched measurements scaled by
    /// [`crate::DistanceScale`]: `νᵀS⁻¹ν` (`Squared`, the baseline) or `½·νᵀS⁻¹ν` (`HalfSquared`).
    pub mahalanobis: f64,
    /// `Σ N_f,t`, measurements matched to a-priori (or, by option, any) features.
    pub matches: u32,
    /// `Σ C_neg,t`, the negative-information contribution (≤ 0).
    pub negative: f64,
}

impl ScoreTerms {
    /// The positive-only score `−ΣD + λ·ΣN_f`.
    #[inline]
    pub fn positive(&self, match_weight: f64) -> f64 {
        -self.mahalanobis + match_weight * f64::from(self.matches)
    }

    /// The NAPS score `−ΣD + λ·ΣN_f + ΣC_neg`.
    #[inline]
    pub fn naps(&self, match_weight: f64) -> f64 {
        self.positive(match_weight) + self.negative
    }

    /// Term-wise sum.
    #[inline]
    pub fn plus(&self, other: &ScoreTerms) -> ScoreTerms {
        ScoreTerms {
            mahalanobis: self.mahalanobis + other.mahalanobis,
            matches: self.matches + other.matches,
            negative: self.negative + other.negative,
        }
    }
}

/// A leaf of the hypothesis tree: a full EKF-SLAM estimate under one
/// association history, with its score.
#[derive(Debug, Clone)]
pub struct Hypothesis {
    pub(crate) state: SlamState,
    pub(crate) features: Vec<FeatureInfo>,
    pub(crate) total: ScoreTerms,
    pub(crate) last: ScoreTerms,
    pub(crate) rank_score: f64,
    pub(crate) history: Option<Arc<StepAssociations>>,
    pub(crate) grid: Option<Arc<ScanGrid>>,
}

impl Hypothesis {
    /// The EKF estimate.
    #[inline]
    pub fn state(&self) -> &SlamState {
        &self.state
    }

    /// The robot pose estimate.
    #[inline]
    pub fn robot(&self) -> Pose2 {
        self.state.robot()
    }

    /// The robot pose covariance.
    #[inline]
    pub fn robot_cov(&self) -> Mat3 {
        self.state.robot_cov()
    }

    /// Per-feature bookkeeping, parallel to the EKF's features.
    #[inline]
    pub fn features(&self) -> &[FeatureInfo] {
        &self.features
    }

    /// Feature `i`'s estimated position, if it exists.
    #[inline]
    pub fn feature_position(&self, i: usize) -> Option<Vec2> {
        self.state.feature(i).ok()
    }

    /// The cumulative score terms.
    #[inline]
    pub fn total(&self) -> &ScoreTerms {
        &self.total
    }

    /// The terms of the latest step.
    #[inline]
    pub fn last(&self) -> &ScoreTerms {
        &self.last
    }

    /// The score this hypothesis is ranked by (depends on the scorer).
    #[inline]
    pub fn rank_score(&self) -> f64 {
        self.rank_score
    }

    /// The association history, newest step first (steps without
    /// measurements are not stored).
    pub fn history(&self) -> impl Iterator<Item = &StepAssociations> {
        std::iter::successors(self.history.as_deref(), |s| s.parent.as_deref())
    }

    /// The associations of the latest step, if it had measurements and is `step`.
    pub fn associations_at(&self, step: u32) -> Option<&[Association]> {
        self.history.as_deref().filter(|s| s.step == step).map(|s| &*s.associations)
    }

    /// The scan grid (grid method only).
    #[inline]
    pub fn grid(&self) -> Option<&ScanGrid> {
        self.grid.as_deref()
    }

    pub(crate) fn push_history(&mut self, step: u32, associations: Box<[Association]>) {
        let parent = self.history.take();
        self.history = Some(Arc::new(StepAssociations { step, associations, parent }));
    }
}

impl Drop for StepAssociations {
    // Unlink iteratively: a long chain dropped recursively could overflow the stack.
    fn drop(&mut self) {
        let mut next = self.parent.take();
        while let Some(node) = next {
            match Arc::try_unwrap(node) {
                Ok(mut n) => next = n.parent.take(),
                Err(_) => break,
            }
        }
    }
}
