//! `naps ni`: the negative-information math of one feature, by hand.

use super::Failure;
use super::common::num;
use naps_experiment::tree_config;
use naps_geometry::{Gaussian2, Mat2, Pose2, Sector, Vec2, chi2_quantile};
use naps_negative_info::grid::{MAX_CELLS, ScanGrid, ln_not_confirmed_probability};
use naps_negative_info::{FootprintProbability, ln_miss};
use naps_scenario::Config;
use serde::Serialize;

/// Arguments of `naps ni`.
#[derive(Debug, clap::Args)]
#[command(after_help = "\
The Gaussian is the feature's position relative to the sensor: the sensor sits at the origin
looking along +x, and the footprint is the sector of radius --range and half-angle --half-angle
around +x. Prints P_f = ∫_sector N(μ, Σ) dA and the feature's NI term ln(1 − v·P_f).

Every option left out takes the embedded baseline's value (`naps config --print`): the footprint
`sensor.range` and `sensor.half_angle_deg`, v = `negative_info.prior_visibility`, and the
methods exactly as the tree builds them (`mc_points`, `mc_seed`, `exact_tolerance`,
`grid_confirm_detections`); an option overrides its key and is checked by the key's rule.

For `grid`, the footprint is recorded once on a 1 m grid and the Gaussian-weighted scan count ŝ
of the feature is used: the term is ln P(not confirmed) = ln Σ_{k<n_d} C(ŝ,k) v^k (1−v)^(ŝ−k).

Examples:
  naps ni --mean 12,2 --cov 1.2,0.3,0.8                     # the baseline's sonar and methods
  naps ni --mean 19.5,3 --cov 1,0,1 --range 20 --method monte_carlo --json
  naps ni --mean 12,2 --cov 1.2,0.3,0.8 --half-angle 5      # a narrower sonar")]
#[command(allow_negative_numbers = true)]
pub(crate) struct Args {
    /// Mean of the relative position, metres: X,Y (X forward, Y left), one
    /// comma-separated value (`--mean 12,2`, `--mean -3,0.5`).
    #[arg(long, value_name = "X,Y", value_parser = numbers::<2>, allow_hyphen_values = true, required = true)]
    mean: [f64; 2],
    /// Covariance, square metres: SXX,SXY,SYY, one comma-separated value (`--cov 1.2,0.3,0.8`).
    #[arg(long, value_name = "SXX,SXY,SYY", value_parser = numbers::<3>, allow_hyphen_values = true, required = true)]
    cov: [f64; 3],
    /// Footprint radius, metres [default: the baseline's `sensor.range`].
    #[arg(long, value_name = "METRES")]
    range: Option<f64>,
    /// Footprint half-angle, degrees [default: the baseline's `sensor.half_angle_deg`].
    #[arg(long, value_name = "DEGREES")]
    half_angle: Option<f64>,
    /// Method: exact, monte_carlo, grid, or all.
    #[arg(long, default_value = "all", value_parser = ["exact", "monte_carlo", "grid", "all"])]
    method: String,
    /// Visibility v [default: the baseline's `negative_info.prior_visibility`, v_ap].
    #[arg(long)]
    visibility: Option<f64>,
    /// Monte Carlo points [default: the baseline's `negative_info.mc_points`].
    #[arg(long)]
    points: Option<usize>,
    /// Monte Carlo point-set seed [default: the baseline's `negative_info.mc_seed`].
    #[arg(long)]
    mc_seed: Option<u64>,
    /// Quadrature tolerance of the exact method [default: the baseline's `negative_info.exact_tolerance`].
    #[arg(long)]
    tolerance: Option<f64>,
    /// Detections needed to confirm a feature (grid) [default: the baseline's `negative_info.grid_confirm_detections`].
    #[arg(long)]
    confirm: Option<u32>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
    /// Words after the options (`--mean 12 2`): refused with a message that
    /// names them, rather than clap's bare "unexpected argument".
    #[arg(hide = true, allow_hyphen_values = true)]
    stray: Vec<String>,
}

