//! Joint Compatibility Branch and Bound (Neira & Tardós 2001).

use crate::{Compatibility, Innovations};

/// Which of several hypotheses with the most pairings JCBB returns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TieBreak {
    /// The first in depth-first order (measurements in scan order, features
    /// by index, the star last): the reference implementation's rule.
    #[default]
    FirstFound,
    /// The smallest joint `νᵀS_J⁻¹ν`; among equal distances, the first found.
    SmallestDistance,
}

/// The settings of [`jcbb`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct JcbbConfig {
    /// How ties in the number of pairings are broken.
    pub ties: TieBreak,
}

/// What the search did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SearchStats {
    /// Nodes of the interpretation tree visited (the root included).
    pub nodes: u64,
    /// Joint statistics computed.
    pub joint_tests: u64,
    /// Extensions rejected by the joint gate.
    pub joint_rejections: u64,
    /// Extensions whose `S_J` could not be factored (rejected too).
    pub joint_failures: u64,
    /// Subtrees cut by the bound.
    pub pruned: u64,
}

/// The hypothesis JCBB returns.
#[derive(Debug, Clone, PartialEq)]
pub struct JcbbOutcome {
    /// Per measurement, its feature or `None` (a new feature).
    pub assignment: Vec<Option<usize>>,
    /// The number of pairings `k`.
    pub pairings: usize,
    /// Its joint `νᵀS_J⁻¹ν` (`0` for no pairings).
    pub mahalanobis_sq: f64,
    /// What the search did.
    pub stats: SearchStats,
}

struct Search<'c, I> {
    compat: &'c Compatibility<I>,
    ties: TieBreak,
    /// `reachable[j]`: measurements `j …` with at least one candidate.
    reachable: Vec<usize>,
    current: Vec<Option<usize>>,
    pairings: Vec<(usize, usize)>,
    taken: Vec<bool>,
    best: Vec<Option<usize>>,
    best_k: usize,
    best_d2: f64,
    stats: SearchStats,
}

impl<I: Innovations> Search<'_, I> {
    /// Whether a subtree that can reach at most `bound` pairings can still
    /// replace the best: a strictly larger count, or (smallest distance) an
    /// equal count at a smaller distance.
    #[inline]
    fn can_improve(&self, bound: usize) -> bool {
        match self.ties {
            TieBreak::FirstFound => bound > self.best_k,
            TieBreak::SmallestDistance => bound >= self.best_k,
        }
    }

    fn visit(&mut self, j: usize, d2: f64) {
        self.stats.nodes += 1;
        let k = self.pairings.len();
        if j == self.current.len() {
            let better =
                k > self.best_k || (self.ties == TieBreak::SmallestDistance && k == self.best_k && d2 < self.best_d2);
            if better {
                self.best.clone_from(&self.current);
                self.best_k = k;
                self.best_d2 = d2;
            }
            return;
        }
        let compat = self.compat;
        for &f in compat.candidates(j) {
            if self.taken[f] {
                continue;
            }
            // Pairing (j, f) can lead to k + 1 + reachable[j + 1] pairings.
            if !self.can_improve(k + 1 + self.reachable[j + 1]) {
                self.stats.pruned += 1;
                break;
            }
            self.pairings.push((j, f));
            self.stats.joint_tests += 1;
            let gate = compat.gates().joint(k + 1);
            match (compat.joint_mahalanobis_sq(&self.pairings), gate) {
                (Ok(d), Some(g)) if d <= g => {
                    self.taken[f] = true;
                    self.current[j] = Some(f);
                    self.visit(j + 1, d);
                    self.current[j] = None;
                    self.taken[f] = false;
                }
                (Ok(_), _) => self.stats.joint_rejections += 1,
                (Err(_), _) => self.stats.joint_failures += 1,
            }
            self.pairings.pop();
        }
        // The star: measurement j is a new feature.
        if self.can_improve(k + self.reachable[j + 1]) {
            self.visit(j + 1, d2);
        } else {
            self.stats.pruned += 1;
        }
    }
}

/// Joint Compatibility Branch and Bound: the assignment with the most
/// pairings among the *jointly compatible* ones — distinct features, every
/// pairing individually compatible, and every prefix `(j₁, f₁) … (j_a, f_a)`
/// (in scan order) within `χ²_{2a}(p)` — searched depth first (measurements
/// in scan order, features by index, the star last) with the bound
/// `pairings so far + measurements left that have a candidate ≤ best ⇒ cut`.
/// Ties as `config.ties` says. The bound cuts only subtrees that cannot
/// replace the best, so the answer is the one an exhaustive search in the
/// same order would give (`tests/it/properties.rs`).
///
/// ```
/// use naps_baselines::{Compatibility, JcbbConfig, MatrixPrediction, jcbb};
/// use naps_geometry::{Mat2, RangeBearing};
/// // Two features 1 m apart in range, each σ = 0.5 m, uncorrelated; one
/// // measurement between them, nearer the second.
/// let h = vec![RangeBearing::new(10.0, 0.0), RangeBearing::new(11.0, 0.0)];
/// let mut hph = vec![0.0; 16];
/// for (i, v) in [0.25, 1e-4, 0.25, 1e-4].into_iter().enumerate() {
///     hph[i * 4 + i] = v;
/// }
/// let z = vec![RangeBearing::new(10.6, 0.0)];
/// let r = vec![Mat2::new(0.01, 0.0, 0.0, 1e-4)];
/// let compat = Compatibility::new(MatrixPrediction::new(h, hph, z, r)?, 0.95)?;
/// assert_eq!(compat.candidates(0), [0, 1]);
/// let first = jcbb(&compat, &JcbbConfig::default());
/// assert_eq!(first.assignment, [Some(0)]); // the first found of the two single pairings
/// # Ok::<(), naps_baselines::BaselineError>(())
/// ```
pub fn jcbb<I: Innovations>(compat: &Compatibility<I>, config: &JcbbConfig) -> JcbbOutcome {
    let m = compat.n_measurements();
    let mut reachable = vec![0; m + 1];
    for j in (0..m).rev() {
        reachable[j] = reachable[j + 1] + usize::from(!compat.candidates(j).is_empty());
    }
    let mut search = Search {
        compat,
        ties: config.ties,
        reachable,
        current: vec![None; m],
        pairings: Vec::with_capacity(m),
        taken: vec![false; compat.n_features()],
        // The all-star hypothesis: no pairings, d² = 0 (the reference's start).
        best: vec![None; m],
        best_k: 0,
        best_d2: 0.0,
        stats: SearchStats::default(),
    };
    search.visit(0, 0.0);
    JcbbOutcome {
        assignment: search.best,
        pairings: search.best_k,
        mahalanobis_sq: search.best_d2,
        stats: search.stats,
    }
}
