//! The area sensed during one measurement: one sector, or the union of the
//! sectors of `k` sweeps along a step (docs/MODEL.md, "swept footprint").
//!
//! The thesis integrates the negative information over "the whole area
//! sensed during measurement z_t", a measurement being "a series of sensor
//! sweeps". A [`Footprint`] is that area in the frame of the robot at the
//! end of the step: the sector of each sweep, translated to the sweep's
//! apex. For a step "turn φ, then advance δ" every sweep looks along the new
//! heading, so sweep `i` of `k` sits `(1 − i/k)·δ` behind the end pose on the
//! robot's x-axis ([`Footprint::along_step`]); the last sweep is the end pose
//! itself, and `k = 1` is the single end-of-step sector.
//!
//! A point is in the footprint when it is in any sweep's sector; the sweep
//! that *measures* it is the last one that contains it
//! ([`Footprint::sweep_containing`]) — the latest look, the one closest to the
//! pose the estimator holds.

use crate::sensor::Sector;
use crate::{Gaussian2, GeometryError, Pose2, Vec2};

/// Most sweeps one measurement may hold (a fixed array: a footprint is
/// `Copy` and costs no allocation on the hot path).
pub const MAX_SWEEPS: usize = 16;

/// The sensed area of one measurement in the robot's end-of-step frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Footprint {
    sector: Sector,
    apexes: [Vec2; MAX_SWEEPS],
    len: usize,
}

impl From<Sector> for Footprint {
    #[inline]
    fn from(sector: Sector) -> Self {
        Footprint::single(sector)
    }
}

impl Footprint {
    /// The single sector at the robot.
    #[inline]
    pub fn single(sector: Sector) -> Self {
        Footprint { sector, apexes: [Vec2::zeros(); MAX_SWEEPS], len: 1 }
    }

    /// Sweeps of `sector` at the given apexes (robot frame, same heading as
    /// the robot), in the order they were taken.
    ///
    /// # Errors
    /// [`GeometryError::OutOfRange`] for no apex, more than [`MAX_SWEEPS`],
    /// or a non-finite apex.
    pub fn swept(sector: Sector, apexes: &[Vec2]) -> Result<Self, GeometryError> {
        if apexes.is_empty() || apexes.len() > MAX_SWEEPS {
            return Err(GeometryError::OutOfRange {
                what: "number of sweeps of a footprint",
                value: apexes.len() as f64,
                rule: "must be within 1..=16",
            });
        }
        if let Some(a) = apexes.iter().find(|a| !(a[0].is_finite() && a[1].is_finite())) {
            return Err(GeometryError::OutOfRange {
                what: "sweep apex of a footprint",
                value: if a[0].is_finite() { a[1] } else { a[0] },
                rule: "must be finite",
            });
        }
        let mut out = Footprint::single(sector);
        out.apexes[..apexes.len()].copy_from_slice(apexes);
        out.len = apexes.len();
        Ok(out)
    }

    /// `sweeps` sweeps evenly spaced along an advance of `advance` metres:
    /// sweep `i` (1-based) at `(−(1 − i/k)·advance, 0)`. `sweeps` is clamped
    /// to `1..=MAX_SWEEPS`; a non-finite or negative advance counts as 0.
    pub fn along_step(sector: Sector, advance: f64, sweeps: usize) -> Self {
        let k = sweeps.clamp(1, MAX_SWEEPS);
        let advance = if advance.is_finite() && advance > 0.0 { advance } else { 0.0 };
        let mut out = Footprint::single(sector);
        out.len = k;
        for i in 1..=k {
            let behind = if i == k { 0.0 } else { (1.0 - i as f64 / k as f64) * advance };
            out.apexes[i - 1] = Vec2::new(-behind, 0.0);
        }
        out
    }

    /// The sector of every sweep.
    #[inline]
    pub fn sector(&self) -> &Sector {
        &self.sector
    }

    /// The apexes of the sweeps, in the order taken (the last is the latest).
    #[inline]
    pub fn apexes(&self) -> &[Vec2] {
        &self.apexes[..self.len]
    }

    /// The sensor mount of sweep `i`: a translation to its apex.
    #[inline]
    pub fn mount(&self, i: usize) -> Pose2 {
        let a = self.apexes[i.min(self.len - 1)];
        Pose2::new(a[0], a[1], 0.0)
    }

    /// The single sector at the robot, when that is all this footprint is.
    #[inline]
    pub fn as_single(&self) -> Option<&Sector> {
        (self.len == 1 && self.apexes[0] == Vec2::zeros()).then_some(&self.sector)
    }

    /// Whether a point in the robot frame lies in any sweep's sector.
    #[inline]
    pub fn contains_local(&self, p: &Vec2) -> bool {
        self.apexes().iter().any(|a| self.sector.contains_local(&(p - a)))
    }

    /// Whether the world point `p` lies in the footprint of a robot at `pose`.
    #[inline]
    pub fn contains(&self, pose: &Pose2, p: &Vec2) -> bool {
        self.contains_local(&pose.to_local(p))
    }

    /// The last sweep whose sector contains the robot-frame point `p`.
    #[inline]
    pub fn sweep_containing(&self, p: &Vec2) -> Option<usize> {
        self.apexes().iter().rposition(|a| self.sector.contains_local(&(p - a)))
    }

    /// Euclidean distance from a robot-frame point to the footprint (0 inside).
    #[inline]
    pub fn distance_to(&self, p: &Vec2) -> f64 {
        self.apexes().iter().map(|a| self.sector.distance_to(&(p - a))).fold(f64::INFINITY, f64::min)
    }

    /// Whether the `k`-ellipse of `g` (robot frame) meets any sweep's sector.
    pub fn ellipse_meets(&self, g: &Gaussian2, k: f64) -> bool {
        self.apexes().iter().any(|a| self.sector.ellipse_meets(&Gaussian2::new_unchecked(g.mean - a, g.cov), k))
    }
}
