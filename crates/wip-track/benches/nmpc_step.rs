//! One warm `nmpc` step (the horizon problem solved from a measurement near
//! the previous solution's prediction) at horizons of 20, 40, 100 and 200
//! steps of 0.05 s, along the paper's plan: IPOPT with each linear solver,
//! and the Riccati interior point of `wip-ocp`.
//!
//! Each iteration is one step of a closed loop on the nominal plan: the
//! measured state is the plan's, perturbed by ±0.01 rad/s on the tilt rate
//! (alternating), so that every solve has work to do; the warm start is the
//! previous step's solution, shifted. At the plan's end the loop starts over
//! (one cold solve in 160, done outside the timing).
//!
//! A second group times the same step at 100 Hz (a 1 s horizon of 0.01 s
//! periods, the plan interpolated between its nodes) with the whole
//! horizon fine (100 model steps) and coarse after 0.25 s (41 model
//! steps, `nmpc.fine_horizon`, the default at the plant's rate).
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use wip_plan::{CoarseTail, Horizon, HorizonSolver, HorizonSpec, LinearSolverKind, StepBudget};
use wip_track::nmpc::NmpcSettings;
use wip_track::Reference;

fn plan() -> Reference {
    let text = include_str!("../tests/data/paper-plan.json");
    let plan: wip_format::Plan =
        wip_format::Document::from_json_str(text, "paper-plan.json").unwrap();
    Reference::from_plan(&plan).unwrap()
}

fn window(r: &Reference, k: usize, n: usize) -> (Vec<[f64; 9]>, Vec<[f64; 2]>) {
    let states = (0..=n).map(|j| r.state_between(k + j, 0.0)).collect();
    let controls = (0..n)
        .map(|j| r.controls.get(k + j).copied().unwrap_or([0.0; 2]))
        .collect();
    (states, controls)
}

fn benches(c: &mut Criterion) {
    // As in the `wip` binary: IPOPT reads the solving thread's CPU clock.
    ipopt::use_thread_cpu_clock().expect("libipopt's getrusage is rebound");
    let r = plan();
    let settings = NmpcSettings::default();
    let weights = settings
        .weights
        .resolve(&wip_track::RobotScale::of_reference(&r));
    let mut group = c.benchmark_group("nmpc warm step");
    group.sample_size(30);
    // The budget's iterations, and one iteration a step (a real-time iteration).
    let full = settings.budget.iterations;
    let solvers = [
        (
            "builtin",
            HorizonSolver::Ipopt,
            LinearSolverKind::Builtin,
            full,
        ),
        ("mumps", HorizonSolver::Ipopt, LinearSolverKind::Mumps, full),
        (
            "riccati",
            HorizonSolver::Riccati,
            LinearSolverKind::Builtin,
            full,
        ),
        (
            "riccati, 1 iteration",
            HorizonSolver::Riccati,
            LinearSolverKind::Builtin,
            1,
        ),
    ];
    for (name, solver, linear_solver, iterations) in solvers {
        for n in [20usize, 40, 100, 200] {
            let mut spec = HorizonSpec::new(r.params, r.h, n);
            spec.bounds = r.limits.as_ref().unwrap().bounds;
            spec.q = weights.q;
            spec.r = weights.r;
            spec.q_terminal = weights.terminal;
            spec.q_arrival = weights.arrival;
            spec.linear_solver = linear_solver;
            spec.solver = solver;
            let mut h = Horizon::new(spec).unwrap();
            let budget = StepBudget {
                iterations,
                seconds: None,
                first_iteration_deadline: None,
            };
            let mut k = 0usize;
            let (s, u) = window(&r, 0, n);
            h.solve(&r.states[0], &s, &u, budget);
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, &n| {
                b.iter(|| {
                    k += 1;
                    if k >= r.n_steps() {
                        k = 0;
                        h.reset();
                    }
                    let mut x = r.states[k];
                    x[6] += if k.is_multiple_of(2) { 0.01 } else { -0.01 };
                    let (s, u) = window(&r, k, n);
                    black_box(h.solve(&x, &s, &u, budget))
                })
            });
        }
    }
    group.finish();
    real_time_phases(c, &r, &weights);

    // 100 Hz: five periods per plan step.
    let mut group = c.benchmark_group("nmpc warm step at 100 Hz, 1 s");
    group.sample_size(30);
    let (per, n) = (5usize, 100usize);
    for (tail, solver) in [None, Some(25)]
        .into_iter()
        .flat_map(|t| [(t, HorizonSolver::Ipopt), (t, HorizonSolver::Riccati)])
    {
        let mut spec = HorizonSpec::new(r.params, r.h / per as f64, n);
        spec.bounds = r.limits.as_ref().unwrap().bounds;
        spec.q = weights.q;
        spec.r = weights.r;
        spec.q_terminal = weights.terminal;
        spec.q_arrival = weights.arrival;
        spec.solver = solver;
        spec.coarse_tail = tail.map(|f| CoarseTail {
            fine_periods: f,
            stride: per,
        });
        let mut h = Horizon::new(spec).unwrap();
        let budget = StepBudget {
            iterations: settings.budget.iterations,
            seconds: None,
            first_iteration_deadline: None,
        };
        // The plan at period `c`, its goal held after its end.
        let at = |c: usize| r.state_between(c / per, (c % per) as f64 / per as f64);
        let reference = |h: &Horizon, c0: usize| {
            let s: Vec<[f64; 9]> = h.node_offsets().iter().map(|&t| at(c0 + t)).collect();
            let u: Vec<[f64; 2]> = h
                .torque_periods()
                .iter()
                .map(|&t| r.controls.get((c0 + t) / per).copied().unwrap_or([0.0; 2]))
                .collect();
            (s, u)
        };
        let (s, u) = reference(&h, 0);
        h.solve(&r.states[0], &s, &u, budget);
        let mut c0 = 0usize;
        let solver_name = match solver {
            HorizonSolver::Ipopt => "builtin",
            HorizonSolver::Riccati => "riccati",
        };
        let name = match tail {
            None => format!("{solver_name}, all fine (100 model steps)"),
            Some(_) => format!(
                "{solver_name}, 0.25 s fine ({} model steps)",
                h.model_steps()
            ),
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                c0 += 1;
                if c0 >= per * r.n_steps() {
                    c0 = 0;
                    h.reset();
                }
                h.set_start_period(c0);
                let mut x = at(c0);
                x[6] += if c0.is_multiple_of(2) { 0.01 } else { -0.01 };
                let (s, u) = reference(&h, c0);
                black_box(h.solve(&x, &s, &u, budget))
            })
        });
    }
    group.finish();
}

