//! The forward-looking sonar: its footprint and its range–bearing model.
//!
//! The sensor sits at the robot's origin looking along its heading. A feature
//! at world position `f`, seen from pose `x_r = (t, θ)`, with `d = f − t`,
//! `q = |d|²`:
//!
//! ```text
//! h(x_r, f) = ( r, b ) = ( √q,  wrap(atan2(d_y, d_x) − θ) )                      observe
//!
//! ∂h/∂x_r = | −d_x/r  −d_y/r   0 |        ∂h/∂f = |  d_x/r  d_y/r |                observe_jacobians
//!           |  d_y/q  −d_x/q  −1 |                | −d_y/q  d_x/q |
//!
//! g(x_r, z) = t + r·(cos(θ+b), sin(θ+b))                                          inverse_observe
//!
//! ∂g/∂x_r = | 1  0  −r·sin(θ+b) |          ∂g/∂z = | cos(θ+b)  −r·sin(θ+b) |       inverse_observe_jacobians
//!           | 0  1   r·cos(θ+b) |                  | sin(θ+b)   r·cos(θ+b) |
//!
//! ρ(x_r, f) = Rᵀ(θ)·d                                                             relative_position
//! ∂ρ/∂x_r = | −cos θ  −sin θ   ρ_y |       ∂ρ/∂f = Rᵀ(θ)                           relative_position_jacobians
//!           |  sin θ  −cos θ  −ρ_x |
//! ```
//!
//! The footprint `s_t` is the sector `{ρ : |ρ| ≤ R, |∠ρ| ≤ α}` in the sensor
//! frame ([`Sector`]).

use crate::gaussian::Gaussian2;
pub use crate::noise::MeasurementNoise;
use crate::{GeometryError, Mat2, Mat2x3, Pose2, Vec2, wrap_angle};
use std::f64::consts::PI;

/// A range–bearing measurement: `range` in metres, `bearing` in radians in
/// the robot frame, wrapped to `(−π, π]`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RangeBearing {
    /// Range, metres.
    pub range: f64,
    /// Bearing, radians, counter-clockwise from the robot's heading.
    pub bearing: f64,
}

impl RangeBearing {
    /// A measurement from its two components.
    #[inline]
    pub const fn new(range: f64, bearing: f64) -> Self {
        Self { range, bearing }
    }

    /// The angle-aware difference `self − other` (the innovation `z − ẑ`).
    #[inline]
    pub fn difference(&self, other: &RangeBearing) -> Vec2 {
        Vec2::new(self.range - other.range, wrap_angle(self.bearing - other.bearing))
    }

    /// The measured point in the sensor frame.
    #[inline]
    pub fn to_local(&self) -> Vec2 {
        let (s, c) = self.bearing.sin_cos();
        Vec2::new(self.range * c, self.range * s)
    }
}

/// Below this range (metres) the measurement Jacobian is undefined.
pub const MIN_RANGE: f64 = 1e-9;

/// The measurement `h(x_r, f)` of feature `f` from pose `x_r`.
#[inline]
pub fn observe(pose: &Pose2, feature: &Vec2) -> RangeBearing {
    let dx = feature[0] - pose.x;
    let dy = feature[1] - pose.y;
    RangeBearing::new(dx.hypot(dy), wrap_angle(dy.atan2(dx) - pose.theta))
}

/// The Jacobians `(∂h/∂x_r, ∂h/∂f)` of [`observe`].
///
/// # Errors
/// [`GeometryError::OutOfRange`] when the feature is at the robot's position
/// (range below [`MIN_RANGE`]), where the bearing is undefined.
#[inline]
pub fn observe_jacobians(pose: &Pose2, feature: &Vec2) -> Result<(Mat2x3, Mat2), GeometryError> {
    let dx = feature[0] - pose.x;
    let dy = feature[1] - pose.y;
    let q = dx * dx + dy * dy;
    let r = q.sqrt();
    if r.is_nan() || r < MIN_RANGE {
        return Err(GeometryError::OutOfRange {
            what: "range from robot to feature",
            value: r,
            rule: "must be > 1e-9 m for the measurement Jacobian",
        });
    }
    let hr = Mat2x3::new(-dx / r, -dy / r, 0.0, dy / q, -dx / q, -1.0);
    let hf = Mat2::new(dx / r, dy / r, -dy / q, dx / q);
    Ok((hr, hf))
}

/// The inverse measurement `g(x_r, z)`: where a feature measured as `z` from `x_r` lies.
#[inline]
pub fn inverse_observe(pose: &Pose2, z: &RangeBearing) -> Vec2 {
    let (s, c) = (pose.theta + z.bearing).sin_cos();
    Vec2::new(pose.x + z.range * c, pose.y + z.range * s)
}

