//! `flexdae`: the command-line program.
//!
//! `flexdae eval --spec SPEC.yaml --states STATES.json` evaluates the generated
//! model whose structure matches the spec, with the spec's parameter values, at
//! the given states and prints the results as JSON.

use clap::{Parser, Subcommand};
use flexdae::{analyze, bench, demo, demo_industrial, eval, ffw, identify, import_urdf, zeros};
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "flexdae", version, about = "Model-based feedforward for elastic robots")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate the model functions at given states (JSON to stdout).
    Eval {
        /// Robot spec (YAML); its structure picks the generated model, its values the parameters.
        #[arg(long)]
        spec: PathBuf,
        /// States: {"states": [{"q_a": [..], "q_m": [..], "v_a": [..], "v_m": [..], "a_a": [..]}]}.
        #[arg(long)]
        states: PathBuf,
    },
    /// The DAE feedforward of a sampled reference: u and all states, as CSV.
    Ffw {
        /// Robot spec (YAML).
        #[arg(long)]
        spec: PathBuf,
        /// Reference CSV with header t,z1,..,zM and rows t_k = k h.
        #[arg(long)]
        reference: PathBuf,
        /// Sample time, s.
        #[arg(long)]
        h: f64,
        /// BDF order, 1 to 6 (default: 1; with --noncausal or --preview 4, 3 below h = 0.24 ms,
        /// or 2 where that would make a decaying internal mode grow or miss an unstable zero).
        #[arg(long)]
        order: Option<usize>,
        /// How the BDF history starts: the robot at rest before t_0, or order ramp-up.
        #[arg(long, value_enum, default_value_t = StartupArg::AtRest)]
        startup: StartupArg,
        /// Arm configuration near the start (comma separated), picking the rest state's branch.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        initial_configuration: Option<Vec<f64>>,
        /// Output CSV: t,u1..uM,qa1..qaN,qm1..qmM,va1..vaN,vm1..vmM.
        #[arg(long)]
        out: PathBuf,
        /// Newton tolerance on the positions, relative to max(1, |q|); 0 iterates
        /// to the rounding floor (the torque holds their fourth difference).
        #[arg(long, default_value_t = flexdae_solver::Options::default().newton.tolerance)]
        tolerance: f64,
        /// Stable inversion over the whole path (non-minimum-phase robots): rows
        /// from -T_pre to t_end + T_post, the robot at rest before and after.
        #[arg(long)]
        noncausal: bool,
        /// With --noncausal: pre-actuation time T_pre, s (default: from the unstable zero dynamics).
        #[arg(long, requires = "noncausal")]
        pre_actuation: Option<f64>,
        /// With --noncausal: post-actuation time T_post, s (default: from the stable zero dynamics, at most 1 s).
        #[arg(long, requires = "noncausal")]
        post_actuation: Option<f64>,
        /// The controller's preview solver instead: each sample from the reference a preview ahead;
        /// rows from -preview to t_end + preview.
        #[arg(long, conflicts_with = "noncausal")]
        preview: bool,
        /// With --preview: the look-ahead, s (default: from the unstable zero dynamics).
        #[arg(long, requires = "preview")]
        preview_time: Option<f64>,
        /// Go on with a reference whose fourth difference jumps (a glitch or a
        /// kink: the torque there is meaningless), refused by default.
        #[arg(long)]
        allow_rough: bool,
        /// Parameter file (JSON, as flexdae identify writes it) whose values replace the spec's.
        #[arg(long)]
        parameters: Option<PathBuf>,
        /// The reference's z1..zM are offsets from this output (comma separated): offsets
        /// from the path's centre round as the path does, not as the tool's distance from the
        /// base, whose rounding the torque shows as chatter at small sample times.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        reference_origin: Option<Vec<f64>>,
    },
    /// Time the feedforward step over a circle like the paper's (JSON to stdout).
    Bench {
        /// Robot spec (YAML).
        #[arg(long)]
        spec: PathBuf,
        /// Sample time, s.
        #[arg(long, default_value_t = 0.0005)]
        h: f64,
        /// BDF order, 1 to 6.
        #[arg(long, default_value_t = 1)]
        order: usize,
        /// Steps per trajectory.
        #[arg(long, default_value_t = 1000)]
        steps: usize,
        /// Timed trajectories (after one warm-up).
        #[arg(long, default_value_t = 50)]
        repeats: usize,
        /// Also write the reference, start state, parameters and torques here.
        #[arg(long)]
        export: Option<PathBuf>,
        /// Newton tolerance on the positions, relative to max(1, |q|); 0: the rounding floor.
        #[arg(long, default_value_t = flexdae_solver::Options::default().newton.tolerance)]
        tolerance: f64,
        /// Parameter file (JSON) whose values replace the spec's.
        #[arg(long)]
        parameters: Option<PathBuf>,
    },
    /// Zero dynamics (minimum-phase check) along the benchmark circle (JSON to stdout).
    Zeros {
        /// Robot spec (YAML).
        #[arg(long)]
        spec: PathBuf,
        /// Sample time, s.
        #[arg(long, default_value_t = 0.0005)]
        h: f64,
        /// Samples of the circle to run.
        #[arg(long, default_value_t = 800)]
        steps: usize,
        /// Analyse every this many samples.
        #[arg(long, default_value_t = 40)]
        every: usize,
    },
    /// A non-minimum-phase robot under stable-inversion feedforward: table, results.json, plots.
    DemoIndustrial {
        /// Experiment file (YAML).
        #[arg(long, default_value = "experiments/industrial.yaml")]
        experiment: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/industrial")]
        out: PathBuf,
    },
    /// The model linearised at a rest configuration: modes (motors free and
    /// locked), transmission zeros of u -> Z, minimum-phase verdict, decoupling matrix.
    Analyze {
        /// Robot spec (YAML).
        #[arg(long)]
        spec: PathBuf,
        /// The actuated arm DOFs' angles (comma separated, in the order of the motors);
        /// every other DOF takes its static deflection, gravity included.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true, required = true)]
        configuration: Vec<f64>,
        /// Folder for the Bode magnitude plots (bode_motor.svg, bode_tool.svg).
        #[arg(long)]
        out: Option<PathBuf>,
        /// JSON on stdout instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Estimate model parameters from motor data (torques and motor positions) by output error; writes a parameter file for --parameters
    Identify {
        /// Robot spec (YAML); its values are the fit's start.
        #[arg(long)]
        spec: PathBuf,
        /// Motor data (CSV): header t,u1..uM,qm1..qmM, optionally ,vm1..vmM; constant sample time, starting at rest.
        #[arg(long)]
        data: PathBuf,
        /// The parameters to estimate (comma separated names, e.g. rb3.mass).
        #[arg(long, value_delimiter = ',', required = true)]
        parameters: Vec<String>,
        /// Parameter file to write: {"parameters": {..}, "std": {..}}.
        #[arg(long)]
        out: PathBuf,
        /// BDF order of the arm simulation.
        #[arg(long, default_value_t = 4)]
        order: usize,
    },
    /// Run the paper's simulation example: table, results.json, CSV signals and plots.
    Demo {
        /// Experiment file (YAML).
        #[arg(long, default_value = "experiments/paper.yaml")]
        experiment: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
        /// Parameter file (JSON) whose values replace the robot spec's.
        #[arg(long)]
        parameters: Option<PathBuf>,
    },
    /// A robot spec from a URDF (bodies, inertias, joint frames) and an
    /// elasticity overlay (gearboxes, motors, elastic DOFs, tool, outputs).
    ImportUrdf {
        /// The robot description (URDF).
        urdf: PathBuf,
        /// The elasticity overlay (YAML): see the README's URDF import section.
        #[arg(long)]
        elasticity: PathBuf,
        /// The spec to write (YAML).
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum StartupArg {
    AtRest,
    RampUp,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval { spec, states } => eval::run(&spec, &states),
        Command::ImportUrdf { urdf, elasticity, out } => import_urdf::run(&import_urdf::Request { urdf: &urdf, elasticity: &elasticity, out: &out }),
        Command::Analyze { spec, configuration, out, json } => {
            analyze::run(&analyze::Request { spec: &spec, configuration: &configuration, out: out.as_deref(), json })
        }
        Command::Demo { experiment, out, parameters } => demo::run_demo(&experiment, &out, parameters.as_deref()),
        Command::Identify { spec, data, parameters, out, order } => {
            identify::run(&identify::Request { spec: &spec, data: &data, parameters: &parameters, out: &out, order })
        }
        Command::DemoIndustrial { experiment, out } => demo_industrial::run(&experiment, &out),
        Command::Bench { spec, h, order, steps, repeats, export, tolerance, parameters } => {
            bench::run(&bench::Request { spec: &spec, h, order, steps, repeats, tolerance, export: export.as_deref(), parameters: parameters.as_deref() })
        }
        Command::Zeros { spec, h, steps, every } => zeros::run(&zeros::Request { spec: &spec, h, steps, every }),
        Command::Ffw {
            spec,
            reference,
            h,
            order,
            startup,
            initial_configuration,
            out,
            tolerance,
            noncausal,
            pre_actuation,
            post_actuation,
            preview,
            preview_time,
            allow_rough,
            parameters,
            reference_origin,
        } => ffw::run(&ffw::Request {
            spec: &spec,
            reference: &reference,
            h,
            order,
            noncausal: noncausal.then_some(flexdae_inversion::NoncausalOptions { pre_actuation, post_actuation, ..Default::default() }),
            preview: preview.then_some(preview_time),
            allow_rough,
            startup: match startup {
                StartupArg::AtRest => flexdae_solver::Startup::AtRest,
                StartupArg::RampUp => flexdae_solver::Startup::RampUp,
            },
            guess: initial_configuration,
            out: &out,
            tolerance,
            limits: Vec::new(),
            parameters: parameters.as_deref(),
            reference_origin,
        }),
    };
    // a closed pipe (`flexdae eval ... | head`) ends the output, not the program in a panic
    match result {
        Ok(output) => {
            let _ = writeln!(std::io::stdout(), "{output}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            let _ = writeln!(std::io::stderr(), "{message}");
            ExitCode::from(2)
        }
    }
}
