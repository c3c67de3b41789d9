//! Shared by the tests: the golden fixture's reader and an exhaustive
//! search written independently of the crate's branch and bound.
#![allow(clippy::unwrap_used, clippy::panic, dead_code)]

use naps_baselines::{Compatibility, Innovations, TieBreak};
use naps_geometry::{Mat2, Mat3, Pose2, RangeBearing, Vec2};

/// One case of `fixtures/jcbb/golden.csv` (format: `fixtures/jcbb/README.md`).
#[derive(Debug, Clone)]
pub struct GoldenCase {
    pub id: usize,
    pub kind: String,
    pub p: f64,
    pub m: usize,
    pub n: usize,
    pub robot: Option<Pose2>,
    pub robot_cov: Option<Mat3>,
    pub features: Vec<Vec2>,
    pub feature_covs: Vec<Mat2>,
    pub r: Vec<Mat2>,
    pub z: Vec<RangeBearing>,
    pub h: Vec<RangeBearing>,
    /// `HPHᵀ`, full, row-major.
    pub hph: Vec<f64>,
    /// `chi2[dof − 1]`, dof = 1 … 2m.
    pub chi2: Vec<f64>,
    pub jcbb: Vec<Option<usize>>,
    pub nn: Vec<Option<usize>>,
}

fn numbers(field: &str) -> Vec<f64> {
    field.split_whitespace().map(|s| s.parse().unwrap_or_else(|e| panic!("{s:?}: {e}"))).collect()
}

fn answer(field: &str) -> Vec<Option<usize>> {
    field
        .split_whitespace()
        .map(|s| match s.parse::<usize>().unwrap_or_else(|e| panic!("{s:?}: {e}")) {
            0 => None,
            f => Some(f - 1),
        })
        .collect()
}

fn pairs_of(v: &[f64]) -> Vec<[f64; 2]> {
    v.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
}

fn mat2s(v: &[f64]) -> Vec<Mat2> {
    v.chunks_exact(4).map(|c| Mat2::new(c[0], c[1], c[2], c[3])).collect()
}

/// The cases of the committed fixture.
pub fn golden_cases() -> Vec<GoldenCase> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/jcbb/golden.csv");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().expect("a header line");
    assert_eq!(header, "case,kind,p,m,n,robot,robot_cov,features,feature_covs,r,z,h,hph_upper,chi2,jcbb,nn");
    lines
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), 16, "{line}");
            let (m, n): (usize, usize) = (f[3].parse().unwrap(), f[4].parse().unwrap());
            let robot = numbers(f[5]);
            let robot_cov = numbers(f[6]);
            let upper = numbers(f[12]);
            let d = 2 * n;
            assert_eq!(upper.len(), d * (d + 1) / 2, "case {}", f[0]);
            let mut hph = vec![0.0; d * d];
            let mut it = upper.iter();
            for i in 0..d {
                for k in i..d {
                    let v = *it.next().unwrap();
                    hph[i * d + k] = v;
                    hph[k * d + i] = v;
                }
            }
            let case = GoldenCase {
                id: f[0].parse().unwrap(),
                kind: f[1].to_string(),
                p: f[2].parse().unwrap(),
                m,
                n,
                robot: (robot.len() == 3).then(|| Pose2::new(robot[0], robot[1], robot[2])),
                robot_cov: (robot_cov.len() == 9).then(|| Mat3::from_row_slice(&robot_cov)),
                features: pairs_of(&numbers(f[7])).into_iter().map(|[x, y]| Vec2::new(x, y)).collect(),
                feature_covs: mat2s(&numbers(f[8])),
                r: mat2s(&numbers(f[9])),
                z: pairs_of(&numbers(f[10])).into_iter().map(|[a, b]| RangeBearing::new(a, b)).collect(),
                h: pairs_of(&numbers(f[11])).into_iter().map(|[a, b]| RangeBearing::new(a, b)).collect(),
                hph,
                chi2: numbers(f[13]),
                jcbb: answer(f[14]),
                nn: answer(f[15]),
            };
            assert_eq!((case.z.len(), case.r.len(), case.h.len()), (m, m, n), "case {}", case.id);
            assert_eq!((case.jcbb.len(), case.nn.len(), case.chi2.len()), (m, m, 2 * m), "case {}", case.id);
            case
        })
        .collect()
}

/// True when no feature appears twice in `assignment`.
pub fn distinct(assignment: &[Option<usize>]) -> bool {
    let paired: Vec<usize> = assignment.iter().flatten().copied().collect();
    paired.iter().enumerate().all(|(a, f)| !paired[..a].contains(f))
}

pub fn pairings_of(assignment: &[Option<usize>]) -> Vec<(usize, usize)> {
    assignment.iter().enumerate().filter_map(|(j, a)| a.map(|f| (j, f))).collect()
}