/// The Jacobians `(∂g/∂x_r, ∂g/∂z)` of [`inverse_observe`].
#[inline]
pub fn inverse_observe_jacobians(pose: &Pose2, z: &RangeBearing) -> (Mat2x3, Mat2) {
    let (s, c) = (pose.theta + z.bearing).sin_cos();
    let r = z.range;
    let gr = Mat2x3::new(1.0, 0.0, -r * s, 0.0, 1.0, r * c);
    let gz = Mat2::new(c, -r * s, s, r * c);
    (gr, gz)
}

/// The feature's position in the sensor frame, `ρ = Rᵀ(θ)(f − t)`.
#[inline]
pub fn relative_position(pose: &Pose2, feature: &Vec2) -> Vec2 {
    pose.to_local(feature)
}

/// The Jacobians `(∂ρ/∂x_r, ∂ρ/∂f)` of [`relative_position`].
#[inline]
pub fn relative_position_jacobians(pose: &Pose2, feature: &Vec2) -> (Mat2x3, Mat2) {
    let (s, c) = pose.theta.sin_cos();
    let rho = pose.to_local(feature);
    let jr = Mat2x3::new(-c, -s, rho[1], s, -c, -rho[0]);
    let jf = Mat2::new(c, s, -s, c);
    (jr, jf)
}

/// The sonar footprint: a circular sector of radius `range` and half-angle
/// `half_angle`, apex at the sensor, centred on its heading.
///
/// With the `serde` feature it is written as `{ range, half_angle }` and read
/// back through [`Sector::new`], so a deserialised sector is always valid.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(try_from = "SectorSpec", into = "SectorSpec")
)]
pub struct Sector {
    range: f64,
    half_angle: f64,
    cos_half: f64,
    sin_half: f64,
}

/// The serialised form of a [`Sector`]: what [`Sector::new`] takes.
#[cfg(feature = "serde")]
#[derive(serde::Serialize, serde::Deserialize)]
struct SectorSpec {
    range: f64,
    half_angle: f64,
}

#[cfg(feature = "serde")]
impl From<Sector> for SectorSpec {
    fn from(s: Sector) -> Self {
        SectorSpec { range: s.range, half_angle: s.half_angle }
    }
}

#[cfg(feature = "serde")]
impl TryFrom<SectorSpec> for Sector {
    type Error = GeometryError;
    fn try_from(s: SectorSpec) -> Result<Self, GeometryError> {
        Sector::new(s.range, s.half_angle)
    }
}

impl Sector {
    /// A footprint of radius `range` (metres, > 0) and half-angle
    /// `half_angle` (radians, within (0, π)).
    ///
    /// # Errors
    /// [`GeometryError::InvalidSector`] naming both values otherwise.
    pub fn new(range: f64, half_angle: f64) -> Result<Self, GeometryError> {
        if !(range > 0.0 && range.is_finite() && half_angle > 0.0 && half_angle < PI) {
            return Err(GeometryError::InvalidSector { range, half_angle });
        }
        let (sin_half, cos_half) = half_angle.sin_cos();
        Ok(Self { range, half_angle, cos_half, sin_half })
    }

    /// Radius, metres.
    #[inline]
    pub fn range(&self) -> f64 {
        self.range
    }

    /// Half-angle, radians.
    #[inline]
    pub fn half_angle(&self) -> f64 {
        self.half_angle
    }

    /// Area `α·R²`, square metres.
    #[inline]
    pub fn area(&self) -> f64 {
        self.half_angle * self.range * self.range
    }

    /// Whether a point given in the sensor frame lies in the closed sector.
    ///
    /// The angular test is `∠ρ ≤ α ⇔ ρ_x ≥ |ρ|·cos α`, done without a square
    /// root or an `atan2` so that Monte Carlo loops can call it per point.
    #[inline]
    pub fn contains_local(&self, p: &Vec2) -> bool {
        let r2 = p[0] * p[0] + p[1] * p[1];
        if r2 > self.range * self.range {
            return false;
        }
        let c2 = self.cos_half * self.cos_half;
        if self.cos_half >= 0.0 { p[0] >= 0.0 && p[0] * p[0] >= r2 * c2 } else { p[0] >= 0.0 || p[0] * p[0] <= r2 * c2 }
    }

    /// Whether the world point `p` lies in the footprint of a sensor at `pose`.
    #[inline]
    pub fn contains(&self, pose: &Pose2, p: &Vec2) -> bool {
        self.contains_local(&pose.to_local(p))
    }

