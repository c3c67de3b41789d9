//! The baselines on a `SlamState`: predictions of a (possibly swept) scan,
//! association, and the single-hypothesis filter step.

use crate::innovations::check_pairings;
use crate::{BaselineError, Compatibility, Innovations, JcbbConfig, SearchStats, TieBreak, jcbb, nearest_neighbour};
use naps_ekf::{EkfError, JointInnovation, Pairing, PredictedMeasurement, SlamState};
pub use naps_geometry::MeasurementNoise;
use naps_geometry::{Footprint, Mat3, Pose2, RangeBearing};

fn check_finite(what: &'static str, values: &[f64]) -> Result<(), BaselineError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(BaselineError::NonFinite { what, value }),
        None => Ok(()),
    }
}

/// One detection: the measurement and the pose, in the robot frame, of the
/// sensor that took it (identity: the sensor at the robot; a sweep of a
/// swept footprint: that sweep's apex, `Footprint::mount`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// The range and bearing, from the sensor.
    pub z: RangeBearing,
    /// The sensor's mount in the robot frame.
    pub mount: Pose2,
}

impl Measurement {
    /// A measurement taken by a sensor mounted at `mount`.
    #[inline]
    pub const fn new(z: RangeBearing, mount: Pose2) -> Self {
        Measurement { z, mount }
    }

    /// A measurement taken by a sensor at the robot.
    #[inline]
    pub fn at_robot(z: RangeBearing) -> Self {
        Measurement { z, mount: Pose2::identity() }
    }

    /// The measurements of a scan as `naps_hypotheses::Scan` carries them:
    /// `footprint` `None` is the sensor at the robot; otherwise measurement
    /// `j` was taken by sweep `sweeps[j]` (empty `sweeps`: the last sweep for
    /// all), mounted at `footprint.mount(sweep)`.
    ///
    /// # Errors
    /// [`BaselineError::Shape`] when `sweeps` is neither empty nor one per
    /// measurement, [`BaselineError::Invalid`] for a sweep index beyond the
    /// footprint's.
    pub fn from_footprint(
        measurements: &[RangeBearing],
        footprint: Option<&Footprint>,
        sweeps: &[usize],
    ) -> Result<Vec<Measurement>, BaselineError> {
        if !(sweeps.is_empty() || sweeps.len() == measurements.len()) {
            return Err(BaselineError::Shape {
                what: "sweep indices (none or one per measurement)",
                got: sweeps.len(),
                expected: measurements.len(),
            });
        }
        let n_sweeps = footprint.map_or(1, |f| f.apexes().len());
        if let Some(&s) = sweeps.iter().find(|&&s| s >= n_sweeps) {
            return Err(BaselineError::Invalid {
                what: "sweep index",
                value: s as f64,
                rule: "must index a sweep of the footprint",
            });
        }
        Ok(measurements
            .iter()
            .enumerate()
            .map(|(j, z)| {
                let mount = match footprint {
                    None => Pose2::identity(),
                    Some(f) => f.mount(sweeps.get(j).copied().unwrap_or(n_sweeps - 1)),
                };
                Measurement { z: *z, mount }
            })
            .collect())
    }
}

/// The innovations of a scan against a `SlamState`: for each distinct sensor
/// mount, every feature's predicted measurement
/// (`SlamState::predict_measurement_mounted`, `R` at the feature's predicted
/// distance), and the joint statistic from `SlamState::joint_innovation_from`
/// — the very numbers the tree gates with.
#[derive(Debug, Clone)]
pub struct StatePrediction<'a> {
    state: &'a SlamState,
    scan: &'a [Measurement],
    /// Per measurement, its mount's index in `predicted`.
    site: Vec<usize>,
    /// Per distinct mount (first-seen order), per feature.
    predicted: Vec<Vec<Result<PredictedMeasurement, EkfError>>>,
}

impl<'a> StatePrediction<'a> {
    /// Predicts every feature of `state` for every mount of `scan`.
    ///
    /// # Errors
    /// [`BaselineError::NonFinite`] for a non-finite measurement, mount or
    /// noise; [`BaselineError::Invalid`] for an asymmetric `R`.
    pub fn new(state: &'a SlamState, scan: &'a [Measurement], noise: &MeasurementNoise) -> Result<Self, BaselineError> {
        noise.validate()?;
        let mut mounts: Vec<Pose2> = Vec::new();
        let mut site = Vec::with_capacity(scan.len());
        for m in scan {
            check_finite("measurement", &[m.z.range, m.z.bearing])?;
            check_finite("sensor mount", &[m.mount.x, m.mount.y, m.mount.theta])?;
            match mounts.iter().position(|p| *p == m.mount) {
                Some(i) => site.push(i),
                None => {
                    site.push(mounts.len());
                    mounts.push(m.mount);
                }
            }
        }
        let robot = state.robot();
        let prr = state.robot_cov();
        let predicted = mounts
            .iter()
            .map(|mount| {
                let sensor = robot.compose(mount).position();
                (0..state.n_features())
                    .map(|f| {
                        let r = match noise.range_per_metre {
                            0.0 => noise.r,
                            _ => noise.at((state.feature(f)? - sensor).norm()),
                        };
                        state.predict_measurement_mounted(f, &r, &robot, &prr, mount)
                    })
                    .collect()
            })
            .collect();
        Ok(StatePrediction { state, scan, site, predicted })
    }

