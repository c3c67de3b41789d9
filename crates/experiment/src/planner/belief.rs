//! What the planner reads of the tree: the best hypotheses, each with its robot pose and
//! covariance, the robot–feature cross-covariances, its features' visibility estimates and
//! the target's place in its map. Nothing here can see the world: a [`Belief`] is made from a
//! [`HypothesisTree`] (or, in tests, by hand) and from nothing else.

use naps_geometry::nalgebra::{SMatrix, SVector};
use naps_geometry::sensor::relative_gaussian;
use naps_geometry::{Gaussian2, Mat3, Pose2, Sector, Vec2};
use naps_hypotheses::{FeatureOrigin, HypothesisTree};
use naps_negative_info::FootprintProbability;

/// One feature of one hypothesis, as the planner predicts it.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureView {
    /// The feature's mean position (world frame).
    pub mean: Vec2,
    /// Its 2×2 covariance.
    pub cov: SMatrix<f64, 2, 2>,
    /// Its cross-covariance with the robot (3×2).
    pub cross: SMatrix<f64, 3, 2>,
    /// The visibility estimate `v̂_f`.
    pub visibility: f64,
    /// Whether it is a feature of the a-priori map (a match counts `λ`).
    pub prior: bool,
    /// Whether it is the target.
    pub target: bool,
}

/// One live hypothesis, as the planner sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct HypothesisView {
    /// Its belief `b_h` (softmax of the ranking scores over the live set).
    pub belief: f64,
    /// Robot pose estimate.
    pub pose: Pose2,
    /// Its covariance.
    pub pose_cov: Mat3,
    /// The target's position in its map, if it has it.
    pub target: Option<Vec2>,
    /// The target relative to the robot (its frame), robot uncertainty included.
    pub target_relative: Option<Gaussian2>,
    /// Its features.
    pub features: Vec<FeatureView>,
}

impl HypothesisView {
    /// The mean of the target relative to the robot (its frame), `None` without a target.
    pub fn target_relative(&self) -> Option<Vec2> {
        self.target_relative.map(|g| g.mean)
    }

    /// A hypothesis from its parts; the target (if any) is the feature marked `target`.
    pub fn new(belief: f64, pose: Pose2, pose_cov: Mat3, features: Vec<FeatureView>) -> Self {
        let t = features.iter().find(|f| f.target);
        let target = t.map(|f| f.mean);
        let target_relative = t.map(|f| {
            let (m, c) = marginal(&pose, &pose_cov, &Mat3::identity(), f);
            relative_gaussian(&m, &c)
        });
        HypothesisView { belief, pose, pose_cov, target, target_relative, features }
    }
}

/// What the planner plans on: the hypotheses that enter the objective (best first, beliefs
/// renormalised over them) and, for the stopping rule, every live hypothesis' belief and
/// robot-relative target.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    /// The hypotheses of the objective, `T`, best first; beliefs sum to 1.
    pub hypotheses: Vec<HypothesisView>,
    /// Every live hypothesis: its belief and its robot-relative target, best first.
    pub all: Vec<(f64, Option<Gaussian2>)>,
}

impl Belief {
    /// The belief of `tree` for the target `target` (index into the a-priori map): the best
    /// hypotheses up to `max_hypotheses` and no more than cover `mass_cover` of the belief.
    pub fn from_tree(tree: &HypothesisTree, target: usize, max_hypotheses: usize, mass_cover: f64) -> Belief {
        let beliefs = tree.beliefs();
        let mut all = Vec::with_capacity(beliefs.len());
        let mut hypotheses = Vec::new();
        let mut covered = 0.0;
        for (h, &b) in tree.hypotheses().iter().zip(&beliefs) {
            let ti = target_index(h, target);
            let relative =
                ti.and_then(|i| h.state().robot_feature_marginal(i).ok()).map(|(m, c)| relative_gaussian(&m, &c));
            all.push((b, relative));
            if hypotheses.len() >= max_hypotheses.max(1) || (covered >= mass_cover && !hypotheses.is_empty()) {
                continue;
            }
            covered += b;
            let state = h.state();
            let features = (0..state.n_features())
                .filter_map(|i| {
                    let (m, c) = state.robot_feature_marginal(i).ok()?;
                    let info = h.features().get(i)?;
                    Some(FeatureView {
                        mean: Vec2::new(m[3], m[4]),
                        cov: c.fixed_view::<2, 2>(3, 3).into_owned(),
                        cross: c.fixed_view::<3, 2>(0, 3).into_owned(),
                        visibility: info.visibility,
                        prior: matches!(info.origin, FeatureOrigin::Prior(_)),
                        target: Some(i) == ti,
                    })
                })
                .collect();
            hypotheses.push(HypothesisView::new(b, h.robot(), h.robot_cov(), features));
        }
        Belief::new(hypotheses, all)
    }

