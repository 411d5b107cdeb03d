//! `tendon`: the command-line shell over `tendon-core`. No physics here: it parses
//! arguments and files, calls the core, and writes CSV/SVG.
#![allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > limit)` also refuses NaN, on purpose

mod bench;
mod compare;
mod design;
mod fit;
mod grasp;
use tendon_model::muscle_csv;
mod solve;
mod svg;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use tendon_core::error::Shown;
use tendon_core::thesis::{self, ThesisNetwork, TOE2_ANGLES_DEG};

#[derive(Parser)]
#[command(
    name = "tendon",
    version,
    about = "One muscle driving several tendons: coupled tendon networks and passive differential mechanisms"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum NetworkArg {
    /// Two tendons coupled in parallel (the Y network, seed appendix F.2.1).
    Parallel,
    /// Two tendons integrated into a passive differential mechanism (seed F.2.2).
    Pdm,
}

#[derive(Subcommand)]
enum Command {
    /// Replays the thesis' appendix sweep exactly (300 postures: Toe2 pose 2, 2.25, 4 outer,
    /// sweep index 0…99 inner) and writes
    /// `index,muscle_length,toe2_pose,force_toe1,force_toe2`.
    ///
    /// The muscle force at model coordinate L is `scale · pchip(angles, torques, −30 + 45·L)`.
    /// Without --muscle-csv a built-in table is used that is ILLUSTRATIVE ONLY (shaped like
    /// the thesis' Figure 3.3.1, not its measured data, which are unpublished).
    ThesisSweep {
        /// Which appendix network to run.
        #[arg(long, value_enum)]
        network: NetworkArg,
        /// Measured active torque–angle table: a header line, then rows `toe1_angle_deg,torque`
        /// with strictly increasing angles. Default: the ILLUSTRATIVE built-in table.
        #[arg(long, value_name = "FILE")]
        muscle_csv: Option<PathBuf>,
        /// Scale of the muscle curve (default 1.0 for parallel, 1.2 for pdm, as in the thesis).
        #[arg(long, value_name = "S", allow_negative_numbers = true)]
        scale: Option<f64>,
        /// Output CSV file (written only if the whole sweep succeeds).
        #[arg(long, value_name = "FILE.csv")]
        out: PathBuf,
        /// Also draw the Toe1 force–angle curves for the three Toe2 angles (Figures 3.3.3/4.3.4).
        #[arg(long, value_name = "FILE.svg")]
        plot: Option<PathBuf>,
    },
    /// Finds the static equilibrium of a model file (nonlinear mode: tension-only tendons
    /// with slack, struts, finite displacement) at its joints' angles and prints one JSON
    /// object: `{"converged","iterations","residual","nodes":[{"id","x","y"}],
    /// "elements":[{"id","force","length","slack"}],"reactions":[{"node","fx","fy"}],
    /// "torques":[{"joint","torque"}]}`; with `--postures`, one CSV row per posture.
    /// The format of MODEL.toml is described in models/README.md. Exit status 0: an
    /// equilibrium; 2: the output is printed but holds none (`"converged": false`, or a
    /// posture's row says so); 1: the input was refused (nothing printed).
    Solve {
        /// The model file (TOML), or `-` to read it from standard input.
        model: PathBuf,
        /// A joint's angle, degrees (flexion positive; the others stay at 0°): `--angle
        /// toe1_mtp=30`. Repeatable.
        #[arg(long = "angle", value_name = "JOINT=DEG")]
        angles: Vec<String>,
        /// A number of the model changed by name, checked as in a model file:
        /// `element.<id>.<field>`, `node.<id>.<field>`, `joint.<id>.<field>`,
        /// `load.<node id>.<field>`, `solver.<field>`, `units.<field>`. Repeatable.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        sets: Vec<String>,
        /// Solve every posture of a CSV (a header of joint ids, then one row of degrees per
        /// posture, each warm-started from the one before) and print one CSV row each.
        #[arg(long, value_name = "FILE.csv")]
        postures: Option<PathBuf>,
    },
    /// Compares how evenly the muscle force splits between Toe1 and Toe2 with and without
    /// the PDM, across postures (Toe1 −30…60°, Toe2 −30°, 0°, 60°), in the nonlinear mode
    /// with anatomical slack lengths, so tendons go slack where anatomy says they do.
    /// Writes CSV (and SVGs of Toe1's share of the two toe forces and of Toe1's torque).
    CompareNetworks {
        /// Coupled (Y) model with two [[joint]]s (default: models/thesis/parallel_anatomical.toml).
        #[arg(long, value_name = "MODEL.toml")]
        parallel: Option<PathBuf>,
        /// PDM model with two [[joint]]s (default: models/thesis/pdm_anatomical.toml).
        #[arg(long, value_name = "MODEL.toml")]
        pdm: Option<PathBuf>,
        /// Toe1 angle step in degrees.
        #[arg(long, default_value_t = 2.5, allow_negative_numbers = true)]
        step: f64,
        #[arg(long, value_name = "FILE.csv")]
        out: PathBuf,
        /// Draw Toe1's share of the two toe forces against its angle.
        #[arg(long, value_name = "FILE.svg")]
        plot: Option<PathBuf>,
        /// Draw Toe1's torque against its angle, one curve per Toe2 angle (the form of the
        /// thesis' Figure 4.3.4), for both networks.
        #[arg(long, value_name = "FILE.svg")]
        torque_plot: Option<PathBuf>,
    },
    /// Calibrates named values of a model file to measured postures: weighted least
    /// squares (Levenberg–Marquardt within bounds, several starts) of the model's joint
    /// torques and element forces against DATA.csv (columns `angle:<joint>` in degrees,
    /// `torque:<joint>`, `force:<element>`, optional `weight`). Writes DIR/model.toml (the
    /// fitted model), DIR/fit.json (`{"parameters","standard_errors","at_bound",
    /// "rms_residual","converged","message","evaluations"}`) and DIR/fit.svg.
    Fit {
        /// The model file (TOML).
        model: PathBuf,
        /// The measured postures (CSV).
        #[arg(long, value_name = "DATA.csv")]
        data: PathBuf,
        /// A value to fit, by its `--set` name, within LO…HI (from START, else the file's
        /// value, else the middle): `--param element.implant.stiffness=100:10000`.
        /// Repeatable.
        #[arg(long = "param", value_name = "NAME=LO:HI[:START]", required = true)]
        params: Vec<String>,
        /// Starts: the model's own values, then points of a Halton sequence in the bounds.
        #[arg(long, default_value_t = 3)]
        starts: usize,
        /// The folder to write into (made if needed).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Chooses implant and surgical values (named model numbers, within bounds) that share
    /// the muscle's force most evenly among chosen tendons over grasp scenarios: SPEC.toml
    /// names the model, the values, the scenarios, the objective and the constraints
    /// (docs/design.md). Writes DIR/model.toml, DIR/design.json and DIR/design.svg.
    Design {
        /// The design specification (TOML).
        spec: PathBuf,
        /// Starts: the model's own values, then points of a Halton sequence in the bounds.
        #[arg(long, default_value_t = 3)]
        starts: usize,
        /// The folder to write into (made if needed).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Times the benchmark workloads in this binary (median ns per call): thesis Y and PDM
    /// postures, nonlinear PDM warm step and cold solve, a muscle-driven per-timestep step, a
    /// four-endpoint PDM step; and postures per second of a full thesis PDM sweep.
    Bench {
        /// One JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// The adaptive grasp on the human ECRL-to-FDP transfer (models/human/): all four
    /// fingers close with the ECRL fully active, one finger is blocked by an object at
    /// --block-at degrees while the others keep closing; each finger's tendon force for the
    /// coupled transfer and the hierarchical PDM. Writes CSV (and an SVG of the forces).
    Grasp {
        /// Coupled model with joints index_mcp … little_mcp and tendons fdp_index … fdp_little
        /// (default: models/human/ecrl_fdp_coupled.toml).
        #[arg(long, value_name = "MODEL.toml")]
        coupled: Option<PathBuf>,
        /// PDM model, same ids (default: models/human/ecrl_fdp_pdm.toml).
        #[arg(long, value_name = "MODEL.toml")]
        pdm: Option<PathBuf>,
        /// The finger the object stops: index, middle, ring or little.
        #[arg(long, default_value = "index")]
        blocked: String,
        /// MCP angle (degrees) at which the blocked finger meets the object.
        #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
        block_at: f64,
        /// Final MCP angle (degrees) of the free fingers.
        #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
        to: f64,
        /// Angle step (degrees), rounded so that --to is a whole number of steps (at most
        /// 100 000 postures).
        #[arg(long, default_value_t = 2.0, allow_negative_numbers = true)]
        step: f64,
        #[arg(long, value_name = "FILE.csv")]
        out: PathBuf,
        #[arg(long, value_name = "FILE.svg")]
        plot: Option<PathBuf>,
    },
}

/// Writes `contents` to `path` atomically: a sibling temporary file renamed into place,
/// so a failure never leaves a partial output behind.
pub(crate) fn write_atomic(path: &Path, contents: &[u8]) -> Result<(), String> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| format!("{}: not a file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        fs::create_dir_all(dir)?;
        let mut f = fs::File::create(&tmp)?;
        f.write_all(contents)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        format!("{}: cannot write: {e}", path.display())
    })
}

fn thesis_sweep(
    network: NetworkArg,
    muscle_csv: Option<PathBuf>,
    scale: Option<f64>,
    out: PathBuf,
    plot: Option<PathBuf>,
) -> Result<(), String> {
    let network = match network {
        NetworkArg::Parallel => ThesisNetwork::Parallel,
        NetworkArg::Pdm => ThesisNetwork::Pdm,
    };
    let curve = match &muscle_csv {
        Some(p) => muscle_csv::read(p),
        None => muscle_csv::parse(
            muscle_csv::ILLUSTRATIVE_TABLE,
            "built-in illustrative table",
        ),
    }
    .map_err(|e| e.to_string())?;
    if let Some(w) = muscle_csv::extrapolation_warning(&curve) {
        eprintln!("tendon: warning: {w}");
    }
    let scale = scale.unwrap_or(network.default_scale());
    if !scale.is_finite() || !(scale > 0.0) {
        return Err(format!(
            "--scale {} must be a positive finite number (the muscle curve's factor)",
            Shown(scale)
        ));
    }

    let mut csv = String::from("index,muscle_length,toe2_pose,force_toe1,force_toe2\n");
    let mut rows = Vec::with_capacity(thesis::SWEEP_ROWS);
    thesis::sweep(network, &curve, scale, |r| {
        use std::fmt::Write as _;
        let _ = writeln!(
            csv,
            "{},{},{},{},{}",
            r.index, r.muscle_length, r.toe2_pose, r.forces.toe1, r.forces.toe2
        );
        rows.push(r);
    })
    .map_err(|e| match e {
        // The table's force times the scale overflowed: the user's number is the scale.
        tendon_core::Error::NotFinite {
            field: "muscle force",
            ..
        } => format!(
            "--scale {} is too large for the muscle table: the muscle force ({e}) overflows",
            Shown(scale)
        ),
        e => format!("thesis sweep ({}): {e}", network.name()),
    })?;

    // Render everything before writing anything.
    let svg = plot
        .as_ref()
        .map(|_| thesis_plot(network, &rows, &curve, scale, muscle_csv.as_deref()));
    write_atomic(&out, csv.as_bytes())?;
    if let (Some(path), Some(svg)) = (plot, svg) {
        write_atomic(&path, svg.as_bytes())?;
    }
    Ok(())
}

/// The thesis' Figures 3.3.3 and 4.3.4 from a sweep: Toe1's resultant force against its
/// angle, one curve per Toe2 pose, and the muscle's input force.
///
/// The appendix PDM code has near-collinear triangles (sweep index 39–40) whose forces
/// are hundreds of times the muscle's. Those values are no reading of the figure: they are
/// left out of the curves, and the range of Toe1 angles they fill is shaded and labelled
/// with the largest force it hides.
fn thesis_plot(
    network: ThesisNetwork,
    rows: &[thesis::SweepRow<f64>],
    curve: &muscle_csv::MuscleCurve,
    scale: f64,
    muscle_csv: Option<&Path>,
) -> String {
    let angle = |r: &thesis::SweepRow<f64>| thesis::toe1_angle_deg(r.muscle_length);
    let muscle: Vec<(f64, f64)> = rows
        .iter()
        .take(thesis::SWEEP_POINTS)
        .map(|r| {
            (
                angle(r),
                thesis::muscle_force(curve, scale, r.muscle_length),
            )
        })
        .collect();
    let limit = 3.0 * muscle.iter().fold(0.0f64, |a, p| a.max(p.1.abs()));
    let outside = |f: f64| !(f.abs() <= limit);
    let pose_rows = |pose: usize| {
        rows.iter()
            .skip(pose * thesis::SWEEP_POINTS)
            .take(thesis::SWEEP_POINTS)
    };
    let mut series: Vec<svg::Series> = (0..thesis::TOE2_POSES.len())
        .map(|pose| svg::Series {
            label: format!("Toe2 at {}°", TOE2_ANGLES_DEG[pose]),
            color: svg::COLORS[pose],
            dashed: false,
            line: true,
            shape: svg::SHAPES[pose],
            marks: Vec::new(),
            points: pose_rows(pose)
                .map(|r| {
                    let f = r.forces.toe1;
                    (angle(r), if outside(f) { f64::NAN } else { f })
                })
                .collect(),
        })
        .collect();
    series.push(svg::Series {
        label: format!("muscle force ×{scale}"),
        color: "#808080",
        dashed: true,
        line: true,
        shape: svg::SHAPES[3],
        marks: Vec::new(),
        points: muscle,
    });
    // Sweep indices at which some pose's force is left out, grouped into runs; each run
    // is shaded from midway to its neighbours on either side.
    let left_out: Vec<(usize, f64)> = (0..thesis::SWEEP_POINTS)
        .filter_map(|i| {
            let worst = (0..thesis::TOE2_POSES.len())
                .map(|pose| rows[pose * thesis::SWEEP_POINTS + i].forces.toe1)
                .filter(|f| outside(*f))
                .fold(None, |m: Option<f64>, f| {
                    Some(m.map_or(f.abs(), |m| m.max(f.abs())))
                });
            worst.map(|w| (i, w))
        })
        .collect();
    let x = |i: usize| angle(&rows[i.min(thesis::SWEEP_POINTS - 1)]);
    let mut bands = Vec::new();
    for run in left_out.chunk_by(|a, b| b.0 == a.0 + 1) {
        let (first, last) = (run[0].0, run[run.len() - 1].0);
        let worst = run.iter().fold(0.0f64, |a, r| a.max(r.1));
        bands.push(svg::Band {
            x0: if first == 0 {
                x(0)
            } else {
                (x(first - 1) + x(first)) / 2.0
            },
            x1: (x(last) + x(last + 1)) / 2.0,
            label: format!("near-collinear PDM: |force| up to {worst:.0}, not drawn"),
        });
    }
    let source = match muscle_csv {
        Some(p) => p.display().to_string(),
        None => "illustrative table".to_string(),
    };
    svg::Plot {
        title: match network {
            ThesisNetwork::Parallel => {
                format!("Toe1 force–angle, tendons coupled in parallel ({source})")
            }
            ThesisNetwork::Pdm => format!("Toe1 force–angle, with PDM ({source})"),
        },
        x_label: "Toe1 MTP angle (deg)".into(),
        y_label: "Toe1 resultant force (muscle-table units; the thesis' mN·m)".into(),
        x_ticks: vec![-30.0, -15.0, 0.0, 15.0, 30.0, 45.0, 60.0],
        x_tick_labels: Vec::new(),
        series,
        bands,
    }
    .render()
}

fn main() -> ExitCode {
    // A refused argument exits 1, as every refused input does (clap's own default is 2,
    // which `tendon solve` keeps for "no equilibrium"); help and version exit 0.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 1 } else { 0 });
        }
    };
    let result = match cli.command {
        Command::ThesisSweep {
            network,
            muscle_csv,
            scale,
            out,
            plot,
        } => thesis_sweep(network, muscle_csv, scale, out, plot),
        Command::Solve {
            model,
            angles,
            sets,
            postures,
        } => match solve::run(&solve::Request {
            model: &model,
            angles: &angles,
            sets: &sets,
            postures: postures.as_deref(),
        }) {
            Ok(solve::Outcome::Converged) => Ok(()),
            Ok(solve::Outcome::NotConverged) => return ExitCode::from(solve::EXIT_NOT_CONVERGED),
            Err(e) => Err(e),
        },
        Command::CompareNetworks {
            parallel,
            pdm,
            step,
            out,
            plot,
            torque_plot,
        } => compare::run(
            parallel,
            pdm,
            step,
            &out,
            plot.as_deref(),
            torque_plot.as_deref(),
        ),
        Command::Bench { json } => bench::run(json),
        Command::Design { spec, starts, out } => design::run(&spec, starts, &out),
        Command::Fit {
            model,
            data,
            params,
            starts,
            out,
        } => fit::run(&model, &data, &params, starts, &out),
        Command::Grasp {
            coupled,
            pdm,
            blocked,
            block_at,
            to,
            step,
            out,
            plot,
        } => grasp::run(
            coupled,
            pdm,
            &blocked,
            block_at,
            to,
            step,
            &out,
            plot.as_deref(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("tendon: error: {e}");
            ExitCode::FAILURE
        }
    }
}