/// Parses one value of `N` comma-separated finite numbers (`12,2`); clap
/// reports an error as `invalid value '…' for '--mean <X,Y>': …` (exit 2).
fn numbers<const N: usize>(text: &str) -> Result<[f64; N], String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let mut values = Vec::with_capacity(parts.len());
    for (k, part) in parts.iter().enumerate() {
        let value: f64 = part.parse().map_err(|_| format!("'{part}' is not a number (number {} of {N})", k + 1))?;
        if !value.is_finite() {
            return Err(format!("'{part}' must be finite (number {} of {N})", k + 1));
        }
        values.push(value);
    }
    let spaces = if values.len() == 1 { " (separate them by commas, not spaces)" } else { "" };
    values.try_into().map_err(|v: Vec<f64>| format!("expected {N} comma-separated numbers, found {}{spaces}", v.len()))
}

#[derive(Debug, Serialize)]
struct MethodResult {
    method: &'static str,
    probability: f64,
    ni_term: f64,
    detail: String,
}

#[derive(Debug, Serialize)]
struct Output {
    mean: [f64; 2],
    cov: [f64; 3],
    range: f64,
    half_angle_deg: f64,
    visibility: f64,
    results: Vec<MethodResult>,
}

/// The baseline configuration with the options given over it, each checked
/// by its key's rule as it is set, so that an error names the option, the
/// value in the user's unit and the key (`--half-angle 200 (degrees):
/// sensor.half_angle_deg = 200: must be within …`).
fn configure(args: &Args) -> Result<Config, Failure> {
    let mut config = Config::baseline();
    type Set<'a> = (&'a str, Option<String>, Box<dyn Fn(&mut Config) + 'a>);
    let options: [Set<'_>; 7] = [
        (
            "--range",
            args.range.map(|v| format!("{} (metres)", num(v))),
            Box::new(|c| c.sensor.range = args.range.unwrap_or(c.sensor.range)),
        ),
        (
            "--half-angle",
            args.half_angle.map(|v| format!("{} (degrees)", num(v))),
            Box::new(|c| c.sensor.half_angle_deg = args.half_angle.unwrap_or(c.sensor.half_angle_deg)),
        ),
        (
            "--visibility",
            args.visibility.map(num),
            Box::new(|c| {
                c.negative_info.prior_visibility = args.visibility.unwrap_or(c.negative_info.prior_visibility)
            }),
        ),
        (
            "--points",
            args.points.map(|v| v.to_string()),
            Box::new(|c| c.negative_info.mc_points = args.points.unwrap_or(c.negative_info.mc_points)),
        ),
        (
            "--mc-seed",
            args.mc_seed.map(|v| v.to_string()),
            Box::new(|c| c.negative_info.mc_seed = args.mc_seed.unwrap_or(c.negative_info.mc_seed)),
        ),
        (
            "--tolerance",
            args.tolerance.map(num),
            Box::new(|c| c.negative_info.exact_tolerance = args.tolerance.unwrap_or(c.negative_info.exact_tolerance)),
        ),
        (
            "--confirm",
            args.confirm.map(|v| v.to_string()),
            Box::new(|c| {
                c.negative_info.grid_confirm_detections =
                    args.confirm.unwrap_or(c.negative_info.grid_confirm_detections);
            }),
        ),
    ];
    for (flag, given, set) in options {
        let Some(given) = given else { continue };
        set(&mut config);
        config.validate().map_err(|e| Failure::config(format!("{flag} {given}: {e}")))?;
    }
    Ok(config)
}

