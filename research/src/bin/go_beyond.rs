//! The mismatch + push + noise study on the paper's task plan: plant mb × 1.2,
//! b × 1.1, a push on vα at 1 s, torque noise σ = 0.005 N m, 20 seeds. Each
//! row is one design of `data/go_beyond_designs.json` (controller, weights,
//! observer); crates/wip-track/README.md's table comes from here:
//!
//! ```text
//! TABLE=1 cargo run --release -p wip-research --bin go_beyond      # markdown table
//! cargo run --release -p wip-research --bin go_beyond -- 100 DOB   # 100 seeds, designs whose name contains "DOB"
//! SEED=1000 PUSHES=1,2 cargo run ... --bin go_beyond               # other seeds / pushes, with the worst run's end state
//! ORACLE=1 ...   # gains designed on the plant's own robot (a bound for re-designs; not a controller)
//! ```
#![warn(clippy::too_many_lines)]
use wip_research::{env_or, paper_reference, scenario};
use wip_track::metrics::SeedSummary;
use wip_track::observer::ObserverSettings;
use wip_track::{run_seeds, Controller, ControllerKind, Reference, Scenario, SeedRuns, Weights};

type Error = Box<dyn std::error::Error>;

/// One design of the study.
struct Design {
    name: String,
    controller: ControllerKind,
    weights: Weights,
    observer: ObserverSettings,
}

fn designs() -> Result<Vec<Design>, Error> {
    let rows: Vec<serde_json::Value> =
        serde_json::from_str(include_str!("../../data/go_beyond_designs.json"))?;
    rows.into_iter()
        .map(|r| {
            Ok(Design {
                name: serde_json::from_value(r["name"].clone())?,
                controller: serde_json::from_value(r["controller"].clone())?,
                weights: serde_json::from_value(r["weights"].clone())?,
                observer: serde_json::from_value(r["observer"].clone())?,
            })
        })
        .collect()
}

/// The study's runs: the base scenario, the reference, seeds per cell.
struct Study {
    reference: Reference,
    base: Scenario,
    oracle: bool,
}

impl Study {
    /// `n` seeds from `seed` of design `d` with a push of `push` rad/s at 1 s.
    fn cell(&self, d: &Design, push: f64, seed: u64, n: usize) -> Result<SeedRuns, Error> {
        let mut sc = scenario(
            &self.base,
            &format!(r#"{{"pushes": [{{"t": 1.0, "d_valpha": {push:?}}}], "seed": {seed}}}"#),
        );
        sc.design.weights = d.weights.into();
        sc.design.observer = d.observer;
        // ORACLE (a bound, not a controller: it knows the plant) designs the
        // gains on the plant's own robot, along the same plan.
        let c = if self.oracle {
            let mut oracle = self.reference.clone();
            oracle.params = sc.plant_params(&self.reference.params)?;
            Controller::design(d.controller, &oracle, &sc)?
        } else {
            Controller::design(d.controller, &self.reference, &sc)?
        };
        Ok(run_seeds(&self.reference, &c, &sc, n)?)
    }
}

fn summary_cell(s: &SeedSummary) -> String {
    let fell = if s.n_fell > 0 {
        format!("**{} fell**, ", s.n_fell)
    } else {
        String::new()
    };
    format!(
        "{fell}{:.1e} ({:.1e})",
        s.worst.final_position_error, s.median.final_position_error
    )
}

fn print_table(study: &Study, designs: &[&Design], seeds: usize) -> Result<(), Error> {
    println!("| design | push 1, seeds 0–19: worst (median) | push 2, seeds 0–19 | push 2, seeds 1000–1099 | max abs α, seeds 1000–1099 (rad) |");
    println!("|---|---|---|---|---|");
    for d in designs {
        let a = study.cell(d, 1.0, 0, seeds)?.summary;
        let b = study.cell(d, 2.0, 0, seeds)?.summary;
        let c = study.cell(d, 2.0, 1000, 100)?.summary;
        println!(
            "| {} | {} | {} | {} | {:.2} |",
            d.name,
            summary_cell(&a),
            summary_cell(&b),
            summary_cell(&c),
            c.worst.max_abs_alpha
        );
    }
    Ok(())
}

fn print_runs(study: &Study, designs: &[&Design], seeds: usize) -> Result<(), Error> {
    let pushes: Vec<f64> = std::env::var("PUSHES")
        .ok()
        .and_then(|v| v.split(',').map(|x| x.parse().ok()).collect())
        .unwrap_or(vec![1.0, 2.0]);
    let seed0: u64 = env_or("SEED", 0);
    for &push in &pushes {
        for d in designs {
            let runs = study.cell(d, push, seed0, seeds)?;
            let s = runs.summary;
            let last = runs.worst.states.last().expect("a run has states");
            println!(
                "push {push} | {:36} | fell {:2}/{} | final worst {:.2e} med {:.2e} | max err {:.2e} | max|α| {:.3} | heading worst {:.1e} | worst seed {} fell_at {:?} end α {:.3} vα {:.2} vφ {:.1} {:.1}",
                d.name, s.n_fell, s.n, s.worst.final_position_error, s.median.final_position_error,
                s.worst.max_position_error, s.worst.max_abs_alpha, s.worst.final_heading_error, s.worst_seed, runs.worst.metrics.fell_at, last[3], last[6], last[7], last[8]
            );
        }
    }
    Ok(())
}

fn main() -> Result<(), Error> {
    let seeds: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(20);
    let only: Option<String> = std::env::args().nth(2);
    let study = Study {
        reference: paper_reference(),
        base: scenario(
            &Scenario::default(),
            // The study's runs are unsaturated, as its table was measured.
            r#"{"plant_scale": {"mb": 1.2, "b": 1.1}, "torque_noise": 0.005, "saturate": false}"#,
        ),
        oracle: std::env::var("ORACLE").is_ok_and(|v| v == "1"),
    };
    let all = designs()?;
    let chosen: Vec<&Design> = all
        .iter()
        .filter(|d| only.as_ref().is_none_or(|o| d.name.contains(o.as_str())))
        .collect();
    if std::env::var("TABLE").is_ok() {
        print_table(&study, &chosen, seeds)
    } else {
        print_runs(&study, &chosen, seeds)
    }
}
