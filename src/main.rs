//! `wip`: plan and track motions of wheeled inverted pendulums.
//!
//! A thin command line over the library crates: each subcommand lives in
//! `src/commands/<name>.rs`, parses its arguments with clap, calls the
//! libraries, and writes its outputs atomically.
#![warn(clippy::too_many_lines)]
// The doc comments of this crate are its --help text, written for the terminal.
#![allow(rustdoc::invalid_html_tags, rustdoc::broken_intra_doc_links)]
#![forbid(unsafe_code)]

mod commands;
mod io;
mod progress;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Large allocations get transparent huge pages: fewer page faults in the
/// KKT solver's analysis of long horizons (`ipopt_kkt::HugePageAllocator`).
/// An allocation that fails ends the program with this line and exit
/// status 2, not with Rust's abort (status 134); the solver's large
/// buffers are allocated fallibly, and a plan's memory is checked before
/// its solve, so this is the last resort.
#[global_allocator]
static ALLOCATOR: ipopt_kkt::ExitOnOutOfMemory = ipopt_kkt::ExitOnOutOfMemory {
    message: "error: out of memory: an allocation failed (the limits: ulimit -v, ulimit -d, \
              the control group's memory.max); no output was written\n",
    code: 2,
};

/// Plan and track motions of wheeled inverted pendulums (Segway-like robots)
/// with structure-preserving (variational) discretisation.
#[derive(Parser)]
#[command(name = "wip", version, about, long_about = None)]
#[command(
    after_help = "The paper's task end to end:\n  wip plan examples/paper-4-waypoints.json -o out/plan.json\n  wip replay out/plan.json\n  wip track out/plan.json --scenario examples/scenarios/push.json -o out/track-push.json\n  wip report out/plan.json --track out/track-push.json -o out/report.html\n\n`wip <command> --help` shows each command's options and examples."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve the HS071 test problem with IPOPT (a smoke test of the solver set-up).
    Hs071(commands::hs071::Args),
    /// Plan an optimal motion through waypoints: solve the NLP (19)-(20) of a JSON spec with IPOPT.
    Plan(commands::plan::Args),
    /// Replay a plan's controls through the explicit model and report the drift (the paper's fig. 11).
    Replay(commands::replay::Args),
    /// Step the explicit variational model: JSON lines in, next states out.
    Step(commands::step::Args),
    /// A robot's eleven parameters from simple shapes (wheels as discs or rings, body as a box or cylinder).
    Robot(commands::robot::Args),
    /// The pendulum study of the paper's section 3 (FEM, RK4, VI, Lie-group VI).
    Pendulum(commands::pendulum::Args),
    /// The paper's linearised model (21) and its LQR gain, closed-loop eigenvalues and Riccati residual.
    Lqr(commands::lqr::Args),
    /// Track a plan in closed loop (feedforward + LQR feedback) under disturbances.
    Track(commands::track::Args),
    /// Export a plan as a state-feedback law (reference, feedforward, TVLQR gains) at a controller's rate.
    Export(commands::export::Args),
    /// Write a self-contained HTML report (plots and 3D animation) of a plan and tracked runs.
    Report(commands::report::Args),
    /// Run many plan and track jobs (a manifest) on every core or as a job array; merge their results.
    Batch(commands::batch::Args),
    /// Check that IPOPT, its linear solver and everything else the project needs are present and working.
    Doctor(commands::doctor::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // wip's one process-wide choice, made here and reported by `wip doctor`:
    // libipopt's (and only libipopt's) CPU clock is the solving thread's,
    // read without a system call; on failure IPOPT keeps the C library's.
    let _ = ipopt::use_thread_cpu_clock();
    let result = match cli.command {
        Command::Hs071(args) => commands::hs071::run(args),
        Command::Plan(args) => commands::plan::run(args),
        Command::Replay(args) => commands::replay::run(args),
        Command::Step(args) => commands::step::run(args),
        Command::Robot(args) => commands::robot::run(args),
        Command::Pendulum(args) => commands::pendulum::run(args),
        Command::Lqr(args) => commands::lqr::run(args),
        Command::Track(args) => commands::track::run(args),
        Command::Export(args) => commands::export::run(args),
        Command::Report(args) => commands::report::run(args),
        Command::Batch(args) => commands::batch::run(args),
        Command::Doctor(args) => commands::doctor::run(args),
    };
    match result {
        Ok(code) => code,
        // A closed standard output (`wip replay PLAN | head -3`) is a normal end.
        Err(err) if io::is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", describe(&err));
            ExitCode::from(2)
        }
    }
}

/// The error and its causes, each said once: a cause whose text the message
/// already holds (a library error that shows its source) is not repeated.
fn describe(err: &anyhow::Error) -> String {
    let mut message = err.to_string();
    for cause in err.chain().skip(1) {
        let text = cause.to_string();
        if !message.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
    }
    message
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn causes_already_in_the_message_are_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::new(io).context("reading a.json: no such file");
        assert_eq!(describe(&e), "reading a.json: no such file");
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file");
        let e = anyhow::Error::new(io).context("reading a.json");
        assert_eq!(describe(&e), "reading a.json: no such file");
    }
}