/// The phases of a real-time iteration (`wip_ocp::RealTime`) on the
/// 40-node horizon's own NLP at the plan's start, the measured tilt rate
/// moved by ±0.01 rad/s each time: the preparation (linearise and factorise
/// along the guess), the feedback (the measured state in, the torque out),
/// and a whole iteration (both and the step's update).
fn real_time_phases(c: &mut Criterion, r: &Reference, weights: &wip_track::nmpc::NmpcWeights) {
    use wip_ocp::{FlatOcp, InteriorPoint, Iterate, Ocp, RealTime, Settings};
    let n = 40;
    let mut spec = HorizonSpec::new(r.params, r.h, n);
    spec.bounds = r.limits.as_ref().unwrap().bounds;
    spec.q = weights.q;
    spec.r = weights.r;
    spec.q_terminal = weights.terminal;
    spec.q_arrival = weights.arrival;
    spec.solver = HorizonSolver::Riccati;
    let mut h = Horizon::new(spec).unwrap();
    let (s, u) = window(r, 0, n);
    h.solve(&r.states[0], &s, &u, StepBudget::default());
    let nlp = h.transcription().clone();
    let map = wip_plan::stage_map(&nlp);
    let mut ocp = FlatOcp::new(
        wip_plan::StagewiseNlp {
            nlp,
            objective_scale: 1.0,
        },
        map,
    )
    .unwrap();
    let shape = ocp.shape().clone();
    let mut it = Iterate::zeros(&shape);
    ocp.unflatten(&ocp.nlp().nlp.x0.clone(), &mut it.w);
    InteriorPoint::new(&shape, Settings::default())
        .unwrap()
        .solve(&mut ocp, &mut it);
    let mut rt = RealTime::new(&shape, Settings::default(), 1e-6).unwrap();
    rt.start(&mut ocp, &mut it).unwrap();
    let mut group = c.benchmark_group("nmpc real-time iteration, 40 nodes");
    group.sample_size(30);
    let mut k = 0usize;
    let mut measured = move || {
        k += 1;
        let mut x = r.states[0];
        x[6] += if k.is_multiple_of(2) { 0.01 } else { -0.01 };
        x
    };
    let mut torque = [0.0; 2];
    group.bench_function("preparation", |b| {
        b.iter(|| rt.prepare(&mut ocp, &it).unwrap())
    });
    group.bench_function("feedback", |b| {
        b.iter(|| {
            let x = measured();
            rt.feedback(&x, &it, &mut torque);
            black_box(torque)
        })
    });
    group.bench_function("whole iteration", |b| {
        b.iter(|| {
            rt.prepare(&mut ocp, &it).unwrap();
            let x = measured();
            rt.feedback(&x, &it, &mut torque);
            black_box(rt.finish(&mut it))
        })
    });
    group.finish();
}

criterion_group!(nmpc, benches);
criterion_main!(nmpc);
