//! `flexdae`: the command-line program.
//!
//! `flexdae eval --spec SPEC.yaml --states STATES.json` evaluates the generated
//! model whose structure matches the spec, with the spec's parameter values, at
//! the given states and prints the results as JSON.

mod demo;
mod eval;
mod robot;

use clap::{Parser, Subcommand};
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
    /// Run the paper's simulation example: table, results.json, CSV signals and plots.
    Demo {
        /// Experiment file (YAML).
        #[arg(long, default_value = "experiments/paper.yaml")]
        experiment: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval { spec, states } => eval::run(&spec, &states),
        Command::Demo { experiment, out } => demo::run_demo(&experiment, &out),
    };
    match result {
        Ok(output) => {
            println!("{output}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("{message}");
            ExitCode::from(2)
        }
    }
}
