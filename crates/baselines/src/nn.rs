//! Nearest-neighbour association.

use crate::{Compatibility, Innovations};

/// Greedy nearest neighbour: measurement by measurement in scan order, the
/// individually compatible feature of least `d²_jf` among those no earlier
/// measurement took (the lowest index among equal distances), else `None`
/// (a new feature). The joint gate is not applied: that is the strategy.
pub fn nearest_neighbour<I: Innovations>(compat: &Compatibility<I>) -> Vec<Option<usize>> {
    let mut taken = vec![false; compat.n_features()];
    let mut out = Vec::with_capacity(compat.n_measurements());
    for j in 0..compat.n_measurements() {
        let mut best: Option<(usize, f64)> = None;
        for &f in compat.candidates(j) {
            let Some(d) = compat.mahalanobis_sq(j, f) else { continue };
            if taken[f] {
                continue;
            }
            // Strictly less: the first (lowest-index) of equal distances stays.
            if best.is_none_or(|(_, b)| d < b) {
                best = Some((f, d));
            }
        }
        if let Some((f, _)) = best {
            taken[f] = true;
        }
        out.push(best.map(|(f, _)| f));
    }
    out
}