/// Whether `assignment` is in JCBB's space: distinct features, every
/// pairing individually compatible, every prefix (in scan order) within the
/// joint gate of its size. Computed from scratch.
pub fn prefix_compatible<I: Innovations>(compat: &Compatibility<I>, assignment: &[Option<usize>]) -> Option<f64> {
    if !distinct(assignment) {
        return None;
    }
    let pairs = pairings_of(assignment);
    if !pairs.iter().all(|&(j, f)| compat.is_compatible(j, f)) {
        return None;
    }
    let mut d2 = 0.0;
    for k in 1..=pairs.len() {
        d2 = compat.joint_mahalanobis_sq(&pairs[..k]).ok()?;
        if d2 > compat.gates().joint(k)? {
            return None;
        }
    }
    Some(d2)
}

/// Every assignment (each measurement: any feature, or none), in JCBB's
/// depth-first order — features by index, the star last — without any
/// gating or pruning during the enumeration.
pub fn all_assignments(m: usize, n: usize) -> Vec<Vec<Option<usize>>> {
    fn rec(j: usize, m: usize, n: usize, cur: &mut Vec<Option<usize>>, out: &mut Vec<Vec<Option<usize>>>) {
        if j == m {
            out.push(cur.clone());
            return;
        }
        for f in (0..n).map(Some).chain([None]) {
            cur.push(f);
            rec(j + 1, m, n, cur, out);
            cur.pop();
        }
    }
    let mut out = Vec::new();
    rec(0, m, n, &mut Vec::new(), &mut out);
    out
}

/// The exhaustive answer: among all assignments in JCBB's space, the most
/// pairings; ties by `ties` (first in depth-first order, or least joint
/// distance and then first).
pub fn exhaustive<I: Innovations>(compat: &Compatibility<I>, ties: TieBreak) -> (Vec<Option<usize>>, f64) {
    let mut best: Option<(Vec<Option<usize>>, usize, f64)> = None;
    for a in all_assignments(compat.n_measurements(), compat.n_features()) {
        let Some(d2) = prefix_compatible(compat, &a) else { continue };
        let k = a.iter().flatten().count();
        let better = match &best {
            None => true,
            Some((_, bk, bd)) => k > *bk || (ties == TieBreak::SmallestDistance && k == *bk && d2 < *bd),
        };
        if better {
            best = Some((a, k, d2));
        }
    }
    let (a, _, d2) = best.expect("the all-star assignment is always in the space");
    (a, d2)
}

/// Draws from a list of uniform `[0, 1)` numbers (a proptest input), in
/// turn and cyclically: the problem builders below are deterministic
/// functions of that list, so proptest can shrink it.
pub struct Draws<'a> {
    u: &'a [f64],
    i: usize,
}

