//! The expected score gap between two hypotheses over one predicted scan (docs/MODEL.md,
//! "active planning"), with the tree scorer's own terms.
//!
//! A hypothesis' **scene** at a pose is what it predicts in the swept footprint: each feature's
//! sensor-frame Gaussian `ρ ~ N(ρ̄, C)`, its detection probability `q = v̂·P_f` (`P_f` by the
//! tree's per-scan method) and its miss term `ln(1 − v̂·P_f)` (the scorer's `ln_miss`, with its
//! floor). For `h*` true and a rival `h`, the features of the two scenes are paired by position
//! (greedy, best detection probability first; `δᵀ(C_g + C_f)⁻¹δ` within the tree's `χ²₂` gate),
//! since `h` may explain `h*`'s return by another feature. Then, with `E[D]` of a true match
//! `D(2)` (the scorer's scale of a `χ²₂` mean):
//!
//! | case | detection part | miss part |
//! |---|---|---|
//! | pair `g ↔ f` | `q_g·(D(d²) + λ·([g counts] − [f counts]))` | `(1 − q_g)·(ln(1 − q_g) − ln(1 − p_f))` |
//! | `g` of `h*` alone | `q_g·(λ·[g counts] − D(2))` (`h` makes a new feature: 0) | `(1 − q_g)·ln(1 − q_g)` |
//! | `f` of `h` alone | 0 | `−ln(1 − p_f)` (never detected under `h*`) |
//!
//! `[x counts]`: `x` is a-priori, or `estimator.count_created_matches`. The miss part is what
//! the NAPS scorer's `C_neg` adds in expectation; the `pos` objective drops it.

use super::ScoreModel;
use super::belief::{FeatureView, marginal};
use naps_geometry::sensor::relative_gaussian;
use naps_geometry::{Footprint, Mat2, Mat3, Pose2, Vec2};
use naps_negative_info::ln_miss;

/// One feature a hypothesis predicts in view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneFeature {
    /// Sensor-frame mean (robot frame at the end of the step).
    pub rho: Vec2,
    /// Its covariance (robot uncertainty included).
    pub cov: Mat2,
    /// `q = v̂·P_f`, the probability that it is detected.
    pub q: f64,
    /// `ln(1 − v̂·P_f)`, the scorer's miss term.
    pub ln_miss: f64,
    /// Whether a match to it counts `λ`.
    pub counts: bool,
    /// Whether it is the target.
    pub target: bool,
}

/// What a hypothesis predicts in one footprint.
pub type Scene = Vec<SceneFeature>;

/// An expected score gap, split into its detection and miss parts (nats).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Gap {
    /// From predicted detections (`−D`, `λ`).
    pub detection: f64,
    /// From predicted misses (`ln(1 − v̂·P_f)`).
    pub miss: f64,
}

/// The scene of a hypothesis whose robot is at `pose` with covariance `p_rr`, the
/// robot–feature cross-covariances multiplied by `a` since the belief was taken.
pub(crate) fn scene(
    pose: &Pose2,
    p_rr: &Mat3,
    a: &Mat3,
    features: &[FeatureView],
    footprint: &Footprint,
    model: &ScoreModel,
) -> Scene {
    let spread_robot = (p_rr[(0, 0)] + p_rr[(1, 1)]).max(0.0);
    let spread_theta = p_rr[(2, 2)].max(0.0).sqrt();
    let mut out = Vec::new();
    for f in features {
        let local = pose.to_local(&f.mean);
        // A cheap bound first: beyond 5σ of the footprint the method's own gate gives 0.
        let sigma = (spread_robot + f.cov[(0, 0)] + f.cov[(1, 1)]).sqrt() + local.norm() * spread_theta;
        if footprint.distance_to(&local) > 5.0 * sigma {
            continue;
        }
        let (mean, cov) = marginal(pose, p_rr, a, f);
        let rel = relative_gaussian(&mean, &cov);
        let p = model.method.swept_probability(&rel, footprint);
        if p <= 0.0 {
            continue;
        }
        let v = f.visibility.clamp(0.0, 1.0);
        out.push(SceneFeature {
            rho: rel.mean,
            cov: rel.cov,
            q: v * p,
            ln_miss: ln_miss(v, p, model.min_miss),
            counts: f.prior || model.count_created,
            target: f.target,
        });
    }
    out
}