pub(crate) fn run(args: Args) -> Result<(), Failure> {
    if let Some(word) = args.stray.first() {
        return Err(Failure::config(format!(
            "unexpected argument '{word}': naps ni takes no positional arguments; --mean and --cov are each \
             one comma-separated value (--mean 12,2 --cov 1.2,0.3,0.8)"
        )));
    }
    let config = configure(&args)?;
    let (range, half_angle, visibility) =
        (config.sensor.range, config.sensor.half_angle_deg, config.negative_info.prior_visibility);
    let sector = Sector::new(range, half_angle.to_radians()).map_err(Failure::config)?;
    let (sxx, sxy, syy) = (args.cov[0], args.cov[1], args.cov[2]);
    let g = Gaussian2::new(Vec2::new(args.mean[0], args.mean[1]), Mat2::new(sxx, sxy, sxy, syy))
        .map_err(|e| Failure::config(format!("--cov {},{},{}: {e}", num(sxx), num(sxy), num(syy))))?;
    let floor = 1e-300;
    let want = |m: &str| args.method == "all" || args.method == m;
    let mut results = Vec::new();
    if want("exact") {
        let exact = tree_config::exact(&config).map_err(Failure::config)?;
        let est = exact.estimate(&g, &sector).map_err(Failure::runtime)?;
        results.push(MethodResult {
            method: "exact",
            probability: est.value,
            ni_term: ln_miss(visibility, est.value, floor),
            detail: format!(
                "error estimate {:.1e}, {} intervals, converged {}",
                est.error, est.intervals, est.converged
            ),
        });
    }
    if want("monte_carlo") {
        let mc = tree_config::monte_carlo(&config).map_err(Failure::config)?;
        let points = config.negative_info.mc_points;
        let p = mc.probability(&g, &sector);
        let gate = mc.passes_gate(&g, &sector);
        let sd = (p * (1.0 - p) / points as f64).sqrt();
        results.push(MethodResult {
            method: "monte_carlo",
            probability: p,
            ni_term: ln_miss(visibility, p, floor),
            detail: format!(
                "{} points, 95% ellipse {} the footprint, binomial sd {:.4}",
                points,
                if gate { "meets" } else { "misses" },
                sd
            ),
        });
    }
    if want("grid") {
        let settings = tree_config::grid_settings(&config);
        let reach = range + 3.0 * (sxx.abs() + syy.abs()).sqrt() + args.mean[0].abs() + args.mean[1].abs();
        // The grid covers ±reach at 1 m; refuse what it cannot hold before
        // building it, naming the inputs (a usage error, exit 2).
        let side = (2.0 * reach).floor() + 1.0;
        if !side.is_finite() || side * side > MAX_CELLS as f64 {
            return Err(Failure::config(format!(
                "--method grid: the footprint (--range {}) and the Gaussian (--mean {},{}, --cov {},{},{}) \
                 span ±{reach:.4e} m, a 1 m grid of {:.4e} cells; at most {MAX_CELLS} are allowed \
                 (use --method exact or monte_carlo, or smaller values)",
                num(range),
                num(args.mean[0]),
                num(args.mean[1]),
                num(sxx),
                num(sxy),
                num(syy),
                side * side
            )));
        }
        let mut grid =
            ScanGrid::new(Vec2::new(-reach, -reach), Vec2::new(reach, reach), 1.0).map_err(Failure::config)?;
        grid.record_scan(&Pose2::identity(), &sector);
        let k = chi2_quantile(2, 0.95).map_err(Failure::runtime)?;
        let s_hat = grid.weighted_scan_count(&g, k);
        let ln_p = ln_not_confirmed_probability(s_hat, visibility, settings.confirm_detections).max(floor.ln());
        results.push(MethodResult {
            method: "grid",
            probability: s_hat,
            ni_term: ln_p,
            detail: format!(
                "one scan on a 1 m grid: weighted scan count ŝ = {s_hat:.4}, n_d = {}",
                settings.confirm_detections
            ),
        });
    }
    let out = Output { mean: args.mean, cov: args.cov, range, half_angle_deg: half_angle, visibility, results };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&out).map_err(Failure::runtime)?);
    } else {
        println!(
            "feature N(({}, {}), [[{sxx}, {sxy}], [{sxy}, {syy}]]) in a sector of {} m, ±{}°, visibility {}",
            args.mean[0],
            args.mean[1],
            num(range),
            num(half_angle),
            visibility
        );
        for r in &out.results {
            let what = if r.method == "grid" { "ŝ  " } else { "P_f" };
            let term = if r.method == "grid" { "ln P(not confirmed)" } else { "ln(1 − v·P_f)" };
            println!("  {:<12} {what} = {:.6}   {term} = {:.6}   ({})", r.method, r.probability, r.ni_term, r.detail);
        }
    }
    Ok(())
}