impl<'a> Draws<'a> {
    pub fn new(u: &'a [f64]) -> Self {
        assert!(!u.is_empty());
        Draws { u, i: 0 }
    }
    pub fn next(&mut self) -> f64 {
        let x = self.u[self.i % self.u.len()];
        self.i += 1;
        x
    }
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
    pub fn index(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

/// A random problem in the reference's form: `n` predictions (often
/// clustered, sometimes with an exact twin), a dense correlated `HPHᵀ`,
/// `m` measurements near features or clutter, a noise per measurement.
pub fn matrix_problem(m: usize, n: usize, u: &[f64]) -> naps_baselines::MatrixPrediction {
    let mut d = Draws::new(u);
    let clustered = d.next() < 0.6;
    let mut h: Vec<RangeBearing> = Vec::with_capacity(n);
    for k in 0..n {
        if clustered && k > 0 {
            let b = h[0];
            h.push(RangeBearing::new(b.range + d.uniform(-1.0, 1.0), b.bearing + d.uniform(-0.05, 0.05)));
        } else {
            h.push(RangeBearing::new(d.uniform(4.0, 18.0), d.uniform(-0.9, 0.9)));
        }
    }
    let dim = 2 * n;
    let cols = dim + 1;
    let a: Vec<f64> = (0..dim * cols).map(|_| d.uniform(-1.0, 1.0)).collect();
    let mut c = vec![0.0; dim * dim];
    for i in 0..dim {
        for k in 0..dim {
            c[i * dim + k] = (0..cols).map(|t| a[i * cols + t] * a[k * cols + t]).sum();
        }
    }
    let sd: Vec<f64> =
        (0..dim).map(|i| if i % 2 == 0 { d.uniform(0.05, 1.0) } else { d.uniform(0.005, 0.05) }).collect();
    let mut hph = vec![0.0; dim * dim];
    for i in 0..dim {
        for k in 0..=i {
            let v = sd[i] * sd[k] * c[i * dim + k] / (c[i * dim + i] * c[k * dim + k]).sqrt();
            hph[i * dim + k] = v;
            hph[k * dim + i] = v;
        }
    }
    if n >= 2 && d.next() < 0.2 {
        // Feature 1 an exact twin of feature 0: exact ties.
        h[1] = h[0];
        for i in 0..dim {
            for r in 0..2 {
                hph[(2 + r) * dim + i] = hph[r * dim + i];
            }
        }
        for i in 0..dim {
            for r in 0..2 {
                hph[i * dim + 2 + r] = hph[i * dim + r];
            }
        }
    }
    let mut z = Vec::with_capacity(m);
    let mut r = Vec::with_capacity(m);
    for _ in 0..m {
        let rj = Mat2::new(d.uniform(0.02, 0.4).powi(2), 0.0, 0.0, d.uniform(0.002, 0.02).powi(2));
        let k = d.index(n);
        let (s_r, s_b) =
            ((hph[2 * k * dim + 2 * k] + rj[(0, 0)]).sqrt(), (hph[(2 * k + 1) * dim + 2 * k + 1] + rj[(1, 1)]).sqrt());
        z.push(if d.next() < 0.8 {
            RangeBearing::new(h[k].range + d.uniform(-2.0, 2.0) * s_r, h[k].bearing + d.uniform(-2.0, 2.0) * s_b)
        } else {
            RangeBearing::new(h[k].range + d.uniform(-3.0, 3.0), h[k].bearing + d.uniform(-0.2, 0.2))
        });
        r.push(rj);
    }
    naps_baselines::MatrixPrediction::new(h, hph, z, r).expect("a valid random problem")
}

/// A random SLAM problem: a robot, `n_prior` a-priori features ahead,
/// `n_mapped` features mapped from earlier detections (correlated with the
/// robot and each other), one prediction step, and `m` measurements taken by
/// the sweeps of a swept footprint — from the features under a common robot
/// error (so joint compatibility matters), or clutter.
pub fn state_problem(
    m: usize,
    n_prior: usize,
    n_mapped: usize,
    u: &[f64],
) -> (naps_ekf::SlamState, Vec<naps_baselines::Measurement>, naps_baselines::MeasurementNoise) {
    use naps_geometry::{Footprint, Gaussian2, Sector, sensor};
    let mut d = Draws::new(u);
    let robot = Pose2::new(d.uniform(-5.0, 5.0), d.uniform(-5.0, 5.0), d.uniform(-3.0, 3.0));
    let prr = Mat3::from_diagonal(&naps_geometry::Vec3::new(
        d.uniform(0.1, 1.5).powi(2),
        d.uniform(0.1, 1.5).powi(2),
        d.uniform(0.01, 0.08).powi(2),
    ));
    let mut state = naps_ekf::SlamState::new(robot, &prr).expect("finite");
    let ahead = |d: &mut Draws| {
        let (rg, b) = (d.uniform(4.0, 16.0), d.uniform(-0.8, 0.8));
        Vec2::new(robot.x + rg * (robot.theta + b).cos(), robot.y + rg * (robot.theta + b).sin())
    };
    // Half the maps are a row across the heading, spaced about the robot's σ: ambiguous.
    let row = d.next() < 0.5;
    let (start, spacing) = (ahead(&mut d), d.uniform(1.0, 3.0));
    let across = Vec2::new(-robot.theta.sin(), robot.theta.cos());
    for k in 0..n_prior {
        let mean = if row { start + across * (spacing * k as f64) } else { ahead(&mut d) };
        let cov = Mat2::new(d.uniform(0.05, 1.0).powi(2), 0.0, 0.0, d.uniform(0.05, 1.0).powi(2));
        state.add_prior_feature(&Gaussian2::new(mean, cov).expect("SPD")).expect("finite");
    }
    let r = Mat2::new(d.uniform(0.03, 0.3).powi(2), 0.0, 0.0, d.uniform(0.003, 0.02).powi(2));
    let noise = naps_baselines::MeasurementNoise { r, range_per_metre: if d.next() < 0.3 { 0.01 } else { 0.0 } };
    for _ in 0..n_mapped {
        let z = RangeBearing::new(d.uniform(4.0, 16.0), d.uniform(-0.8, 0.8));
        state.augment(&z, &noise.at(z.range)).expect("finite");
    }
    let q = Mat3::from_diagonal(&naps_geometry::Vec3::new(0.01, 0.01, 0.0004));
    state.predict(&Pose2::new(1.0, 0.0, 0.02), &q).expect("finite");
    let footprint = Footprint::along_step(Sector::new(20.0, 1.2).expect("a sector"), 2.0, 3);
    let now = state.robot();
    // The truth: a common robot error, each feature off its mean a little.
    let truth =
        Pose2::new(now.x + d.uniform(-1.0, 1.0), now.y + d.uniform(-1.0, 1.0), now.theta + d.uniform(-0.05, 0.05));
    let n = state.n_features();
    let scan = (0..m)
        .map(|_| {
            let mount = footprint.mount(d.index(3));
            let z = if n > 0 && d.next() < 0.8 {
                let f = state.feature(d.index(n)).expect("in range")
                    + Vec2::new(d.uniform(-0.3, 0.3), d.uniform(-0.3, 0.3));
                let z = sensor::observe(&truth.compose(&mount), &f);
                RangeBearing::new(
                    z.range + d.uniform(-2.0, 2.0) * r[(0, 0)].sqrt(),
                    z.bearing + d.uniform(-2.0, 2.0) * r[(1, 1)].sqrt(),
                )
            } else {
                RangeBearing::new(d.uniform(3.0, 18.0), d.uniform(-1.0, 1.0))
            };
            naps_baselines::Measurement::new(z, mount)
        })
        .collect();
    (state, scan, noise)
}