    /// The smallest squared Mahalanobis distance, under the Gaussian `g`
    /// (in the sensor frame), from `g`'s mean to any point of the sector; 0
    /// when the mean is inside.
    ///
    /// Computed as the smallest `k` for which [`Sector::ellipse_meets`]`(g, k)`
    /// holds — the ellipses `{q ≤ k}` are nested, so that predicate is
    /// monotone in `k` — by bracketing and bisection: the lower end starts at
    /// `dist²/λ_max` (no point of the sector is closer, `dist` the Euclidean
    /// distance from the mean to the sector), the upper end doubles from there
    /// until the ellipse meets the sector, and bisection stops when the bracket
    /// is below `10⁻¹²` relative; the upper end is returned. It costs some
    /// fifty calls of [`Sector::ellipse_meets`]: it is meant for diagnostics
    /// and tests, not for hot loops (use [`Sector::ellipse_meets`] there).
    ///
    /// A singular `Σ` is taken as the limit (see [`Sector::ellipse_meets`]):
    /// a point mass outside the sector is at distance `+∞`; a line whose
    /// support misses the sector comes out as a huge number (the doubling runs
    /// until the curve search's bounds overflow, near `10³⁰⁷`) or `+∞`. `NaN`
    /// for a Gaussian with non-finite entries.
    pub fn mahalanobis_sq_to(&self, g: &Gaussian2) -> f64 {
        if !g.is_finite() {
            return f64::NAN;
        }
        if self.contains_local(&g.mean) {
            return 0.0;
        }
        let (l1, _, _) = g.principal_axes();
        let dist = distance_to_sector(g.mean[0], g.mean[1], self.range, self.sin_half, self.cos_half);
        if l1 <= 0.0 {
            return f64::INFINITY;
        }
        // Bracket: `lo` never meets (or is the answer to rounding), `hi` meets.
        let mut lo = dist * dist / l1;
        let mut hi = lo;
        loop {
            hi = if hi > 0.0 { 2.0 * hi } else { f64::MIN_POSITIVE };
            if !hi.is_finite() {
                return f64::INFINITY;
            }
            if self.ellipse_meets(g, hi) {
                break;
            }
            lo = hi;
        }
        while hi - lo > 1e-12 * hi {
            let mid = 0.5 * (lo + hi);
            if !(mid > lo && mid < hi) {
                break;
            }
            if self.ellipse_meets(g, mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }

    /// Whether the ellipse `E = {ρ : (ρ−μ)ᵀΣ⁻¹(ρ−μ) ≤ k}` of the Gaussian `g`
    /// (sensor frame) meets the closed footprint `S`; `k = χ²₂(0.95) ≈ 5.991`
    /// gives the thesis' "95 % ellipse" test [3.3.2].
    ///
    /// ## The decision
    ///
    /// After a cheap rejection — `E` lies within the disc of radius
    /// `√(k·λ_max)` around `μ`, so if that disc misses the range circle so
    /// does `E` — `E ∩ S ≠ ∅` is decided as
    ///
    /// 1. `μ ∈ S` (then `E ∩ S ∋ μ`), or
    /// 2. the apex `0 ∈ E` (this covers `S ⊂ E`), or
    /// 3. the boundary curve `x(t) = μ + √(kλ₁)·cos t·e₁ + √(kλ₂)·sin t·e₂`
    ///    (`λᵢ`, `eᵢ` the eigenvalues and unit eigenvectors of `Σ` from
    ///    [`Gaussian2::principal_axes`]: `λ₂` to full relative precision and
    ///    `e₁` without trigonometry, so a thin ellipse keeps its width) enters `S`.
    ///
    /// These are exhaustive: if `E ∩ S ≠ ∅` and 2 fails, the segment from a
    /// point of `E ∩ S` to the apex lies in `S` (a sector is star-shaped about
    /// its apex), starts in `E` and ends outside it, so it crosses `∂E` inside
    /// `S`. Nothing is minimised over the arc: a thin ellipse crossing the arc
    /// (whose Mahalanobis distance along the arc is a narrow well, easily
    /// missed by sampling the arc) is no harder than a round one, because the
    /// curve is parameterised by the ellipse's own angle.
    ///
    /// ## Step 3: branch and bound on `t`
    ///
    /// The parameter circle starts as 16 intervals (midpoints from a table, no
    /// trigonometry); each interval with midpoint `t_m` and half-width `h` is
    /// judged by `x_m = x(t_m)` and `x′_m = x′(t_m)`:
    ///
    /// * `x_m ∈ S` (exactly [`Sector::contains_local`]): "meets" — a point of
    ///   `∂E` in `S` is a certificate;
    /// * the piece `x([t_m − h, t_m + h])` provably misses `S`: discarded;
    /// * otherwise: bisected, depth first.
    ///
    /// The proofs of a miss rest on two facts about the curve:
    /// `|x′| ≤ L = √(kλ₁)` and `x″ = −(x − μ)`, so `|x″| ≤ L` too. Hence for
    /// any smooth `f` along the curve with `|f″| ≤ K`, Taylor's theorem bounds
    /// `f ≥ f(t_m) − |f′(t_m)|·h − K·h²/2` on the piece. Write `S = D ∩ W`
    /// (disc `|x| ≤ R`, wedge `|∠x| ≤ α`); the wedge is the intersection of the
    /// half-planes `H± = {n±·x ≤ 0}`, `n± = (−sin α, ±cos α)` (pointing out of
    /// the wedge across the edge at bearing `±α`), when `α ≤ π/2`, and their
    /// union when `α > π/2`: then `S = C₊ ∪ C₋` with the half discs
    /// `C± = D ∩ H±`, and a piece misses `S` when it misses both. A piece
    /// misses a convex part (`S` itself when `α ≤ π/2`, else `C±`) when any of
    /// these holds:
    ///
    /// - (a) *Lipschitz*: `x_m` is farther than `L·h` from the part (the piece
    ///   stays within `L·h` of `x_m`);
    /// - (b) *the disc*: `d = |x|² − R²` has `d′ = 2x·x′` and
    ///   `d″ = 2|x′|² − 2x·(x − μ)`, so `|d″| ≤ K_d = 2L(2L + |μ|)`; a positive
    ///   Taylor bound puts the piece outside `D`;
    /// - (c) *an edge line*: `l± = n±·x` has `|l±″| ≤ L`; a positive bound puts
    ///   the piece outside `H±`;
    /// - (d) *the tangent line*: with `n` a unit normal of `x′_m` (either sign)
    ///   and `h_C(n) = max_{y∈C} n·y` the support function of the part, the
    ///   half-plane `{n·y ≤ h_C(n)}` holds the part, and `f = n·x − h_C(n)` has
    ///   `f′(t_m) = 0`, `|f″| ≤ L`. In closed form, `h_S(n) = R` when the
    ///   bearing of `n` is within `α` (`n_x ≥ cos α`), else
    ///   `max(0, R·(n_x cos α + |n_y| sin α))` (a corner or the apex); for a
    ///   half disc `h_{C±}(n) = R` when `n·n± ≤ 0`, else `R·|n·e±|`,
    ///   `e± = (cos α, ±sin α)` (an end of its diameter).
    ///
    /// The Lipschitz bound alone prunes a piece only once `L·h` is below its
    /// distance to `S`, so near a tangency with a gap `g ≪ L` about `√(L/g)`
    /// pieces survive — the budget would run out at `g/L ~ 10⁻⁶`. The
    /// second-order bounds (b)–(d) are exact to `O(h²)` and leave a bounded
    /// number of pieces per level: (b) and (c) near a tangency to the arc or
    /// an edge line, (d) where the curve passes a corner or the apex. A
    /// tangency then resolves to rounding in a few hundred evaluations, and
    /// [`Sector::mahalanobis_sq_to`] can bisect on this predicate.
    ///
    /// Pieces shorter than `10⁻¹²` rad (the curve within ~`10⁻¹²·L` of `S`)
    /// and a budget of 4096 bisections, if ever exhausted, both answer
    /// "meets" — the conservative side for a gate, which only costs a count.
    /// The pruning bounds are evaluated in floating point; a piece within
    /// rounding of `S` (a tangency to ~10⁻¹⁶ relative) may go either way.
    ///
    /// A singular `Σ` is handled as the limit: a line's ellipse is its
    /// segment of half-length `√(kλ₁)`, a point mass's is the point. `false`
    /// for a Gaussian with non-finite entries or for `k < 0` or NaN.
    pub fn ellipse_meets(&self, g: &Gaussian2, k: f64) -> bool {
        if !g.is_finite() || k.is_nan() || k < 0.0 {
            return false;
        }
        let (mx, my) = (g.mean[0], g.mean[1]);
        // Cheap rejection: the ellipse lies within √(k·λ_max) of its centre.
        let reach = (k * g.max_eigenvalue().max(0.0)).sqrt();
        let n2 = mx * mx + my * my;
        let far = self.range + reach;
        if n2 > far * far {
            return false;
        }
        // 1. The mean in S.
        if self.contains_local(&g.mean) {
            return true;
        }
        let (l1, l2, e1) = g.principal_axes();
        let (cp, sp) = (e1[0], e1[1]);
        let (p1, p2) = (cp * mx + sp * my, -sp * mx + cp * my);
        // 2. The apex in E: p₁²/λ₁ + p₂²/λ₂ ≤ k (0/0 read as 0: no offset along a null axis).
        let term = |p: f64, l: f64| {
            if p == 0.0 {
                0.0
            } else if l > 0.0 {
                p * p / l
            } else {
                f64::INFINITY
            }
        };
        if term(p1, l1) + term(p2, l2) <= k {
            return true;
        }
        // 3. Branch and bound on the boundary curve x(t) = μ + cos t·u + sin t·v.
        let curve = Curve::new(self, g.mean, (k * l1).sqrt(), (k * l2).sqrt(), sp, cp);
        let step = std::f64::consts::TAU / INITIAL as f64;
        let mut stack = [(0.0f64, 0.0f64); STACK];
        let mut top = 0;
        // First level, breadth first: the 16 midpoints (2i+1)·π/16, from a table (no trigonometry).
        for i in (0..INITIAL).rev() {
            let (st, ct) = MIDPOINTS[i];
            match curve.judge(st, ct, 0.5 * step) {
                Verdict::Meets => return true,
                Verdict::Misses => {}
                Verdict::Split => {
                    stack[top] = (i as f64 * step, (i + 1) as f64 * step);
                    top += 1;
                }
            }
        }
        // Then depth first, bisecting each interval into its two halves.
        let mut budget = 4096u32;
        while top > 0 {
            top -= 1;
            let (lo, hi) = stack[top];
            let quarter = 0.25 * (hi - lo);
            if quarter < 1e-12 || budget == 0 || top + 2 > STACK {
                return true;
            }
            budget -= 1;
            let mid = 0.5 * (lo + hi);
            for (a, b) in [(mid, hi), (lo, mid)] {
                let (st, ct) = (0.5 * (a + b)).sin_cos();
                match curve.judge(st, ct, quarter) {
                    Verdict::Meets => return true,
                    Verdict::Misses => {}
                    Verdict::Split => {
                        stack[top] = (a, b);
                        top += 1;
                    }
                }
            }
        }
        false
    }

    /// Euclidean distance from a point in the sensor frame to the closed
    /// sector (0 inside).
    #[inline]
    pub fn distance_to(&self, p: &Vec2) -> f64 {
        distance_to_sector(p[0], p[1], self.range, self.sin_half, self.cos_half)
    }

    /// `cos α` of the half-angle (stored at construction).
    #[inline]
    pub fn cos_half_angle(&self) -> f64 {
        self.cos_half
    }

    /// `sin α` of the half-angle (stored at construction).
    #[inline]
    pub fn sin_half_angle(&self) -> f64 {
        self.sin_half
    }
}

/// Number of first-level intervals of the boundary-curve search of [`Sector::ellipse_meets`].
const INITIAL: usize = 16;
/// Its stack: the first level plus one pending sibling per bisection depth.
const STACK: usize = INITIAL + 64;
/// `(sin, cos)` of the first-level midpoints `(2i+1)·π/16`, `i = 0 … 15`.
const MIDPOINTS: [(f64, f64); INITIAL] = {
    const C1: f64 = 0.980_785_280_403_230_4; // cos(π/16)
    const C3: f64 = 0.831_469_612_302_545_2; // cos(3π/16)
    const C5: f64 = 0.555_570_233_019_602_2; // cos(5π/16)
    const C7: f64 = 0.195_090_322_016_128_3; // cos(7π/16)
    [
        (C7, C1),
        (C5, C3),
        (C3, C5),
        (C1, C7),
        (C1, -C7),
        (C3, -C5),
        (C5, -C3),
        (C7, -C1),
        (-C7, -C1),
        (-C5, -C3),
        (-C3, -C5),
        (-C1, -C7),
        (-C1, C7),
        (-C3, C5),
        (-C5, C3),
        (-C7, C1),
    ]
};

/// What the branch and bound of [`Sector::ellipse_meets`] makes of one piece of the curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    /// Its midpoint is in the sector.
    Meets,
    /// It provably misses the sector.
    Misses,
    /// Undecided: bisect.
    Split,
}

/// The boundary curve `x(t) = μ + cos t·u + sin t·v` of an ellipse, with the
/// sector it is tested against and the bounds of [`Sector::ellipse_meets`].
#[derive(Debug, Clone, Copy)]
struct Curve<'a> {
    sector: &'a Sector,
    mx: f64,
    my: f64,
    u: (f64, f64),
    v: (f64, f64),
    /// `L = |u| ≥ |v|`, the bound on `|x′|` and on `|x″| = |x − μ|`.
    speed: f64,
    /// `K_d = 2L(2L + |μ|)`, the bound on `|d″|`, `d = |x|² − R²`.
    k_disc: f64,
}

