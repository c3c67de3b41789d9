//! What one step observes: the measurements with their sensor mounts, and
//! the footprint they were taken over.

use crate::ParticleError;
use naps_geometry::{Footprint, Pose2, RangeBearing};

/// The detections of one step and the area sensed.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleScan {
    /// Each detection and the pose, in the robot's end-of-step frame, of the
    /// sensor that took it (identity: the sensor at the robot; a sweep of a
    /// swept footprint: `Footprint::mount` of that sweep).
    pub measurements: Vec<(RangeBearing, Pose2)>,
    /// The area sensed, in the robot's end-of-step frame (the negative
    /// information is integrated over it).
    pub footprint: Footprint,
}

impl ParticleScan {
    /// Measurements all taken by a sensor at the robot.
    pub fn at_robot(measurements: &[RangeBearing], footprint: Footprint) -> Self {
        ParticleScan { measurements: measurements.iter().map(|z| (*z, Pose2::identity())).collect(), footprint }
    }

    /// Measurements taken over a swept footprint: measurement `j` by sweep
    /// `sweeps[j]`, mounted at `footprint.mount(sweeps[j])`; empty `sweeps`:
    /// the last sweep for all (as `naps_baselines::Measurement::from_footprint`).
    ///
    /// # Errors
    /// [`ParticleError::Shape`] when `sweeps` is neither empty nor one per
    /// measurement; [`ParticleError::Invalid`] for a sweep index beyond the
    /// footprint's.
    pub fn from_sweeps(
        measurements: &[RangeBearing],
        footprint: Footprint,
        sweeps: &[usize],
    ) -> Result<Self, ParticleError> {
        if !(sweeps.is_empty() || sweeps.len() == measurements.len()) {
            return Err(ParticleError::Shape {
                what: "sweep indices (none or one per measurement)",
                got: sweeps.len(),
                expected: measurements.len(),
            });
        }
        let n_sweeps = footprint.apexes().len();
        if let Some(&s) = sweeps.iter().find(|&&s| s >= n_sweeps) {
            return Err(ParticleError::Invalid {
                what: "sweep index",
                value: s as f64,
                rule: "must index a sweep of the footprint",
            });
        }
        let measurements = measurements
            .iter()
            .enumerate()
            .map(|(j, z)| (*z, footprint.mount(sweeps.get(j).copied().unwrap_or(n_sweeps - 1))))
            .collect();
        Ok(ParticleScan { measurements, footprint })
    }

    /// The number of measurements.
    #[inline]
    pub fn len(&self) -> usize {
        self.measurements.len()
    }

    /// True when nothing was detected.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.measurements.is_empty()
    }

    pub(crate) fn validate(&self) -> Result<(), ParticleError> {
        for (z, mount) in &self.measurements {
            for (what, v) in [
                ("measurement range", z.range),
                ("measurement bearing", z.bearing),
                ("sensor mount x", mount.x),
                ("sensor mount y", mount.y),
                ("sensor mount θ", mount.theta),
            ] {
                if !v.is_finite() {
                    return Err(ParticleError::NonFinite { what, value: v });
                }
            }
            if z.range < 0.0 {
                return Err(ParticleError::Invalid {
                    what: "measurement range", value: z.range, rule: "must be ≥ 0"
                });
            }
        }
        Ok(())
    }
}