    /// A belief from hand-made hypotheses (beliefs renormalised over them).
    pub fn new(mut hypotheses: Vec<HypothesisView>, all: Vec<(f64, Option<Gaussian2>)>) -> Belief {
        let sum: f64 = hypotheses.iter().map(|h| h.belief).sum();
        if sum > 0.0 && sum.is_finite() {
            for h in &mut hypotheses {
                h.belief /= sum;
            }
        } else {
            let n = hypotheses.len().max(1) as f64;
            for h in &mut hypotheses {
                h.belief = 1.0 / n;
            }
        }
        Belief { hypotheses, all }
    }

    /// The ML hypothesis' robot pose.
    pub fn ml_pose(&self) -> Option<Pose2> {
        self.hypotheses.first().map(|h| h.pose)
    }

    /// `P̂₀`: the probability, under the belief, that the target lies within `radius` of where
    /// the ML hypothesis puts it relative to the robot — `Σ_h b_h·P(‖t − t̂_ML‖ ≤ radius | h)`,
    /// each hypothesis' relative target Gaussian integrated over the disc by `method`.
    pub fn region_mass(&self, radius: f64, method: &dyn FootprintProbability) -> f64 {
        let Some((_, Some(t0))) = self.all.first() else { return 0.0 };
        self.all
            .iter()
            .filter_map(|(b, t)| {
                t.map(|t| b * disc_probability(&Gaussian2::new_unchecked(t.mean - t0.mean, t.cov), radius, method))
            })
            .sum()
    }
}

/// `P(‖x‖ ≤ radius)` for `x ~ g`: the two half-discs as sectors of half-angle 90°, the back one
/// by the mirrored Gaussian (`x → −x`), each by `method`.
pub fn disc_probability(g: &Gaussian2, radius: f64, method: &dyn FootprintProbability) -> f64 {
    let Ok(half) = Sector::new(radius, std::f64::consts::FRAC_PI_2) else { return 0.0 };
    let back = Gaussian2::new_unchecked(-g.mean, g.cov);
    (method.probability(g, &half) + method.probability(&back, &half)).clamp(0.0, 1.0)
}

/// The index in `h`'s map of a-priori feature `k`.
fn target_index(h: &naps_hypotheses::Hypothesis, k: usize) -> Option<usize> {
    // A-priori features come first and in order, but look it up rather than assume it.
    match h.features().get(k) {
        Some(info) if info.origin == FeatureOrigin::Prior(k) => Some(k),
        _ => h.features().iter().position(|f| f.origin == FeatureOrigin::Prior(k)),
    }
}

/// A robot–feature marginal as the tree's NI code uses it: mean `(x, y, θ, f_x, f_y)` and its
/// 5×5 covariance, after the robot block moved from `(pose_cov, cross)` to `(p_rr, a·cross)`.
pub(crate) fn marginal(pose: &Pose2, p_rr: &Mat3, a: &Mat3, f: &FeatureView) -> (SVector<f64, 5>, SMatrix<f64, 5, 5>) {
    let mean = SVector::<f64, 5>::new(pose.x, pose.y, pose.theta, f.mean[0], f.mean[1]);
    let cross = a * f.cross;
    let mut cov = SMatrix::<f64, 5, 5>::zeros();
    cov.fixed_view_mut::<3, 3>(0, 0).copy_from(p_rr);
    cov.fixed_view_mut::<3, 2>(0, 3).copy_from(&cross);
    cov.fixed_view_mut::<2, 3>(3, 0).copy_from(&cross.transpose());
    cov.fixed_view_mut::<2, 2>(3, 3).copy_from(&f.cov);
    (mean, cov)
}