impl<'a> Curve<'a> {
    /// The curve with semi-axes `a1 ≥ a2` along `(cos φ, sin φ)` and its normal.
    fn new(sector: &'a Sector, mean: Vec2, a1: f64, a2: f64, sp: f64, cp: f64) -> Self {
        let speed = a1.max(a2);
        let k_disc = 2.0 * speed * (2.0 * speed + mean.norm());
        Self { sector, mx: mean[0], my: mean[1], u: (a1 * cp, a1 * sp), v: (-a2 * sp, a2 * cp), speed, k_disc }
    }

    /// The verdict on the piece with midpoint `t_m` (given as `sin t_m`,
    /// `cos t_m`) and half-width `h` (the rules of [`Sector::ellipse_meets`]).
    #[inline]
    fn judge(&self, st: f64, ct: f64, h: f64) -> Verdict {
        let s = self.sector;
        let (x, y) = (self.mx + ct * self.u.0 + st * self.v.0, self.my + ct * self.u.1 + st * self.v.1);
        if s.contains_local(&Vec2::new(x, y)) {
            return Verdict::Meets;
        }
        // x′(t_m) = −sin t·u + cos t·v.
        let (dx, dy) = (-st * self.u.0 + ct * self.v.0, -st * self.u.1 + ct * self.v.1);
        let lh2 = self.speed * 0.5 * h * h;
        // (b) The disc: d = |x|² − R², d′ = 2 x·x′, |d″| ≤ K_d.
        let d = x * x + y * y - s.range * s.range;
        if d - 2.0 * (x * dx + y * dy).abs() * h - self.k_disc * 0.5 * h * h > 0.0 {
            return Verdict::Misses;
        }
        // A line functional f = n·x − c (|n| = 1, |f″| ≤ L) is positive on the whole piece.
        let beyond = |nx: f64, ny: f64, c: f64| (nx * x + ny * y - c) - (nx * dx + ny * dy).abs() * h - lh2 > 0.0;
        // (d) The line along the tangent x′(t_m), pushed out to a convex part with support function `support`.
        let speed_m = (dx * dx + dy * dy).sqrt();
        let tangent = |support: &dyn Fn(f64, f64) -> f64| {
            if speed_m.is_nan() || speed_m <= 0.0 {
                return false;
            }
            let (nx, ny) = (-dy / speed_m, dx / speed_m);
            beyond(nx, ny, support(nx, ny)) || beyond(-nx, -ny, support(-nx, -ny))
        };
        // (a) Lipschitz: the piece stays within L·h of x(t_m).
        let lh = self.speed * h;
        let far = |(px, py): (f64, f64)| (x - px) * (x - px) + (y - py) * (y - py) > lh * lh;
        let (range, sh, ch) = (s.range, s.sin_half, s.cos_half);
        // (c) The edge lines l± = n±·x, n± = (−sin α, ±cos α) pointing out of the wedge.
        let (up, down) = (beyond(-sh, ch, 0.0), beyond(-sh, -ch, 0.0));
        let misses = if ch >= 0.0 {
            // S = D ∩ H₊ ∩ H₋ is convex; h_S(n) = R if n is within α of +x, else max(0, R·(n_x cos α + |n_y| sin α)).
            let support =
                |nx: f64, ny: f64| if nx >= ch { range } else { (range * (nx * ch + ny.abs() * sh)).max(0.0) };
            up || down || tangent(&support) || far(nearest_in_convex_sector(x, y, range, sh, ch))
        } else {
            // S = C₊ ∪ C₋ with the half discs C± = D ∩ H±: the piece must miss both.
            // h_{C±}(n) = R if n·n± ≤ 0, else R·|n·e±| (e± = (cos α, ±sin α)).
            let plus =
                |nx: f64, ny: f64| if -sh * nx + ch * ny <= 0.0 { range } else { range * (nx * ch + ny * sh).abs() };
            let minus =
                |nx: f64, ny: f64| if -sh * nx - ch * ny <= 0.0 { range } else { range * (nx * ch - ny * sh).abs() };
            (up || tangent(&plus) || far(nearest_in_half_disc(x, y, range, ch, sh)))
                && (down || tangent(&minus) || far(nearest_in_half_disc(x, y, range, -ch, sh)))
        };
        if misses {
            return Verdict::Misses;
        }
        Verdict::Split
    }
}

