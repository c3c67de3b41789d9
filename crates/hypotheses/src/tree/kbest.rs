//! The `k` best joint assignments of one parent by their *individual* score
//! (`TreeConfig::children = Children::Best(k)`), found by branch and bound
//! instead of enumerating all of them.
//!
//! A frame of a real camera can hold six detections with three or four
//! gated tubes each: `5⁶ ≈ 15 600` joint assignments per parent, each needing
//! a joint innovation before the joint gate can reject it. Only `H` children
//! survive a step, so most of that work is thrown away. Here each pairing
//! `(j, f)` carries its individual score `s_jf = λ·[f rewarded] − D(d²_jf)`
//! (the star `s = 0`), an assignment's additive score is `Σ_j s_j`, and the
//! search keeps the `k` best assignments with distinct features:
//!
//! ```text
//! bound(partial up to j) = Σ_{i<j} s_i + Σ_{i≥j} max(0, max_f s_if)
//! prune when bound < the k-th best complete score found so far
//! ```
//!
//! A complete assignment counts only if `accept` says so — the tree passes
//! its joint-compatibility gate, so the `k` kept are `k` children (the
//! all-star assignment always passes), not `k` candidates the gate may
//! reject wholesale.
//!
//! The additive score ignores the correlation between pairings and the
//! negative information; the children kept are then scored exactly, as
//! every child is. So this is an approximation of `Children::All` (the
//! thesis' tree): exact whenever a parent has at most `k` assignments, which
//! `tests/kbest.rs` checks, together with the search against a brute-force
//! top-`k`. Ties keep the assignment the full enumeration meets first, and
//! the result is in enumeration order, so the output is deterministic.

/// The `k` best assignments (by `Σ score`) over `candidates` (per
/// measurement, its gated features in order) with distinct features, in the
/// order the full enumeration (features in candidate order, then the star)
/// would produce them.
pub(crate) fn best(
    candidates: &[Vec<usize>],
    score: &[Vec<f64>],
    k: usize,
    mut accept: impl FnMut(&[Option<usize>]) -> bool,
) -> Vec<Box<[Option<usize>]>> {
    let m = candidates.len();
    // Optimistic completion from measurement j on.
    let mut rest = vec![0.0; m + 1];
    for j in (0..m).rev() {
        let top = score[j].iter().copied().fold(0.0, f64::max);
        rest[j] = rest[j + 1] + top;
    }
    let mut search = Search { candidates, score, rest, k: k.max(1), kept: Vec::new(), order: 0 };
    let mut current = vec![None; m];
    search.visit(0, 0.0, &mut current, &mut accept);
    let mut kept = search.kept;
    kept.sort_by_key(|(_, order, _)| *order);
    kept.into_iter().map(|(_, _, a)| a).collect()
}

/// A complete assignment found: `(score, enumeration order, assignment)`.
type Found = (f64, u64, Box<[Option<usize>]>);

struct Search<'a> {
    candidates: &'a [Vec<usize>],
    score: &'a [Vec<f64>],
    rest: Vec<f64>,
    k: usize,
    /// The best found so far.
    kept: Vec<Found>,
    order: u64,
}