/// `E[Δs_{h*} − Δs_h | h*]` over one scan: `truth` is `h*`'s scene, `rival` is `h`'s.
pub(crate) fn pair_gap(truth: &[SceneFeature], rival: &[SceneFeature], model: &ScoreModel) -> Gap {
    let lambda = model.match_weight;
    let count = |c: bool| if c { lambda } else { 0.0 };
    let mut order: Vec<usize> = (0..truth.len()).collect();
    order.sort_by(|&i, &j| truth[j].q.total_cmp(&truth[i].q));
    let mut used = vec![false; rival.len()];
    let mut gap = Gap::default();
    for i in order {
        let g = &truth[i];
        let mut best: Option<(usize, f64)> = None;
        for (j, f) in rival.iter().enumerate() {
            if used[j] {
                continue;
            }
            let d2 = mahalanobis2(&(g.rho - f.rho), &(g.cov + f.cov));
            if d2 <= model.gate && best.is_none_or(|(_, b)| d2 < b) {
                best = Some((j, d2));
            }
        }
        match best {
            Some((j, d2)) => {
                used[j] = true;
                let f = &rival[j];
                gap.detection += g.q * (model.distance.apply(d2) + count(g.counts) - count(f.counts));
                gap.miss += (1.0 - g.q) * (g.ln_miss - f.ln_miss);
            }
            None => {
                gap.detection += g.q * (count(g.counts) - model.distance.apply(2.0));
                gap.miss += (1.0 - g.q) * g.ln_miss;
            }
        }
    }
    for (f, used) in rival.iter().zip(&used) {
        if !used {
            gap.miss -= f.ln_miss;
        }
    }
    gap
}

/// `δᵀ S⁻¹ δ`, `+∞` for a singular `S`.
fn mahalanobis2(d: &Vec2, s: &Mat2) -> f64 {
    let det = s[(0, 0)] * s[(1, 1)] - s[(0, 1)] * s[(1, 0)];
    if !(det > 0.0 && det.is_finite()) {
        return f64::INFINITY;
    }
    let (a, b, c) = (s[(1, 1)] / det, -s[(0, 1)] / det, s[(0, 0)] / det);
    a * d[0] * d[0] + 2.0 * b * d[0] * d[1] + c * d[1] * d[1]
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use naps_hypotheses::DistanceScale;
    use naps_negative_info::exact::Exact;
    use std::sync::Arc;

    fn model(distance: DistanceScale) -> ScoreModel {
        ScoreModel {
            method: Arc::new(Exact::new(1e-9).unwrap()),
            match_weight: 12.0,
            count_created: false,
            distance,
            min_miss: 1e-9,
            gate: naps_geometry::chi2_quantile(2, 0.95).unwrap(),
        }
    }

    fn at(x: f64, y: f64, q: f64, counts: bool) -> SceneFeature {
        SceneFeature { rho: Vec2::new(x, y), cov: Mat2::identity(), q, ln_miss: (-q).ln_1p(), counts, target: false }
    }

    /// The closed forms of the module table, case by case.
    #[test]
    fn each_case_gives_its_closed_form() {
        let m = model(DistanceScale::Squared);
        // The same feature at the same place under both: nothing to tell them apart.
        let g = pair_gap(&[at(8.0, 0.0, 0.9, true)], &[at(8.0, 0.0, 0.9, true)], &m);
        assert_eq!((g.detection, g.miss), (0.0, 0.0));
        // 1 m apart with C_g + C_f = 2I: d² = 1/2, the miss terms cancel.
        let g = pair_gap(&[at(8.0, 0.0, 0.9, true)], &[at(8.0, 1.0, 0.9, true)], &m);
        assert!((g.detection - 0.9 * 0.5).abs() < 1e-12 && g.miss.abs() < 1e-12, "{g:?}");
        // h* alone predicts an a-priori feature: q·(λ − D(2)) and (1 − q)·ln(1 − q).
        let g = pair_gap(&[at(8.0, 0.0, 0.9, true)], &[], &m);
        assert!((g.detection - 0.9 * (12.0 - 2.0)).abs() < 1e-12, "{g:?}");
        assert!((g.miss - 0.1 * 0.1_f64.ln()).abs() < 1e-12, "{g:?}");
        // ... a created one (no λ): −q·D(2); the half-squared scale halves D.
        let g = pair_gap(&[at(8.0, 0.0, 0.9, false)], &[], &model(DistanceScale::HalfSquared));
        assert!((g.detection + 0.9 * 1.0).abs() < 1e-12, "{g:?}");
        // The rival alone predicts it: h* never sees it, the rival pays −ln(1 − p).
        let g = pair_gap(&[], &[at(8.0, 0.0, 0.9, true)], &m);
        assert!(g.detection == 0.0 && (g.miss + 0.1_f64.ln()).abs() < 1e-12, "{g:?}");
        // Beyond the gate (d² = 50 > 5.99): not a pair, each is alone.
        let g = pair_gap(&[at(8.0, 0.0, 0.9, true)], &[at(8.0, 10.0, 0.9, true)], &m);
        assert!((g.detection - 9.0).abs() < 1e-12 && (g.miss - (0.1 * 0.1_f64.ln() - 0.1_f64.ln())).abs() < 1e-12);
    }

    /// The pairing takes the nearest rival feature, the most detectable first, each once.
    #[test]
    fn pairing_is_nearest_and_one_to_one() {
        let m = model(DistanceScale::Squared);
        let truth = [at(8.0, 0.0, 0.5, true), at(8.0, 0.5, 0.9, true)];
        let rival = [at(8.0, 0.5, 0.9, true)];
        // The 0.9 feature pairs with its twin (gap 0); the 0.5 one is then alone.
        let g = pair_gap(&truth, &rival, &m);
        assert!((g.detection - 0.5 * 10.0).abs() < 1e-12, "{g:?}");
    }
}