/// The nearest point to `(x, y)` of the convex sector (`cos α = ch ≥ 0`) of
/// range `range` and half-angle with sine `sh` (the point itself inside).
#[inline]
fn nearest_in_convex_sector(x: f64, y: f64, range: f64, sh: f64, ch: f64) -> (f64, f64) {
    let n2 = x * x + y * y;
    if x >= 0.0 && x * x >= n2 * ch * ch {
        // In the wedge: radially onto the disc.
        if n2 <= range * range {
            return (x, y);
        }
        let f = range / n2.sqrt();
        return (f * x, f * y);
    }
    // Outside the wedge: onto the nearer straight edge segment [0, R·(cos α, ±sin α)].
    let onto = |ey: f64| {
        let t = (x * ch + y * ey).clamp(0.0, range);
        (t * ch, t * ey)
    };
    let (a, b) = (onto(sh), onto(-sh));
    let da = (x - a.0).powi(2) + (y - a.1).powi(2);
    let db = (x - b.0).powi(2) + (y - b.1).powi(2);
    if da <= db { a } else { b }
}

/// The nearest point to `(x, y)` of the half disc `{|p| ≤ R} ∩ {n·p ≤ 0}`
/// cut by the line through the origin along `e = (ex, ey)` (unit), with
/// `n = (−e_y, e_x)` (the point itself inside).
#[inline]
fn nearest_in_half_disc(x: f64, y: f64, range: f64, ex: f64, ey: f64) -> (f64, f64) {
    if -ey * x + ex * y > 0.0 {
        // Beyond the cut: onto the diameter [−R·e, R·e].
        let t = (x * ex + y * ey).clamp(-range, range);
        return (t * ex, t * ey);
    }
    let n2 = x * x + y * y;
    if n2 <= range * range {
        return (x, y);
    }
    let f = range / n2.sqrt();
    (f * x, f * y)
}

