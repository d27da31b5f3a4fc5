//! `wip`: plan and track motions of wheeled inverted pendulums.
//!
//! A thin command line over the library crates: each subcommand lives in
//! `src/commands/<name>.rs`, parses its arguments with clap, calls the
//! libraries, and writes its outputs atomically.

mod commands;
mod io;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Plan and track motions of wheeled inverted pendulums (Segway-like robots)
/// with structure-preserving (variational) discretisation.
#[derive(Parser)]
#[command(name = "wip", version, about, long_about = None)]
#[command(
    after_help = "Example:\n  wip plan examples/paper-4-waypoints.json -o out/plan.json\n  wip replay out/plan.json"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve the HS071 test problem with IPOPT (a smoke test of the solver set-up).
    Hs071(commands::hs071::Args),
    /// Step the explicit variational model: JSON lines in, next states out.
    Step(commands::step::Args),
    /// The pendulum study of the paper's section 3 (FEM, RK4, VI, Lie-group VI).
    Pendulum(commands::pendulum::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Hs071(args) => commands::hs071::run(args),
        Command::Step(args) => commands::step::run(args),
        Command::Pendulum(args) => commands::pendulum::run(args),
    };
    match result {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(2)
        }
    }
}
