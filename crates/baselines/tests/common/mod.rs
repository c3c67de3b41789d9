//! Shared by the tests: the golden fixture's reader and an exhaustive
//! search written independently of the crate's branch and bound.
#![allow(dead_code)]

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