/// Euclidean distance from `(x, y)` to the closed sector of range `range`
/// and half-angle with sine `sh`, cosine `ch` (0 inside).
#[inline]
fn distance_to_sector(x: f64, y: f64, range: f64, sh: f64, ch: f64) -> f64 {
    let n2 = x * x + y * y;
    let in_wedge = if ch >= 0.0 { x >= 0.0 && x * x >= n2 * ch * ch } else { x >= 0.0 || x * x <= n2 * ch * ch };
    if in_wedge {
        return if n2 <= range * range { 0.0 } else { n2.sqrt() - range };
    }
    // Outside the wedge the nearest point of the sector is on a straight edge.
    let edge = |ey: f64| {
        let t = (x * ch + y * ey).clamp(0.0, range);
        let (dx, dy) = (x - t * ch, y - t * ey);
        dx * dx + dy * dy
    };
    edge(sh).min(edge(-sh)).sqrt()
}

/// The linearised Gaussian of a feature's position relative to the sensor,
/// `ρ ~ N(Rᵀ(θ)(f̄ − t̄), J·Σ·Jᵀ)` with `J = [∂ρ/∂x_r  ∂ρ/∂f]`, from the
/// joint marginal of robot and feature: `mean = (x, y, θ, f_x, f_y)` and its
/// 5×5 covariance `cov` (docs/MODEL.md: the density `p_h(f)` relative to the
/// sensor, robot uncertainty included).
pub fn relative_gaussian(mean: &nalgebra::SVector<f64, 5>, cov: &nalgebra::SMatrix<f64, 5, 5>) -> Gaussian2 {
    // With u = f − p: δρ = Rᵀ·δu + b·δθ, b = ∂ρ/∂θ = (ρ_y, −ρ_x). So
    // JΣJᵀ = Rᵀ·C_u·R + v·bᵀ + b·vᵀ + P_θθ·b·bᵀ with C_u = P_ff − P_fp − P_pf + P_pp
    // and v = Rᵀ·Cov(u, θ): the same product as J·Σ·Jᵀ in a third of the flops.
    let pose = Pose2::new(mean[0], mean[1], mean[2]);
    let f = Vec2::new(mean[3], mean[4]);
    let rho = relative_position(&pose, &f);
    let (s, c) = pose.theta.sin_cos();
    let at = |i: usize, j: usize| 0.5 * (cov[(i, j)] + cov[(j, i)]);
    // C_u entries.
    let uxx = at(3, 3) - 2.0 * at(3, 0) + at(0, 0);
    let uyy = at(4, 4) - 2.0 * at(4, 1) + at(1, 1);
    let uxy = at(3, 4) - at(3, 1) - at(0, 4) + at(0, 1);
    // Cov(u, θ).
    let (wx, wy) = (at(3, 2) - at(0, 2), at(4, 2) - at(1, 2));
    let ptt = at(2, 2);
    // Rᵀ C_u R with Rᵀ = [[c, s], [−s, c]].
    let a11 = c * c * uxx + 2.0 * c * s * uxy + s * s * uyy;
    let a22 = s * s * uxx - 2.0 * c * s * uxy + c * c * uyy;
    let a12 = (c * c - s * s) * uxy + c * s * (uyy - uxx);
    let (vx, vy) = (c * wx + s * wy, -s * wx + c * wy);
    let (bx, by) = (rho[1], -rho[0]);
    let sxx = a11 + 2.0 * vx * bx + ptt * bx * bx;
    let syy = a22 + 2.0 * vy * by + ptt * by * by;
    let sxy = a12 + vx * by + bx * vy + ptt * bx * by;
    Gaussian2::new_unchecked(rho, Mat2::new(sxx, sxy, sxy, syy))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_4, PI};

    #[test]
    fn midpoint_table_is_sin_cos_of_the_midpoints() {
        for (i, &(s, c)) in MIDPOINTS.iter().enumerate() {
            let t = (2 * i + 1) as f64 * PI / INITIAL as f64;
            assert!((s - t.sin()).abs() < 1e-15 && (c - t.cos()).abs() < 1e-15, "entry {i}");
        }
    }

    #[test]
    fn distance_to_sector_of_simple_points() {
        let (r, a) = (10.0, FRAC_PI_4);
        let (sh, ch) = f64::sin_cos(a);
        assert_eq!(distance_to_sector(5.0, 0.0, r, sh, ch), 0.0);
        assert!((distance_to_sector(13.0, 0.0, r, sh, ch) - 3.0).abs() < 1e-12);
        assert!((distance_to_sector(-4.0, 0.0, r, sh, ch) - 4.0).abs() < 1e-12);
        // (0, 4) is 4·sin(π/4) from the upper edge.
        assert!((distance_to_sector(0.0, 4.0, r, sh, ch) - 4.0 * sh).abs() < 1e-12);
        // Wider than a half-plane: behind the apex the nearest points are on the edges.
        let (sh, ch) = f64::sin_cos(2.0);
        assert!((distance_to_sector(-3.0, 0.0, r, sh, ch) - 3.0 * (PI - 2.0).sin()).abs() < 1e-12);
        assert_eq!(distance_to_sector(-2.0, 6.0, r, sh, ch), 0.0);
    }

    /// The nearest points against a brute force over a fine polar grid of
    /// the convex sector (α = π/4) and of the half discs of a wide one (α = 2).
    #[test]
    fn nearest_points_match_a_brute_force() {
        let r = 10.0;
        let grid = |a_lo: f64, a_hi: f64| {
            (0..=400).flat_map(move |i| {
                (0..=400).map(move |j| {
                    let (rr, b) = (r * f64::from(i) / 400.0, a_lo + (a_hi - a_lo) * f64::from(j) / 400.0);
                    (rr * b.cos(), rr * b.sin())
                })
            })
        };
        let brute = |x: f64, y: f64, a_lo: f64, a_hi: f64| {
            grid(a_lo, a_hi).map(|(px, py)| (x - px).hypot(y - py)).fold(f64::INFINITY, f64::min)
        };
        let points = [(13.0, 2.0), (-4.0, 1.0), (0.0, 4.0), (8.0, 9.0), (3.0, -12.0), (-2.0, -0.5), (20.0, 20.0)];
        // The grid's resolution: points within ½·√((R/400)² + (R·Δb)²) of every sector point.
        let slack = |span: f64| 0.5 * ((r / 400.0).powi(2) + (r * span / 400.0).powi(2)).sqrt() + 1e-12;
        let a = FRAC_PI_4;
        let (sh, ch) = a.sin_cos();
        for (x, y) in points {
            let (px, py) = nearest_in_convex_sector(x, y, r, sh, ch);
            let d = (x - px).hypot(y - py);
            let b = brute(x, y, -a, a);
            assert!(d <= b + 1e-12 && d >= b - slack(2.0 * a), "({x}, {y}): {d} vs {b}");
            assert!((d - distance_to_sector(x, y, r, sh, ch)).abs() < 1e-12);
        }
        // α = 2: C₊ covers bearings [α − π, α], C₋ covers [−α, π − α].
        let a = 2.0;
        let (sh, ch) = f64::sin_cos(a);
        for (x, y) in points {
            for (ex, ey, lo, hi) in [(ch, sh, a - PI, a), (-ch, sh, -a, PI - a)] {
                let (px, py) = nearest_in_half_disc(x, y, r, ex, ey);
                let d = (x - px).hypot(y - py);
                let b = brute(x, y, lo, hi);
                assert!(d <= b + 1e-12 && d >= b - slack(PI), "({x}, {y}) in [{lo}, {hi}]: {d} vs {b}");
            }
        }
    }
}
