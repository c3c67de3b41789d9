//! One MRCLAM dataset directory, read whole: the tables, the robots found,
//! their ground truth as an interpolable trajectory.

use crate::MrclamError;
use crate::read::{
    BarcodeTable, FileReport, GroundTruthPose, Landmark, MeasurementRecord, OdometryRecord, parse_barcodes,
    parse_groundtruth, parse_landmarks, parse_measurements, parse_odometry,
};
use naps_geometry::{Pose2, wrap_angle};
use std::path::{Path, PathBuf};

/// What a barcode stands for, by `Barcodes.dat` and `Landmark_Groundtruth.dat`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Subject {
    /// A subject with a surveyed position (a tube).
    Landmark(u32),
    /// A barcoded subject that is not a landmark: another robot (subjects 1–5).
    Robot(u32),
    /// A barcode that `Barcodes.dat` does not list (a misread): kept, labelled unknown.
    Unknown {
        /// The barcode read.
        barcode: u32,
    },
}

/// A robot's ground truth, sorted by time, interpolated on demand.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    samples: Vec<GroundTruthPose>,
}

impl Trajectory {
    /// A trajectory from time-sorted samples (as the reader returns them).
    pub fn new(samples: Vec<GroundTruthPose>) -> Self {
        Self { samples }
    }

    /// The samples.
    pub fn samples(&self) -> &[GroundTruthPose] {
        &self.samples
    }

    /// The first and last sample times.
    pub fn span(&self) -> Option<(f64, f64)> {
        Some((self.samples.first()?.time, self.samples.last()?.time))
    }

    /// The pose at `t`, interpolated linearly between the two samples around
    /// it (the heading along the shorter arc, wrapped). `None` — a coverage
    /// gap, never a clamped value — when `t` is outside the samples or the two
    /// samples are more than `max_gap` seconds apart.
    pub fn pose_at(&self, t: f64, max_gap: f64) -> Option<Pose2> {
        let k = self.samples.partition_point(|s| s.time <= t);
        if k == 0 {
            return None;
        }
        let a = self.samples[k - 1];
        if a.time == t {
            return Some(a.pose);
        }
        let b = *self.samples.get(k)?;
        let gap = b.time - a.time;
        if gap > max_gap {
            return None;
        }
        let w = (t - a.time) / gap;
        let dth = wrap_angle(b.pose.theta - a.pose.theta);
        Some(Pose2::new(
            a.pose.x + w * (b.pose.x - a.pose.x),
            a.pose.y + w * (b.pose.y - a.pose.y),
            wrap_angle(a.pose.theta + w * dth),
        ))
    }

    /// The intervals between consecutive samples longer than `min_gap` seconds.
    pub fn gaps(&self, min_gap: f64) -> Vec<(f64, f64)> {
        self.samples.windows(2).filter(|w| w[1].time - w[0].time > min_gap).map(|w| (w[0].time, w[1].time)).collect()
    }
}

/// The three files of one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotLog {
    /// The robot's subject number (`Robot{id}_*.dat`).
    pub id: u32,
    /// `Robot{id}_Groundtruth.dat`.
    pub groundtruth: Trajectory,
    /// `Robot{id}_Odometry.dat`, sorted by time.
    pub odometry: Vec<OdometryRecord>,
    /// `Robot{id}_Measurement.dat`, sorted by time.
    pub measurements: Vec<MeasurementRecord>,
    /// How each of the three files was read: ground truth, odometry, measurements.
    pub reports: [FileReport; 3],
}

/// A dataset: `Barcodes.dat`, `Landmark_Groundtruth.dat` and every robot
/// whose three files are present.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// The directory's name (`dataset6`), used to name the data in outputs.
    pub name: String,
    /// `Barcodes.dat`.
    pub barcodes: BarcodeTable,
    /// `Landmark_Groundtruth.dat`, in file order.
    pub landmarks: Vec<Landmark>,
    /// The robots, by id.
    pub robots: Vec<RobotLog>,
}

fn read_text(path: &Path) -> Result<String, MrclamError> {
    std::fs::read_to_string(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            MrclamError::Missing { file: path.to_path_buf(), why: "required by the MRCLAM layout".into() }
        } else {
            MrclamError::Io { file: path.to_path_buf(), reason: e.to_string() }
        }
    })
}