    /// The state.
    #[inline]
    pub fn state(&self) -> &SlamState {
        self.state
    }

    /// The predicted measurement of feature `f` by the sensor of measurement `j`.
    ///
    /// # Errors
    /// [`BaselineError::OutOfRange`]; [`BaselineError::Ekf`] when the
    /// prediction failed (e.g. the feature at the sensor).
    pub fn predicted(&self, j: usize, f: usize) -> Result<&PredictedMeasurement, BaselineError> {
        check_pairings(&[(j, f)], self.scan.len(), self.state.n_features())?;
        self.predicted[self.site[j]][f].as_ref().map_err(|e| BaselineError::Ekf(e.clone()))
    }

    /// The joint innovation of an assignment (per measurement a feature or
    /// `None`), ready for `SlamState::update`; `None` when nothing is paired.
    ///
    /// # Errors
    /// [`BaselineError::Shape`] for an assignment of the wrong length; as
    /// [`Innovations::joint_sq`].
    pub fn joint_innovation(&self, assignment: &[Option<usize>]) -> Result<Option<JointInnovation>, BaselineError> {
        if assignment.len() != self.scan.len() {
            return Err(BaselineError::Shape {
                what: "assignment (one entry per measurement)",
                got: assignment.len(),
                expected: self.scan.len(),
            });
        }
        let pairs: Vec<(usize, usize)> = assignment.iter().enumerate().filter_map(|(j, a)| a.map(|f| (j, f))).collect();
        if pairs.is_empty() {
            return Ok(None);
        }
        self.joint_of(&pairs).map(Some)
    }

    fn joint_of(&self, pairs: &[(usize, usize)]) -> Result<JointInnovation, BaselineError> {
        check_pairings(pairs, self.scan.len(), self.state.n_features())?;
        let mut predicted = Vec::with_capacity(pairs.len());
        let mut pairings = Vec::with_capacity(pairs.len());
        for &(j, f) in pairs {
            predicted.push(*self.predicted(j, f)?);
            pairings.push(Pairing { feature: f, z: self.scan[j].z });
        }
        Ok(self.state.joint_innovation_from(predicted, &pairings)?)
    }
}

impl Innovations for StatePrediction<'_> {
    fn n_measurements(&self) -> usize {
        self.scan.len()
    }

    fn n_features(&self) -> usize {
        self.state.n_features()
    }

    fn individual_sq(&self, j: usize, f: usize) -> Result<f64, BaselineError> {
        Ok(self.predicted(j, f)?.mahalanobis_sq(&self.scan[j].z)?)
    }

    fn joint_sq(&self, pairings: &[(usize, usize)]) -> Result<f64, BaselineError> {
        if pairings.is_empty() {
            return Ok(0.0);
        }
        Ok(self.joint_of(pairings)?.mahalanobis_sq())
    }
}

/// The association strategy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Greedy nearest neighbour ([`nearest_neighbour`]).
    NearestNeighbour,
    /// Joint compatibility branch and bound ([`jcbb`]) with its tie rule.
    Jcbb(TieBreak),
}

/// A single-hypothesis filter: one association strategy, the gate
/// probability `p` and the measurement noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Baseline {
    /// NN or JCBB.
    pub method: Method,
    /// `p` of the gates `χ²₂(p)`, `χ²_{2k}(p)` (the tree's `gate_probability`).
    pub gate_probability: f64,
    /// `R`.
    pub noise: MeasurementNoise,
}

/// What the filter step does with a measurement paired with no feature.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unpaired {
    /// Augment the map with it (the tree's star: a new feature).
    NewFeature,
    /// Drop it as a false alarm (a complete map among clutter).
    Discard,
}

/// The association of one scan.
#[derive(Debug, Clone)]
pub struct Association {
    /// Per measurement, its feature or `None` (a new feature).
    pub assignment: Vec<Option<usize>>,
    /// The joint innovation of the pairings, for `SlamState::update`
    /// (`None`: nothing paired).
    pub joint: Option<JointInnovation>,
    /// The JCBB search's counters (`None` for nearest neighbour).
    pub search: Option<SearchStats>,
    /// Predictions that failed (they pair with nothing).
    pub individual_failures: usize,
}

