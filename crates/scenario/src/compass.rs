//! The eight compass points, and the rotation of a mission's plan about the
//! field's centre (`mission.ingress`, `mission.approach`; docs/MODEL.md,
//! "the Table 4.2 scenario").
//!
//! The thesis' sea trial (§4.4) varied "the initial ingress heading to the
//! field … around all eight cardinal and sub-cardinal compass points" and
//! assigned "the designated target and approach direction … randomly just
//! before run-time". Here a direction is one of the eight multiples of 45°
//! ([`Compass8`]), drawn once per mission from its own random stream, and
//! an ingress is the whole plan — nominal start, initial covariance, survey
//! — turned by such a multiple about the centre of the field
//! ([`PlanRotation`]). The field, its a-priori map and `σ_E`/`σ_N` stay
//! axis-aligned.
//!
//! | quantity | definition |
//! |---|---|
//! | direction `k` | angle `k·45°` counter-clockwise from East, `k ∈ 0..8` ([`Compass8::angle`]) |
//! | `(cos, sin)` of `k·45°` | exact `0`, `±1` on the axes, `±1/√2` on the diagonals ([`Compass8::cos_sin`]) |
//! | rotated point | `c + R_k·(p − c)`, `c` the field's centre; `k = 0` returns `p` itself ([`PlanRotation::point`]) |
//! | rotated pose | the position as a point, heading `wrap(θ + k·45°)` ([`PlanRotation::pose`]) |
//! | rotated covariance | `T·P·Tᵀ`, `T = diag(R_k, 1)` ([`PlanRotation::covariance`]) |

use crate::rng::uniform_index;
use naps_geometry::{Mat3, Pose2, Vec2, wrap_angle};
use rand::Rng;
use std::f64::consts::{FRAC_1_SQRT_2, FRAC_PI_4};

/// `(cos, sin)` of `k·45°`, exact where the values are 0 or ±1.
const COS_SIN: [(f64, f64); 8] = [
    (1.0, 0.0),
    (FRAC_1_SQRT_2, FRAC_1_SQRT_2),
    (0.0, 1.0),
    (-FRAC_1_SQRT_2, FRAC_1_SQRT_2),
    (-1.0, 0.0),
    (-FRAC_1_SQRT_2, -FRAC_1_SQRT_2),
    (0.0, -1.0),
    (FRAC_1_SQRT_2, -FRAC_1_SQRT_2),
];

/// The compass names of the directions `k = 0 … 7` (`k·45°` from East).
const NAMES: [&str; 8] = ["E", "NE", "N", "NW", "W", "SW", "S", "SE"];

/// One of the eight cardinal and sub-cardinal compass points: the direction
/// at `k·45°` counter-clockwise from East, `k ∈ 0..8`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct Compass8(u8);

impl Compass8 {
    /// East, `k = 0` (the angle 0: as a rotation, none).
    pub const EAST: Compass8 = Compass8(0);
    /// North, `k = 2`.
    pub const NORTH: Compass8 = Compass8(2);
    /// Every direction, `k = 0 … 7`.
    pub const ALL: [Compass8; 8] =
        [Compass8(0), Compass8(1), Compass8(2), Compass8(3), Compass8(4), Compass8(5), Compass8(6), Compass8(7)];

    /// The direction `k·45°` from East; `None` for `k ≥ 8`.
    pub const fn new(k: usize) -> Option<Compass8> {
        if k < 8 { Some(Compass8(k as u8)) } else { None }
    }

    /// One direction drawn uniformly: one [`uniform_index`] over `0..8` from `rng`.
    pub fn draw(rng: &mut impl Rng) -> Compass8 {
        Compass8(uniform_index(rng, 8) as u8)
    }

    /// `k`.
    pub const fn index(self) -> usize {
        self.0 as usize
    }

    /// The compass name: `E`, `NE`, `N`, `NW`, `W`, `SW`, `S`, `SE`.
    pub const fn name(self) -> &'static str {
        NAMES[self.0 as usize % 8]
    }

    /// The angle `k·π/4` counter-clockwise from East, radians.
    pub fn angle(self) -> f64 {
        f64::from(self.0) * FRAC_PI_4
    }

    /// `(cos, sin)` of the angle: exact 0 and ±1 on the axes, `±1/√2` on the diagonals.
    pub const fn cos_sin(self) -> (f64, f64) {
        COS_SIN[self.0 as usize % 8]
    }

    /// The unit vector of the direction.
    pub fn unit(self) -> Vec2 {
        let (c, s) = self.cos_sin();
        Vec2::new(c, s)
    }

    /// The direction turned further by `other`'s angle (`k` added modulo 8).
    pub const fn turned_by(self, other: Compass8) -> Compass8 {
        Compass8((self.0 + other.0) % 8)
    }
}

/// A turn of the whole plan by `k·45°` about the centre of the field, the
/// ingress of one mission. The turn by `k = 0` ([`Compass8::EAST`]) is the
/// identity, exactly: it returns its inputs unchanged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanRotation {
    /// The turn, as the direction `k·45°` it takes East to.
    pub turn: Compass8,
    /// The centre of the field, `((cols − 1)·d/2, (rows − 1)·d/2)`.
    pub centre: Vec2,
}

impl PlanRotation {
    /// The turn by `turn` about `centre`.
    pub const fn new(turn: Compass8, centre: Vec2) -> PlanRotation {
        PlanRotation { turn, centre }
    }

    /// Whether this is the identity (`k = 0`).
    pub fn is_identity(&self) -> bool {
        self.turn == Compass8::EAST
    }

    /// `R_k·v`: a vector turned (no centre).
    pub fn vector(&self, v: Vec2) -> Vec2 {
        if self.is_identity() {
            return v;
        }
        let (c, s) = self.turn.cos_sin();
        Vec2::new(c * v[0] - s * v[1], s * v[0] + c * v[1])
    }

    /// `c + R_k·(p − c)`; `p` itself for `k = 0`.
    pub fn point(&self, p: Vec2) -> Vec2 {
        if self.is_identity() {
            return p;
        }
        self.centre + self.vector(p - self.centre)
    }

    /// The pose's position as a [`PlanRotation::point`], its heading turned by `k·45°` and wrapped.
    pub fn pose(&self, pose: Pose2) -> Pose2 {
        if self.is_identity() {
            return pose;
        }
        let p = self.point(pose.position());
        Pose2::new(p[0], p[1], wrap_angle(pose.theta + self.turn.angle()))
    }

    /// The covariance of a pose `(x, y, θ)` after the turn, `T·P·Tᵀ` with `T = diag(R_k, 1)`.
    pub fn covariance(&self, p: &Mat3) -> Mat3 {
        if self.is_identity() {
            return *p;
        }
        let (c, s) = self.turn.cos_sin();
        let t = Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let m = t * p * t.transpose();
        // Exactly symmetric, as every covariance the filters are given.
        (m + m.transpose()) * 0.5
    }
}
