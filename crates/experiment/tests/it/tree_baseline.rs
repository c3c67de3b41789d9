//! `TreeConfig::baseline` (naps-hypotheses, for users outside the workspace)
//! is the tree the simulator builds from the baseline configuration
//! (`tree_config::Prepared`), field by field and method by method.
#![allow(clippy::unwrap_used)]

use naps_experiment::tree_config::Prepared;
use naps_geometry::{Gaussian2, Mat2, Vec2};
use naps_hypotheses::{NiMethod, Scorer, TreeConfig};
use naps_scenario::Config;

#[test]
fn the_hypotheses_baseline_is_the_simulators() {
    let prep = Prepared::new(Config::baseline()).unwrap();
    for scorer in Scorer::ALL {
        let a = TreeConfig::baseline(scorer);
        let b = prep.tree_config(scorer);
        // Every field but the method (a trait object) through Debug, which prints them all.
        let strip = |c: &TreeConfig| format!("{c:?}").replace(&format!("{:?}", c.negative_info.method), "METHOD");
        assert_eq!(strip(&a), strip(&b), "{scorer}");
        assert_eq!(a.negative_info.method.name(), b.negative_info.method.name());
        // The same Monte Carlo point set: the same P_f to the bit.
        let (NiMethod::PerScan(pa), NiMethod::PerScan(pb)) = (&a.negative_info.method, &b.negative_info.method) else {
            panic!("the baseline's method is per scan")
        };
        for (x, y, s) in [(10.0, 0.0, 1.0), (19.0, 3.0, 4.0), (5.0, -2.0, 0.3)] {
            let g = Gaussian2::new(Vec2::new(x, y), Mat2::identity() * s).unwrap();
            assert_eq!(pa.probability(&g, &a.sector), pb.probability(&g, &b.sector));
        }
    }
}