/// The robot ids of the `Robot{i}_*.dat` files in `dir`, sorted.
fn robot_ids(dir: &Path) -> Result<Vec<u32>, MrclamError> {
    let entries =
        std::fs::read_dir(dir).map_err(|e| MrclamError::Io { file: dir.to_path_buf(), reason: e.to_string() })?;
    let mut ids = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix("Robot") else { continue };
        let Some((num, kind)) = rest.split_once('_') else { continue };
        if ["Groundtruth.dat", "Odometry.dat", "Measurement.dat"].contains(&kind)
            && let Ok(id) = num.parse::<u32>()
            && !ids.contains(&id)
        {
            ids.push(id);
        }
    }
    ids.sort_unstable();
    Ok(ids)
}

impl Dataset {
    /// Reads a dataset directory. Robots are discovered from the
    /// `Robot{i}_{Groundtruth,Odometry,Measurement}.dat` names; a robot with one
    /// of them must have all three ([`MrclamError::Missing`] otherwise), and at
    /// least one robot must be present.
    pub fn from_dir(dir: impl AsRef<Path>) -> Result<Self, MrclamError> {
        let dir = dir.as_ref();
        let name = dir
            .canonicalize()
            .ok()
            .as_deref()
            .unwrap_or(dir)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "mrclam".into());
        match std::fs::metadata(dir) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => {
                return Err(MrclamError::Missing {
                    file: dir.to_path_buf(),
                    why: "not a directory: a dataset is one".into(),
                });
            }
            Err(e) => {
                return Err(MrclamError::Missing {
                    file: dir.to_path_buf(),
                    why: format!("the dataset directory: {e}"),
                });
            }
        }
        // Messages name each file with its directory (`DIR/Robot1_Odometry.dat:100: …`).
        let named = |n: &str| dir.join(n).display().to_string();
        let barcodes = parse_barcodes(&read_text(&dir.join("Barcodes.dat"))?, &named("Barcodes.dat"))?;
        let landmarks =
            parse_landmarks(&read_text(&dir.join("Landmark_Groundtruth.dat"))?, &named("Landmark_Groundtruth.dat"))?;
        let ids = robot_ids(dir)?;
        if ids.is_empty() {
            return Err(MrclamError::Missing {
                file: dir.join("Robot1_Measurement.dat"),
                why: "no Robot{i}_*.dat files in the directory".into(),
            });
        }
        let mut robots = Vec::with_capacity(ids.len());
        for id in ids {
            let file = |kind: &str| -> (PathBuf, String) {
                let p = dir.join(format!("Robot{id}_{kind}.dat"));
                let n = p.display().to_string();
                (p, n)
            };
            let (p, n) = file("Groundtruth");
            let (gt, r_gt) = parse_groundtruth(&read_text(&p)?, &n)?;
            let (p, n) = file("Odometry");
            let (odometry, r_od) = parse_odometry(&read_text(&p)?, &n)?;
            let (p, n) = file("Measurement");
            let (measurements, r_me) = parse_measurements(&read_text(&p)?, &n)?;
            robots.push(RobotLog {
                id,
                groundtruth: Trajectory::new(gt),
                odometry,
                measurements,
                reports: [r_gt, r_od, r_me],
            });
        }
        Ok(Self { name, barcodes, landmarks, robots })
    }

    /// The robot with subject number `id`.
    pub fn robot(&self, id: u32) -> Option<&RobotLog> {
        self.robots.iter().find(|r| r.id == id)
    }

    /// The landmark with subject number `subject`.
    pub fn landmark(&self, subject: u32) -> Option<&Landmark> {
        self.landmarks.iter().find(|l| l.subject == subject)
    }

    /// What `barcode` stands for: a landmark if its subject is surveyed, a
    /// robot if its subject is listed but not surveyed, unknown otherwise.
    pub fn subject_of(&self, barcode: u32) -> Subject {
        match self.barcodes.subject_of(barcode) {
            Some(s) if self.landmark(s).is_some() => Subject::Landmark(s),
            Some(s) => Subject::Robot(s),
            None => Subject::Unknown { barcode },
        }
    }
}
