//! `naps mrclam`: the UTIAS MRCLAM datasets (real data) — calibrate the camera.
use super::Failure;
use super::common::write_atomic;
use naps_mrclam::{CalibrateOptions, Dataset, MrclamError, SensorProfile, calibrate};
use std::path::PathBuf;

/// The help text after the subcommands of `naps mrclam`.
const AFTER_HELP: &str = "\
The UTIAS Multi-Robot Cooperative Localization and Mapping datasets (Leung, Halpern,
Barfoot, Liu, IJRR 30(8) 2011): any of the nine dataset directories, as distributed
(Barcodes.dat, Landmark_Groundtruth.dat, Robot{i}_{Groundtruth,Odometry,Measurement}.dat).
docs/REALDATA.md describes the reader's behaviours and the calibrated numbers.

`calibrate` measures the camera against the Vicon ground truth: the field of view, per-robot
blind bearings, P_D by range and bearing on the camera clock (unlogged empty frames put
back), range and bearing noise by range, and P(detect | detected before) vs
P(detect | missed before). It writes the profile as commented TOML (to --out, else to
stdout).

A malformed file is reported with its name, line number, field and text (exit 2).

Example:
  naps mrclam calibrate --data fixtures/mrclam/dataset6-excerpt --robots 1,2 --out out/excerpt-profile.toml";

/// Arguments of `naps mrclam` (help text in [`AFTER_HELP`]).
#[derive(Debug, clap::Args)]
#[command(after_help = AFTER_HELP)]
pub(crate) struct Args {
    #[command(subcommand)]
    command: Sub,
}

#[derive(Debug, clap::Subcommand)]
enum Sub {
    /// Calibrate the camera of a dataset against its ground truth; write the sensor profile (TOML).
    Calibrate(CalibrateArgs),
}

#[derive(Debug, clap::Args)]
struct CalibrateArgs {
    /// The dataset directory (e.g. MRCLAM_Dataset6, or fixtures/mrclam/dataset6-excerpt).
    #[arg(long, value_name = "DIR")]
    data: PathBuf,

    /// The robots to calibrate on, comma-separated subject numbers (default: every robot
    /// whose files are in DIR).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    robots: Option<Vec<u32>>,

    /// Write the profile to FILE (atomically) and print a summary; without it the profile
    /// goes to stdout.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

fn failure(e: MrclamError) -> Failure {
    match e {
        MrclamError::Io { .. } => Failure::runtime(e),
        _ => Failure::config(e),
    }
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    let Sub::Calibrate(a) = args.command;
    let data = Dataset::from_dir(&a.data).map_err(failure)?;
    let options = CalibrateOptions { robots: a.robots, ..CalibrateOptions::default() };
    let profile = calibrate(&data, &options).map_err(failure)?;
    let text = profile.to_toml();
    match &a.out {
        None => print!("{text}"),
        Some(out) => {
            write_atomic(out, text.as_bytes())?;
            print!("{}", summary(&profile));
            println!("profile:  {}", out.display());
        }
    }
    Ok(())
}

fn summary(p: &SensorProfile) -> String {
    let f = &p.field_of_view;
    let mut s = format!(
        "dataset:  {} (robots {})\nfov:      bearing [{:.3}, {:.3}] rad, range [{:.2}, {:.2}] m ({} detections)\n",
        p.dataset,
        p.robots.iter().map(u32::to_string).collect::<Vec<_>>().join(","),
        f.bearing_min,
        f.bearing_max,
        f.range_min,
        f.range_max,
        f.n
    );
    for r in &p.robot {
        s.push_str(&format!(
            "robot {}:  period {:.4} s, P_D in view {:.3} (n {}), blind {:?}, range sigma {:.3} m, bearing sigma {:.4} rad\n",
            r.id,
            r.period,
            r.in_view.p(),
            r.in_view.n,
            r.blind,
            r.noise.range_sigma,
            r.noise.bearing_sigma
        ));
    }
    s.push_str(&format!(
        "burst:    P(d | d before) {:.3}, P(d | missed before) {:.3}\n",
        p.burst.after_detect.p(),
        p.burst.after_miss.p()
    ));
    s
}
