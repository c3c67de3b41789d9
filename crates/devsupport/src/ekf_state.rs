//! The EKF state the benchmarks time, shared by `benches/ekf.rs` and
//! `examples/update_timing.rs` (the filterpy comparison), so that both time
//! the very same numbers (and the `covariance_options` tool).

// A fixed, known-good state for timing: a failure here is a bug of the benchmark itself.
#![allow(clippy::unwrap_used)]

use naps_ekf::{Pairing, SlamState};
use naps_geometry::{Gaussian2, Mat2, Mat3, Pose2, RangeBearing, Vec2};
use std::f64::consts::PI;

/// A fixed xorshift64* sequence in [−1, 1) (no dependency, same numbers everywhere).
struct Fixed(u64);

impl Fixed {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// The measurement noise of the timed updates (3 cm, 0.125°).
pub fn noise() -> Mat2 {
    Mat2::new(0.03f64.powi(2), 0.0, 0.0, 0.125f64.to_radians().powi(2))
}

/// The odometry noise of the timed predictions.
pub fn odometry() -> Mat3 {
    Mat3::from_diagonal(&nalgebra::Vector3::new(0.01, 0.01, 1.0f64.to_radians().powi(2)))
}

/// The state of the module docs, with `n` features (`n ≥ 4`).
pub fn build_state(n: usize) -> SlamState {
    let mut rng = Fixed(20110509);
    let robot_cov = Mat3::from_diagonal(&nalgebra::Vector3::new(16.0, 64.0, 2.0f64.to_radians().powi(2)));
    let mut s = SlamState::new(Pose2::new(15.0, -15.0, PI / 2.0), &robot_cov).unwrap();
    let n_prior = n - 2;
    let side = (n_prior as f64).sqrt().ceil() as usize;
    for k in 0..n_prior {
        let (i, j) = (k / side, k % side);
        let (se, sn) = (1.0 + 0.2 * rng.next(), 1.0 + 0.2 * rng.next());
        let rho = 0.3 * rng.next();
        let cov = Mat2::new(se * se, rho * se * sn, rho * se * sn, sn * sn);
        s.add_prior_feature(&Gaussian2::new_unchecked(Vec2::new(10.0 * j as f64, 10.0 * i as f64), cov)).unwrap();
    }
    let r = noise();
    let q = odometry();
    for step in 0..6 {
        s.predict(&Pose2::new(3.0, 0.0, 0.02 * rng.next()), &q).unwrap();
        let k = if step < 4 { 1 } else { 2 };
        let pairings: Vec<Pairing> = (0..k)
            .map(|a| {
                let f = (3 * step + 5 * a) % n_prior;
                let pm = s.predict_measurement(f, &r).unwrap();
                let z = RangeBearing::new(
                    pm.z_hat.range + 3.0 * 0.03 * rng.next(),
                    pm.z_hat.bearing + 3.0 * 0.125f64.to_radians() * rng.next(),
                );
                Pairing { feature: f, z }
            })
            .collect();
        let ji = s.joint_innovation(&pairings, &r).unwrap();
        s.update(&ji).unwrap();
    }
    s.augment(&RangeBearing::new(8.0, 0.1), &r).unwrap();
    s.augment(&RangeBearing::new(12.0, -0.15), &r).unwrap();
    assert_eq!(s.n_features(), n);
    s.check_covariance().unwrap();
    s
}