impl Search<'_> {
    /// The worst kept score once `k` are kept.
    fn threshold(&self) -> Option<f64> {
        (self.kept.len() >= self.k).then(|| self.kept.iter().map(|e| e.0).fold(f64::INFINITY, f64::min))
    }

    fn visit(
        &mut self,
        j: usize,
        sum: f64,
        current: &mut Vec<Option<usize>>,
        accept: &mut dyn FnMut(&[Option<usize>]) -> bool,
    ) {
        if let Some(t) = self.threshold()
            && sum + self.rest[j] < t
        {
            // Nothing below can enter the k best; its enumeration order is
            // never needed, because kept entries are compared by order only
            // among themselves.
            return;
        }
        if j == self.candidates.len() {
            let order = self.order;
            self.order += 1;
            // Only an assignment that could enter is tested (the test may be costly).
            if self.could_enter(sum) && accept(current) {
                self.offer(sum, order, current);
            }
            return;
        }
        for (c, &f) in self.candidates[j].iter().enumerate() {
            if current[..j].contains(&Some(f)) {
                continue;
            }
            current[j] = Some(f);
            let s = self.score[j][c];
            self.visit(j + 1, sum + s, current, accept);
        }
        current[j] = None;
        self.visit(j + 1, sum, current, accept);
    }

    /// Whether a complete assignment of score `sum` would be kept.
    fn could_enter(&self, sum: f64) -> bool {
        self.threshold().is_none_or(|t| sum > t)
    }

    fn offer(&mut self, sum: f64, order: u64, current: &[Option<usize>]) {
        let entry = (sum, order, current.to_vec().into_boxed_slice());
        if self.kept.len() < self.k {
            self.kept.push(entry);
            return;
        }
        // Replace the worst (lowest score; among equals the latest found) if strictly better.
        let worst =
            self.kept.iter().enumerate().min_by(|a, b| a.1.0.total_cmp(&b.1.0).then(b.1.1.cmp(&a.1.1))).map(|(i, _)| i);
        if let Some(i) = worst
            && sum > self.kept[i].0
        {
            self.kept[i] = entry;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::best;
    use proptest::prelude::*;

    /// Every assignment in enumeration order with its additive score (the reference).
    fn all(
        c: &[Vec<usize>],
        s: &[Vec<f64>],
        j: usize,
        cur: &mut Vec<Option<usize>>,
        sum: f64,
        out: &mut Vec<(f64, Vec<Option<usize>>)>,
    ) {
        if j == c.len() {
            out.push((sum, cur.clone()));
            return;
        }
        for (k, &f) in c[j].iter().enumerate() {
            if cur[..j].contains(&Some(f)) {
                continue;
            }
            cur[j] = Some(f);
            all(c, s, j + 1, cur, sum + s[j][k], out);
        }
        cur[j] = None;
        all(c, s, j + 1, cur, sum, out);
    }

    /// A deterministic "joint gate" rejecting some assignments: those pairing measurement 0 with feature 1.
    fn gate(a: &[Option<usize>]) -> bool {
        a.first() != Some(&Some(1))
    }

    /// The brute-force top k among the accepted: by score, ties by enumeration order; returned in enumeration order.
    fn brute(c: &[Vec<usize>], s: &[Vec<f64>], k: usize) -> Vec<Vec<Option<usize>>> {
        let mut every = Vec::new();
        all(c, s, 0, &mut vec![None; c.len()], 0.0, &mut every);
        every.retain(|(_, a)| gate(a));
        let mut idx: Vec<usize> = (0..every.len()).collect();
        idx.sort_by(|&a, &b| every[b].0.total_cmp(&every[a].0).then(a.cmp(&b)));
        let mut keep: Vec<usize> = idx.into_iter().take(k.max(1)).collect();
        keep.sort_unstable();
        keep.into_iter().map(|i| every[i].1.clone()).collect()
    }

    fn case() -> impl Strategy<Value = (Vec<Vec<usize>>, Vec<Vec<f64>>, usize)> {
        (1usize..6, 1usize..5, 1usize..40).prop_flat_map(|(m, nf, k)| {
            let row = proptest::collection::vec((0..nf, -3i32..6), 0..=nf);
            (proptest::collection::vec(row, m), Just(k)).prop_map(|(rows, k)| {
                let mut c = Vec::new();
                let mut s = Vec::new();
                for r in rows {
                    let mut fs: Vec<(usize, i32)> = Vec::new();
                    for (f, v) in r {
                        if !fs.iter().any(|(g, _)| *g == f) {
                            fs.push((f, v));
                        }
                    }
                    // Integer-valued scores make ties common, which is what the tie rule is for.
                    c.push(fs.iter().map(|x| x.0).collect());
                    s.push(fs.iter().map(|x| f64::from(x.1)).collect());
                }
                (c, s, k)
            })
        })
    }

    proptest! {
        // A fixed seed: a failure is reproducible from the log.
        #![proptest_config(proptest::test_runner::Config { rng_seed: proptest::test_runner::RngSeed::Fixed(0x59e019), failure_persistence: None, ..proptest::test_runner::Config::default() })]
        /// The branch and bound returns exactly the brute-force top k (same
        /// ties, same order) on random candidate lists with duplicated features.
        #[test]
        fn equals_brute_force((c, s, k) in case()) {
            let got: Vec<Vec<Option<usize>>> = best(&c, &s, k, gate).into_iter().map(|a| a.to_vec()).collect();
            prop_assert_eq!(got, brute(&c, &s, k));
        }
    }

    #[test]
    fn small_k_keeps_the_best_and_all_when_k_is_large() {
        // Two measurements, both gating features 0 and 1: scores favour z0→0, z1→1.
        let c = vec![vec![0, 1], vec![0, 1]];
        let s = vec![vec![5.0, 1.0], vec![1.0, 4.0]];
        let one = best(&c, &s, 1, |_| true);
        assert_eq!(one.len(), 1);
        assert_eq!(&*one[0], &[Some(0), Some(1)]);
        // 2 pairs of distinct features + 4 with one star + 1 all-star = 7.
        assert_eq!(best(&c, &s, 100, |_| true).len(), 7);
        // A gate that rejects every pairing leaves the all-star assignment.
        let star = best(&c, &s, 3, |a| a.iter().all(Option::is_none));
        assert_eq!(star.len(), 1);
        assert_eq!(&*star[0], &[None, None]);
    }
}