impl Association {
    /// The number of pairings.
    #[inline]
    pub fn pairings(&self) -> usize {
        self.assignment.iter().flatten().count()
    }

    /// The joint `νᵀS_J⁻¹ν` of the pairings (0 for none).
    #[inline]
    pub fn mahalanobis_sq(&self) -> f64 {
        self.joint.as_ref().map_or(0.0, JointInnovation::mahalanobis_sq)
    }
}

/// What one filter step did.
#[derive(Debug, Clone, PartialEq)]
pub struct StepOutcome {
    /// Per measurement, the feature it was paired with, `None`: a new feature.
    pub assignment: Vec<Option<usize>>,
    /// Per measurement, its feature after the step (paired or created;
    /// `None`: unpaired and discarded under [`Unpaired::Discard`]).
    pub features: Vec<Option<usize>>,
    /// The joint `νᵀS_J⁻¹ν` of the pairings (0 for none).
    pub mahalanobis_sq: f64,
    /// The JCBB search's counters (`None` for nearest neighbour).
    pub search: Option<SearchStats>,
}

impl Baseline {
    /// Nearest neighbour with gate probability `p` and noise `noise`.
    #[inline]
    pub const fn nearest_neighbour(p: f64, noise: MeasurementNoise) -> Self {
        Baseline { method: Method::NearestNeighbour, gate_probability: p, noise }
    }

    /// JCBB (first-found ties, the reference's) with gate probability `p` and noise `noise`.
    #[inline]
    pub const fn jcbb(p: f64, noise: MeasurementNoise) -> Self {
        Baseline { method: Method::Jcbb(TieBreak::FirstFound), gate_probability: p, noise }
    }

    /// Associates `scan` with the features of `state` (which is not changed).
    ///
    /// # Errors
    /// [`BaselineError::Geometry`] for a gate probability outside (0, 1);
    /// [`BaselineError::NonFinite`] for non-finite inputs;
    /// [`BaselineError::Ekf`] when the joint innovation of the chosen
    /// pairings cannot be formed (nearest neighbour does not test it first).
    pub fn associate(&self, state: &SlamState, scan: &[Measurement]) -> Result<Association, BaselineError> {
        let prediction = StatePrediction::new(state, scan, &self.noise)?;
        let compat = Compatibility::new(prediction, self.gate_probability)?;
        let (assignment, search) = match self.method {
            Method::NearestNeighbour => (nearest_neighbour(&compat), None),
            Method::Jcbb(ties) => {
                let outcome = jcbb(&compat, &JcbbConfig { ties });
                (outcome.assignment, Some(outcome.stats))
            }
        };
        let individual_failures = compat.individual_failures();
        let joint = compat.innovations().joint_innovation(&assignment)?;
        Ok(Association { assignment, joint, search, individual_failures })
    }

    /// The single-hypothesis filter step: predict `state` with the control
    /// `control` (noise `odometry_cov`), associate `scan`, update with the
    /// pairings' joint innovation (Joseph form), then augment the map with
    /// each unpaired measurement in scan order (`SlamState::augment_mounted`,
    /// `R` at the measured range) — the order the tree materialises a child in.
    /// On an error `state` is unchanged.
    ///
    /// # Errors
    /// As [`Baseline::associate`]; [`BaselineError::Ekf`] when the
    /// prediction, update or augmentation fails.
    pub fn step(
        &self,
        state: &mut SlamState,
        control: &Pose2,
        odometry_cov: &Mat3,
        scan: &[Measurement],
    ) -> Result<StepOutcome, BaselineError> {
        self.step_with(state, control, odometry_cov, scan, Unpaired::NewFeature)
    }

    /// [`Baseline::step`] with the unpaired measurements treated as `unpaired` says.
    ///
    /// # Errors
    /// As [`Baseline::step`].
    pub fn step_with(
        &self,
        state: &mut SlamState,
        control: &Pose2,
        odometry_cov: &Mat3,
        scan: &[Measurement],
        unpaired: Unpaired,
    ) -> Result<StepOutcome, BaselineError> {
        let mut next = state.clone();
        next.predict(control, odometry_cov)?;
        let association = self.associate(&next, scan)?;
        if let Some(ji) = &association.joint {
            next.update(ji)?;
        }
        let mut features = Vec::with_capacity(scan.len());
        for (m, a) in scan.iter().zip(&association.assignment) {
            features.push(match (*a, unpaired) {
                (Some(f), _) => Some(f),
                (None, Unpaired::NewFeature) => {
                    Some(next.augment_mounted(&m.z, &self.noise.at(m.z.range), &m.mount)?)
                }
                (None, Unpaired::Discard) => None,
            });
        }
        *state = next;
        Ok(StepOutcome {
            mahalanobis_sq: association.mahalanobis_sq(),
            assignment: association.assignment,
            features,
            search: association.search,
        })
    }
}
