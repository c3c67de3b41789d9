//! No panics on hostile numbers (a fixed proptest seed): random maps, poses,
//! odometry and scans — features at the sensor, zero and huge covariances,
//! huge ranges — give either a step whose weights are a distribution, or a
//! typed error that leaves the filter unchanged.

#![allow(clippy::unwrap_used, clippy::panic)]

use naps_geometry::{Footprint, Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Sector, Vec2};
use naps_negative_info::MonteCarlo;
use naps_particle::{MeasurementNoise, NegativeInfo, ParticleConfig, ParticleError, ParticleFilter, ParticleScan};
use proptest::prelude::*;
use proptest::test_runner::Config as ProptestConfig;
use rand_pcg::Pcg64;
use std::sync::Arc;

use crate::support;

fn config(cases: u64) -> ProptestConfig {
    support::config(cases, 2004)
}

fn scale() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1e-300), 1e-6..10.0f64, Just(1e150), Just(1e300)]
}

fn feature() -> impl Strategy<Value = Gaussian2> {
    (-20.0..20.0f64, -20.0..20.0f64, scale(), scale())
        .prop_map(|(x, y, a, b)| Gaussian2::new_unchecked(Vec2::new(x, y), Mat2::new(a, 0.0, 0.0, b)))
}

fn measurement() -> impl Strategy<Value = RangeBearing> {
    (prop_oneof![1 => Just(0.0), 12 => 0.0..30.0f64, 1 => Just(1e200), 1 => Just(1e300)], -4.0..4.0f64)
        .prop_map(|(r, b)| RangeBearing::new(r, b))
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn hostile_steps_never_panic(
        map in prop::collection::vec(feature(), 0..6),
        start_var in scale(),
        q_var in scale(),
        scans in prop::collection::vec(prop::collection::vec(measurement(), 0..5), 1..4),
        explicit in any::<bool>(),
        r_var in prop_oneof![Just(0.0), 1e-8..1.0f64],
        resample_below in 0.0..=1.0f64,
    ) {
        let noise = MeasurementNoise { r: Mat2::new(r_var, 0.0, 0.0, r_var), range_per_metre: 0.01 };
        let mut cfg = ParticleConfig::new(6, 0.95, noise);
        cfg.resample_below = resample_below;
        if explicit {
            cfg.negative_info = NegativeInfo::Explicit {
                method: Arc::new(MonteCarlo::new(256, 5, 0.95).unwrap()),
                prior_visibility: 1.0,
            };
        }
        let start_cov = Mat3::from_diagonal_element(start_var);
        let rng = Pcg64::new(7, 9);
        let Ok(mut pf) = ParticleFilter::new(cfg, Pose2::new(0.5, -0.5, 0.1), &start_cov, &map, rng) else {
            // Only a start covariance or map that overflows may be refused.
            return Ok(());
        };
        let footprint = Footprint::along_step(Sector::new(15.0, 0.6).unwrap(), 1.0, 2);
        for zs in &scans {
            let before = pf.clone();
            let scan = ParticleScan::at_robot(zs, footprint);
            match pf.step(&Pose2::new(1.0, 0.0, 0.05), &Mat3::from_diagonal_element(q_var), &scan) {
                Ok(report) => {
                    let sum: f64 = pf.weights().iter().sum();
                    prop_assert!((sum - 1.0).abs() < 1e-9, "weights sum to {sum}");
                    prop_assert!(pf.weights().iter().all(|w| w.is_finite() && *w >= 0.0));
                    prop_assert!(report.ess.is_finite() && report.ess >= 1.0 - 1e-9);
                    prop_assert!(pf.best() < pf.len());
                    prop_assert_eq!(pf.matched_at_last_step(pf.best()).len(), zs.len());
                }
                Err(e) => {
                    prop_assert!(matches!(e, ParticleError::Extinct { .. }), "{e}");
                    prop_assert_eq!(pf.particles(), before.particles());
                    prop_assert_eq!(pf.weights(), before.weights());
                    break;
                }
            }
        }
    }
}
