//! Try weights on a plan file:
//! `FINAL_T=1.5 FINAL_QPOS=3 cargo run --release -p wip-research --bin tune -- PLAN.json qpos qθ qα qvα qvφ r [qi_d qi_θ]`.
#![warn(clippy::too_many_lines)]
use wip_research::{env_or, scenario};
use wip_track::{run_seeds, Controller, ControllerKind, Reference, Scenario, Weights};

type Error = Box<dyn std::error::Error>;

/// Name, the scenario file's JSON (on top of the weights tried), seeds.
const SCENARIOS: [(&str, &str, usize); 6] = [
    ("push2", r#"{"pushes": [{"t": 1.0, "d_valpha": 2.0}]}"#, 1),
    ("noise", r#"{"torque_noise": 0.005}"#, 20),
    ("mismatch", r#"{"plant_scale": {"mb": 1.2, "b": 1.1}}"#, 1),
    (
        "mpn",
        r#"{"plant_scale": {"mb": 1.2, "b": 1.1}, "pushes": [{"t": 1.0, "d_valpha": 1.0}], "torque_noise": 0.005}"#,
        20,
    ),
    (
        "mpn2",
        r#"{"plant_scale": {"mb": 1.2, "b": 1.1}, "pushes": [{"t": 1.0, "d_valpha": 2.0}], "torque_noise": 0.005}"#,
        20,
    ),
    (
        "sat-push2",
        r#"{"saturate": true, "tau_max": 0.1, "pushes": [{"t": 1.0, "d_valpha": 2.0}]}"#,
        1,
    ),
];

/// The weights of the command line: `qpos qθ qα qvα qvφ r [qi_d qi_θ]`, and
/// a final phase when `FINAL_T` (s) is set (`FINAL_QPOS` its position scale).
fn weights(args: &[f64]) -> Result<Weights, Error> {
    if args.len() < 6 {
        return Err("give at least qpos qθ qα qvα qvφ r".into());
    }
    let (qp, qth, qa, qva, qv, r) = (args[0], args[1], args[2], args[3], args[4], args[5]);
    let final_t: f64 = env_or("FINAL_T", f64::NAN);
    Ok(Weights {
        q: [qp, qp, qth, qa, 0.0, 0.0, qva, qv, qv],
        r: [r, r],
        qi: [*args.get(6).unwrap_or(&0.0), *args.get(7).unwrap_or(&0.0)],
        final_phase: final_t.is_finite().then(|| wip_track::lqr::FinalPhase {
            duration: final_t,
            position_scale: env_or("FINAL_QPOS", 1.0),
        }),
        ..Weights::default()
    })
}

fn main() -> Result<(), Error> {
    let path = std::env::args().nth(1).ok_or("give the plan's path")?;
    let reference = Reference::from_plan(&wip_format::read_plan(path.as_ref())?)?;
    let args = std::env::args()
        .skip(2)
        .map(|s| s.parse::<f64>())
        .collect::<Result<Vec<_>, _>>()?;
    let mut base = Scenario::default();
    // Unsaturated but where a scenario below says otherwise.
    base.plant.saturate = false;
    base.design.weights = weights(&args)?.into();
    for (name, json, n) in SCENARIOS {
        let sc = scenario(&base, json);
        let c = Controller::design(ControllerKind::Tvlqr, &reference, &sc)?;
        let r = run_seeds(&reference, &c, &sc, n)?;
        let w = &r.worst;
        let (xe, re) = (w.states.last().unwrap(), w.reference.last().unwrap());
        let e = wip_track::guidance::pose_errors([xe[0], xe[1], xe[2]], [re[0], re[1], re[2]]);
        print!(
            "[along {:+.2e} lat {:+.2e} head worst {:.2e}] ",
            e.e_d,
            e.e_lat,
            r.summary.worst.final_heading_error.abs()
        );
        println!("{name:10} fell {}/{} at {:?}  final med {:.2e} worst {:.2e} max {:.2e} max|α| {:.3} effort {:.2e}", r.summary.n_fell, n, r.summary.worst.fell_at, r.summary.median.final_position_error, r.summary.worst.final_position_error, r.summary.worst.max_position_error, r.summary.worst.max_abs_alpha, r.summary.worst.control_effort);
    }
    Ok(())
}
