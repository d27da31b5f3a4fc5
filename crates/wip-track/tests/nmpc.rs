//! `nmpc` in closed loop on the paper's task plan (the fixture of
//! `paper_plan.rs`): the plan reproduced on a nominal plant, pushes and
//! mismatch, the budget and its fallbacks, the one-step delay, the plant
//! rate, seeds on threads giving the serial result, and the default budget
//! of iterations giving the same bits on a loaded machine.

use wip_model::Model;
use wip_track::{run_seeds, simulate, Controller, ControllerKind, Scenario};

mod common;
use common::{plan, scenario};

fn run(sc: &Scenario) -> wip_track::Run {
    let c = Controller::design(ControllerKind::Nmpc, plan(), sc).unwrap();
    simulate(plan(), &c, sc, sc.run.seed).unwrap()
}

#[test]
fn on_the_nominal_plant_nmpc_reproduces_the_plan() {
    let sc = scenario(r#"{"controller": "nmpc"}"#);
    let r = run(&sc);
    assert!(!r.metrics.fell);
    assert!(
        r.metrics.final_position_error <= 1e-6,
        "final error {}",
        r.metrics.final_position_error
    );
    // The applied torques are the plan's (an independent reference: the planner's own solve).
    for (k, (u, p)) in r.controls.iter().zip(&plan().controls).enumerate() {
        for j in 0..2 {
            assert!((u[j] - p[j]).abs() < 1e-5, "step {k}: {u:?} vs {p:?}");
        }
    }
    let t = r.timing.as_ref().expect("nmpc records its solves");
    assert_eq!(t.seconds.len(), plan().n_steps());
    assert_eq!(t.counts.fallback_steps, 0);
    // The thread's CPU time of each solve: positive, and not more than its
    // wall-clock time but for the two clocks' disagreement (the scheduler's
    // per-CPU clock against the monotonic one: 30 µs was seen in a VM).
    assert_eq!(t.cpu_seconds.len(), t.seconds.len());
    for (k, (cpu, wall)) in t.cpu_seconds.iter().zip(&t.seconds).enumerate() {
        assert!(
            *cpu > 0.0 && *cpu <= 1.05 * wall + 2e-4,
            "step {k}: CPU {cpu} s, wall {wall} s"
        );
    }
    // The first step too is warm: its problem was solved before the loop
    // (`NmpcRunner::prepare`; cold, it took 5 iterations and IPOPT's set-up).
    assert!(
        t.iterations[0] <= 1,
        "first step: {} iterations",
        t.iterations[0]
    );
    // Warm: a step from the prediction takes few iterations.
    let mut it = t.iterations.clone();
    it.sort_unstable();
    assert!(
        it[it.len() / 2] <= 3,
        "median iterations {}",
        it[it.len() / 2]
    );
}

#[test]
fn the_recorded_run_is_the_applied_torques_replayed_through_the_plant() {
    let sc = scenario(
        r#"{"controller": "nmpc", "plant_scale": {"mb": 1.2, "b": 1.1},
            "pushes": [{"t": 1.0, "d_valpha": 2.0}]}"#,
    );
    let r = run(&sc);
    assert!(!r.metrics.fell);
    let plant = Model::new(sc.plant_params(&plan().params).unwrap()).unwrap();
    // Replay step by step (the push is added to vα at t = 1 s, step 20).
    let mut x = r.states[0];
    for (k, u) in r.controls.iter().enumerate() {
        if k == 20 {
            x[6] += 2.0;
        }
        for (a, b) in x.iter().zip(&r.states[k]) {
            assert!((a - b).abs() < 1e-12, "step {k}");
        }
        x = plant.explicit_step(plan().h, &x, u).unwrap();
    }
    let tau = plan().limits.as_ref().unwrap().bounds.tau_max;
    assert!(r.controls.iter().flatten().all(|u| u.abs() <= tau + 1e-7));
}

#[test]
fn a_push_and_a_mismatch_are_rejected() {
    let push = run(&scenario(
        r#"{"controller": "nmpc", "pushes": [{"t": 1.0, "d_valpha": 2.0}]}"#,
    ));
    assert!(!push.metrics.fell);
    assert!(
        push.metrics.final_position_error <= 1e-3,
        "{}",
        push.metrics.final_position_error
    );
    let mismatch = run(&scenario(
        r#"{"controller": "nmpc", "plant_scale": {"mb": 1.2, "b": 1.1}}"#,
    ));
    assert!(!mismatch.metrics.fell);
    assert!(
        mismatch.metrics.final_position_error <= 5e-3,
        "{}",
        mismatch.metrics.final_position_error
    );
}

#[test]
fn the_arrival_weights_bring_the_robot_onto_the_goal_at_the_plans_end() {
    // Torque noise leaves the robot centimetres off the goal at the plan's
    // end when only the tracking weights pull; the default arrival weights
    // on the plan's final node pull it there (on mismatch + push 2 + noise,
    // 20 seeds, to a worst of 5.7e-3 m from several centimetres).
    let worst = |arrival: &str| {
        let sc = scenario(&format!(
            r#"{{"controller": "nmpc", "plant_scale": {{"mb": 1.2, "b": 1.1}},
                "pushes": [{{"t": 1.0, "d_valpha": 2.0}}], "torque_noise": 0.005, "seeds": 4,
                "nmpc": {{"budget": {{}}{arrival}}}}}"#
        ));
        let c = Controller::design(ControllerKind::Nmpc, plan(), &sc).unwrap();
        let r = run_seeds(plan(), &c, &sc, 4).unwrap();
        let s = r.summary;
        assert_eq!(s.n_fell, 0, "{arrival}");
        s.worst.final_position_error
    };
    let pulled = worst("");
    let plain = worst(r#", "weights": {"arrival": [0, 0, 0, 0, 0, 0, 0, 0, 0]}"#);
    assert!(pulled <= 1e-2, "worst final error {pulled} m");
    assert!(
        pulled < 0.5 * plain,
        "with arrival weights {pulled} m, without {plain} m"
    );
}

#[test]
fn with_adapt_the_horizon_predicts_with_the_estimated_robot() {
    // The adaptive observer estimates factors on mb and b; the horizon and
    // the delay's prediction then use that robot. Before, nmpc read only the
    // observer's torque bias and the factors changed nothing. Measured: 1.8e-3
    // → 8.1e-4 m without delay, 1.2e-2 → 5.1e-3 m with it.
    for delay in ["none", "one-step"] {
        let error = |observer: &str| {
            let r = run(&scenario(&format!(
                r#"{{"controller": "nmpc", "plant_scale": {{"mb": 1.2, "b": 1.1}},
                    "nmpc": {{"delay": "{delay}", "observer": {observer}}}}}"#
            )));
            assert!(!r.metrics.fell, "{delay}, {observer}");
            r.metrics.final_position_error
        };
        let plain = error(r#"{"time_constant": 0.1}"#);
        let adapted = error(r#"{"time_constant": 0.1, "adapt": true}"#);
        assert!(
            adapted < 0.6 * plain,
            "delay {delay}: adapted {adapted} m against {plain} m with the torque bias alone"
        );
    }
}

#[test]
fn a_budget_too_small_falls_back_counts_and_never_crashes() {
    // One iteration cannot follow a push: the steps after it fall back.
    let sc = scenario(
        r#"{"controller": "nmpc", "pushes": [{"t": 1.0, "d_valpha": 1.0}],
            "nmpc": {"budget": {"iterations": 1}}}"#,
    );
    let r = run(&sc);
    let t = r.timing.as_ref().unwrap();
    assert!(t.counts.fallback_steps > 0, "{t:?}");
    assert_eq!(t.seconds.len(), t.iterations.len());
    // Stopped iterates that keep the dynamics are applied (the real-time
    // iteration), the others fall back; both are steps out of budget.
    assert!(
        t.counts.approximate_steps > 0 && t.counts.approximate_steps <= t.counts.fallback_steps,
        "{t:?}"
    );
    assert!(!r.metrics.fell);
    // A wall-time budget nothing fits in: every step falls back, to tvlqr
    // after the hold; still a run, counted.
    let sc = scenario(r#"{"controller": "nmpc", "nmpc": {"budget": {"seconds": 1e-9}}}"#);
    let r = run(&sc);
    let t = r.timing.as_ref().unwrap();
    assert_eq!(t.counts.fallback_steps, plan().n_steps());
    assert!(t.tvlqr_steps > 0);
    // Nominal, tvlqr tracks the plan: the fallback holds the robot up.
    assert!(!r.metrics.fell);
    // So it does on a plant of 10 substeps at the plan's rate: its gains are
    // designed on the horizon's 10 steps a period (with gains of one plan
    // step, as `design_substeps: 1` gives plain tvlqr, the robot fell).
    let sc = scenario(
        r#"{"controller": "nmpc", "substeps": 10, "nmpc": {"budget": {"seconds": 1e-9}}}"#,
    );
    let r = run(&sc);
    assert_eq!(r.timing.as_ref().unwrap().tvlqr_steps, plan().n_steps());
    assert!(!r.metrics.fell, "{:?}", r.metrics);
}

#[test]
fn with_a_one_step_delay_a_push_of_2_is_caught_by_the_stopped_iterates() {
    // The first solve after the push needs about 110 iterations; within 25
    // the iterates of the next steps keep the dynamics only to 0.08–0.17,
    // and tvlqr's fallback falls from there. Applying them (the real-time
    // iteration) keeps the robot up until a solve converges again.
    let r = run(&scenario(
        r#"{"controller": "nmpc", "pushes": [{"t": 1.0, "d_valpha": 2.0}],
            "nmpc": {"delay": "one-step"}}"#,
    ));
    let t = r.timing.as_ref().unwrap();
    assert!(!r.metrics.fell, "{t:?}");
    assert!(t.counts.approximate_steps > 0, "{t:?}");
    assert!(
        r.metrics.final_position_error < 1e-6,
        "{}",
        r.metrics.final_position_error
    );
}

#[test]
fn with_a_one_step_delay_and_at_the_plant_rate_it_tracks() {
    let delayed = run(&scenario(
        r#"{"controller": "nmpc", "pushes": [{"t": 1.0, "d_valpha": 1.0}],
            "nmpc": {"delay": "one-step"}}"#,
    ));
    assert!(!delayed.metrics.fell);
    assert!(
        delayed.metrics.final_position_error < 1e-2,
        "{}",
        delayed.metrics.final_position_error
    );
    let fast = run(&scenario(
        r#"{"controller": "nmpc", "substeps": 5, "controller_rate": "plant",
            "nmpc": {"horizon": 0.5}}"#,
    ));
    assert!(!fast.metrics.fell);
    assert!(
        fast.metrics.final_position_error < 1e-3,
        "{}",
        fast.metrics.final_position_error
    );
    // One solve per plant step.
    assert_eq!(
        fast.timing.as_ref().unwrap().seconds.len(),
        5 * plan().n_steps()
    );
}

#[test]
fn seeds_on_threads_give_the_serial_result() {
    let json = |threads: usize| {
        format!(
            r#"{{"controller": "nmpc", "torque_noise": 0.003, "seeds": 4,
                "nmpc": {{"horizon": 1.0, "threads": {threads}}}}}"#
        )
    };
    let serial = scenario(&json(1));
    let parallel = scenario(&json(3));
    let c = Controller::design(ControllerKind::Nmpc, plan(), &serial).unwrap();
    let a = run_seeds(plan(), &c, &serial, 4).unwrap();
    let c = Controller::design(ControllerKind::Nmpc, plan(), &parallel).unwrap();
    let b = run_seeds(plan(), &c, &parallel, 4).unwrap();
    assert_eq!(a.metrics, b.metrics);
    assert_eq!(a.summary, b.summary);
    assert_eq!(a.worst.states, b.worst.states);
    let (ta, tb) = (a.timing.unwrap(), b.timing.unwrap());
    assert_eq!(ta.steps, 4 * plan().n_steps());
    assert_eq!(ta.steps, tb.steps);
    assert_eq!(ta.step_iterations, tb.step_iterations);
    assert_eq!(ta.fallback_steps, tb.fallback_steps);
    assert_eq!(
        ta.histogram.counts.iter().sum::<usize>(),
        ta.steps,
        "every step is binned"
    );
}

#[test]
fn at_the_plans_rate_on_a_finer_plant_the_horizon_steps_with_the_plant() {
    // Five plant steps of 0.01 s per control period of 0.05 s: by default
    // the horizon predicts with the plant's steps (the torque held over
    // them) and the robot ends on the goal; with one model step per period
    // it predicts a coarser robot and ends centimetres off (at 10 plant
    // steps a period it fell).
    let finer = |nmpc: &str| {
        run(&scenario(&format!(
            r#"{{"controller": "nmpc", "substeps": 5, "controller_rate": "plan",
                "nmpc": {{"budget": {{}}{nmpc}}}}}"#
        )))
    };
    let plant_steps = finer("");
    assert!(!plant_steps.metrics.fell);
    assert!(
        plant_steps.metrics.final_position_error <= 1e-6,
        "{}",
        plant_steps.metrics.final_position_error
    );
    let t = plant_steps.timing.as_ref().unwrap();
    assert_eq!(t.seconds.len(), plan().n_steps(), "one solve per period");
    assert_eq!(t.counts.fallback_steps, 0);
    let coarse = finer(r#", "substeps": 1"#);
    assert!(
        coarse.metrics.fell || coarse.metrics.final_position_error > 1e-3,
        "one model step per period: {}",
        coarse.metrics.final_position_error
    );
}

#[test]
fn the_default_horizon_is_two_seconds_of_at_most_200_model_steps() {
    let design =
        |json: &str| match Controller::design(ControllerKind::Nmpc, plan(), &scenario(json)) {
            Ok(Controller::Nmpc(d)) => (d.horizon.n_steps, d.horizon.substeps),
            _ => panic!("{json}: not an nmpc design"),
        };
    // 20 Hz: 2 s = 40 periods of one model step.
    assert_eq!(design(r#"{"controller": "nmpc"}"#), (40, 1));
    // 20 Hz on a plant of 10 substeps: 20 periods of 10 model steps (1 s).
    assert_eq!(
        design(r#"{"controller": "nmpc", "substeps": 10}"#),
        (20, 10)
    );
    // At the plant's rate the default grid is coarse after 0.25 s (one
    // model step per plan step), so 2 s fits: 200 Hz, 400 periods in
    // 50 + 1 + 35 model steps; 100 Hz, 200 periods in 25 + 1 + 35.
    let model_steps =
        |json: &str| match Controller::design(ControllerKind::Nmpc, plan(), &scenario(json)) {
            Ok(Controller::Nmpc(d)) => wip_plan::Horizon::new(d.horizon.clone())
                .unwrap()
                .model_steps(),
            _ => panic!("{json}: not an nmpc design"),
        };
    let at_200 = r#"{"controller": "nmpc", "substeps": 10, "controller_rate": "plant"}"#;
    assert_eq!(design(at_200), (400, 1));
    assert_eq!(model_steps(at_200), 86);
    let at_100 = r#"{"controller": "nmpc", "substeps": 5, "controller_rate": "plant"}"#;
    assert_eq!(design(at_100), (200, 1));
    assert_eq!(model_steps(at_100), 61);
    // All of it fine, 200 Hz: 200 periods of one step (1 s); 100 Hz, 2 s = 200 steps.
    assert_eq!(
        design(
            r#"{"controller": "nmpc", "substeps": 10, "controller_rate": "plant", "nmpc": {"fine_horizon": null}}"#
        ),
        (200, 1)
    );
    assert_eq!(
        model_steps(
            r#"{"controller": "nmpc", "substeps": 5, "controller_rate": "plant", "nmpc": {"fine_horizon": null}}"#
        ),
        200
    );
    // At the plan's rate the default is all fine.
    assert_eq!(
        model_steps(r#"{"controller": "nmpc", "substeps": 10}"#),
        200
    );
    // A horizon given is kept, and so is one period of many model steps.
    assert_eq!(
        design(
            r#"{"controller": "nmpc", "substeps": 10, "controller_rate": "plant", "nmpc": {"horizon": 2}}"#
        ),
        (400, 1)
    );
    assert_eq!(
        design(r#"{"controller": "nmpc", "nmpc": {"substeps": 500}}"#),
        (1, 500)
    );
}

#[test]
fn bad_nmpc_settings_name_the_field() {
    for (json, field) in [
        (r#"{"nmpc": {"horizon": 0}}"#, "nmpc.horizon"),
        (r#"{"nmpc": {"tol": 2}}"#, "nmpc.tol"),
        (
            r#"{"nmpc": {"observer": {"time_constant": -1}}}"#,
            "nmpc.observer.time_constant",
        ),
        (r#"{"nmpc": {"threads": 100000}}"#, "nmpc.threads"),
        (r#"{"nmpc": {"substeps": 0}}"#, "nmpc.substeps"),
        (r#"{"nmpc": {"fine_horizon": -0.1}}"#, "nmpc.fine_horizon"),
    ] {
        let e = Scenario::from_json_str(json).unwrap_err().to_string();
        assert!(e.contains(field), "{json}: {e}");
    }
    // A horizon longer than the design allows is refused at design time.
    let sc = scenario(r#"{"controller": "nmpc", "nmpc": {"horizon": 1000}}"#);
    let e = Controller::design(ControllerKind::Nmpc, plan(), &sc)
        .unwrap_err()
        .to_string();
    assert!(e.contains("nmpc.horizon"), "{e}");
    // One shorter than a control period (0.05 s here) was one step long.
    let sc = scenario(r#"{"controller": "nmpc", "nmpc": {"horizon": 0.02}}"#);
    let e = Controller::design(ControllerKind::Nmpc, plan(), &sc)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("nmpc.horizon") && e.contains("shorter than one control period"),
        "{e}"
    );
    let sc = scenario(r#"{"controller": "nmpc", "nmpc": {"horizon": 0.03}}"#);
    assert!(Controller::design(ControllerKind::Nmpc, plan(), &sc).is_ok());
}

#[test]
fn the_default_budget_is_iterations_only_and_a_wall_clock_is_asked_for() {
    let design = |json: &str| {
        let sc = scenario(json);
        match Controller::design(ControllerKind::Nmpc, plan(), &sc).unwrap() {
            Controller::Nmpc(d) => d,
            _ => unreachable!("nmpc designs an nmpc controller"),
        }
    };
    // By default: 25 iterations, no wall clock, and the record says so.
    let d = design(r#"{"controller": "nmpc"}"#);
    let b = d.budget();
    assert_eq!(
        (b.iterations, b.seconds, b.first_iteration_deadline),
        (25, None, None)
    );
    let r = d.record().budget;
    assert_eq!(
        (
            r.iterations,
            r.wall_clock_seconds,
            r.first_iteration_seconds
        ),
        (25, None, None)
    );
    // A share of the period: 40 % of it, a first iteration allowed to 75 %.
    let d = design(r#"{"controller": "nmpc", "nmpc": {"budget": {"period_share": 0.4}}}"#);
    let (b, period) = (d.budget(), d.period);
    assert_eq!(period, plan().h);
    assert!((b.seconds.unwrap() - 0.4 * period).abs() < 1e-15, "{b:?}");
    let deadline = b.first_iteration_deadline.unwrap();
    assert!((deadline - 0.75 * period).abs() < 1e-15, "{deadline} s");
    assert_eq!(d.record().budget.wall_clock_seconds, b.seconds);
    // At the plant rate the period is the plant's step.
    let d = design(
        r#"{"controller": "nmpc", "substeps": 5, "controller_rate": "plant",
            "nmpc": {"horizon": 1.0, "budget": {"period_share": 0.4}}}"#,
    );
    assert!((d.period - plan().h / 5.0).abs() < 1e-15);
    assert!((d.budget().seconds.unwrap() - 0.4 * d.period).abs() < 1e-15);
    // An explicit wall time is a hard limit, for the first iteration too.
    let b =
        design(r#"{"controller": "nmpc", "nmpc": {"budget": {"iterations": 3, "seconds": 0.5}}}"#)
            .budget();
    assert_eq!(
        (b.iterations, b.seconds, b.first_iteration_deadline),
        (3, Some(0.5), None)
    );
    // Not both.
    match Scenario::from_json_str(r#"{"nmpc": {"budget": {"seconds": 0.5, "period_share": 0.4}}}"#)
    {
        Err(wip_track::TrackError::Scenario { field, .. }) => {
            assert_eq!(field, "nmpc.budget.period_share")
        }
        other => panic!("{other:?}"),
    }
}

/// The first half second of the paper's plan: a short run for the load test.
fn first_half_second() -> wip_track::Reference {
    let mut r = plan().clone();
    r.states.truncate(11);
    r.controls.truncate(10);
    r
}

/// The default budget is iterations only: the same run gives the same bits
/// while another thread keeps a core busy. At 400 Hz (a control period of
/// 2.5 ms) a wall-clock budget of 40 % of the period (`"period_share":
/// 0.4`, once the default) stops solves where the load says, and the bits
/// differ from run to run.
#[test]
fn an_nmpc_run_gives_the_same_bits_on_a_busy_machine() {
    use std::sync::atomic::{AtomicBool, Ordering};
    let reference = first_half_second();
    let sc = scenario(
        r#"{"controller": "nmpc", "substeps": 20, "controller_rate": "plant",
            "pushes": [{"t": 0.2, "d_valpha": 1.5}], "torque_noise": 0.002,
            "nmpc": {"horizon": 0.1, "threads": 1}}"#,
    );
    let c = Controller::design(ControllerKind::Nmpc, &reference, &sc).unwrap();
    let bits = |r: &wip_track::Run| -> Vec<u64> {
        r.states
            .iter()
            .flatten()
            .chain(r.controls.iter().flatten())
            .map(|v| v.to_bits())
            .collect()
    };
    let alone = simulate(&reference, &c, &sc, 7).unwrap();
    let stop = AtomicBool::new(false);
    let loaded = std::thread::scope(|s| {
        {
            s.spawn(|| {
                let mut x = 0u64;
                while !stop.load(Ordering::Relaxed) {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
            });
        }
        let r = simulate(&reference, &c, &sc, 7).unwrap();
        stop.store(true, Ordering::Relaxed);
        r
    });
    assert_eq!(bits(&alone), bits(&loaded), "the load changed the run");
    let (a, b) = (alone.timing.unwrap(), loaded.timing.unwrap());
    assert_eq!(a.iterations, b.iterations);
    assert_eq!(a.counts.fallback_steps, b.counts.fallback_steps);
}

#[test]
fn a_coarse_tail_predicts_on_the_plans_nodes_with_fewer_model_steps() {
    // 100 Hz at the plant's rate, a push of 2 rad/s, no time budget: with
    // 0.25 s fine the 1 s horizon is 25 + 1 + 15 model steps instead of
    // 100, every solve converges, and the robot arrives within 0.1 mm
    // (2.6e-5 m measured; 8.8e-7 m with the whole horizon fine: the coarse
    // steps predict the plant's fine ones less well).
    let json = |fine: &str| {
        format!(
            r#"{{"controller": "nmpc", "substeps": 5, "controller_rate": "plant",
                "pushes": [{{"t": 1.0, "d_valpha": 2.0}}],
                "nmpc": {{"horizon": 1, "fine_horizon": {fine}}}}}"#
        )
    };
    let horizon = |sc: &Scenario| match Controller::design(ControllerKind::Nmpc, plan(), sc) {
        Ok(Controller::Nmpc(d)) => wip_plan::Horizon::new(d.horizon.clone()).unwrap(),
        _ => panic!("not an nmpc design"),
    };
    let (tailed, fine) = (scenario(&json("0.25")), scenario(&json("null")));
    assert_eq!(horizon(&tailed).model_steps(), 41);
    assert_eq!(horizon(&fine).model_steps(), 100);
    // The coarse nodes are the plan's (every fifth plant step from the start).
    let h = horizon(&tailed);
    assert!(
        h.node_offsets()[26..].iter().all(|t| t % 5 == 0),
        "{:?}",
        h.node_offsets()
    );
    let (a, b) = (run(&tailed), run(&fine));
    assert!(!a.metrics.fell && !b.metrics.fell);
    let t = a.timing.as_ref().unwrap();
    assert_eq!(
        t.seconds.len(),
        5 * plan().n_steps(),
        "one solve per plant step"
    );
    assert_eq!(t.counts.fallback_steps, 0);
    assert!(
        a.metrics.final_position_error <= 1e-4,
        "{}",
        a.metrics.final_position_error
    );
    // The push is caught as with the whole horizon fine (within 50 %).
    assert!(
        a.metrics.max_position_error <= 1.5 * b.metrics.max_position_error,
        "{} against {}",
        a.metrics.max_position_error,
        b.metrics.max_position_error
    );
    // At the plan's rate with one model step a period both grids are one.
    let plain = scenario(r#"{"controller": "nmpc", "nmpc": {"fine_horizon": 0.25}}"#);
    assert_eq!(horizon(&plain).model_steps(), 40);
    assert!(horizon(&plain)
        .node_offsets()
        .windows(2)
        .all(|w| w[1] - w[0] == 1));
}

/// nmpc may use the actuator, not only the plan's margin: with the
/// scenario's `tau_max` of 0.3 N m on a plan bounded at 0.1 N m, a push of
/// 4 rad/s is caught with torques past 0.1 N m (before, the horizon kept to
/// the smaller of the two); without it, to the plan's bound. A wheel-rate
/// limit reaches the horizon too, and the record says both.
#[test]
fn nmpc_bounds_its_horizon_by_the_actuator_where_the_scenario_gives_it() {
    let run_with = |extra: &str| {
        let sc = scenario(&format!(
            r#"{{"controller": "nmpc", "pushes": [{{"t": 1.0, "d_valpha": 4.0}}]{extra}}}"#
        ));
        let c = Controller::design(ControllerKind::Nmpc, plan(), &sc).unwrap();
        let Controller::Nmpc(d) = &c else {
            unreachable!("nmpc designs an nmpc controller")
        };
        let record = d.record();
        (simulate(plan(), &c, &sc, 0).unwrap(), record)
    };
    let (planned, record) = run_with("");
    assert_eq!(record.bounds.tau_max, 0.1);
    assert!(!planned.metrics.fell);
    assert!(
        planned.metrics.max_abs_torque <= 0.1 + 1e-7,
        "{:?}",
        planned.metrics
    );
    let (actuator, record) = run_with(r#", "tau_max": 0.3"#);
    assert_eq!((record.bounds.tau_max, record.wheel_rate_max), (0.3, None));
    assert!(!actuator.metrics.fell);
    assert!(
        actuator.metrics.max_abs_torque > 0.15,
        "{:?}",
        actuator.metrics
    );
    assert!(actuator.metrics.max_abs_torque <= 0.3 + 1e-7);
    assert_eq!(actuator.metrics.steps_over_torque_limit, 0);
    assert!(
        actuator.metrics.max_position_error < planned.metrics.max_position_error,
        "{} against {}",
        actuator.metrics.max_position_error,
        planned.metrics.max_position_error
    );
    // The wheel-rate limit goes to the horizon problem (which keeps to it:
    // wip-plan's horizon tests) and into the record.
    let sc = scenario(r#"{"controller": "nmpc", "wheel_rate_max": 40}"#);
    match Controller::design(ControllerKind::Nmpc, plan(), &sc).unwrap() {
        Controller::Nmpc(d) => {
            assert_eq!(d.horizon.wheel_rate_max, Some(40.0));
            assert_eq!(d.record().wheel_rate_max, Some(40.0));
            assert_eq!(
                d.record().bounds.v_max,
                50.0,
                "the tilt rate keeps the plan's"
            );
        }
        _ => unreachable!("nmpc designs an nmpc controller"),
    }
}

/// The Riccati interior point solves the same horizon NLP as IPOPT: over
/// a closed loop with a push, a mismatched plant and torque noise, every
/// applied torque agrees to the solvers' tolerance.
#[test]
fn the_riccati_horizon_solver_applies_ipopts_torques() {
    let body = r#""controller": "nmpc", "plant_scale": {"mb": 1.1},
        "pushes": [{"t": 2.0, "d_valpha": 1.0}], "torque_noise": 0.002"#;
    let ipopt = run(&scenario(&format!("{{{body}}}")));
    let riccati = run(&scenario(&format!(
        r#"{{{body}, "nmpc": {{"solver": "riccati"}}}}"#
    )));
    assert!(!ipopt.metrics.fell && !riccati.metrics.fell);
    assert_eq!(ipopt.controls.len(), riccati.controls.len());
    let worst = ipopt
        .controls
        .iter()
        .zip(&riccati.controls)
        .map(|(a, b)| (a[0] - b[0]).abs().max((a[1] - b[1]).abs()))
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "the torques differ by up to {worst:e} N m");
}

/// Held torques (several model steps a control period) are refused for the
/// Riccati solver at design time, naming the setting.
#[test]
fn the_riccati_horizon_solver_refuses_substeps() {
    let sc = scenario(r#"{"controller": "nmpc", "nmpc": {"solver": "riccati", "substeps": 2}}"#);
    match Controller::design(ControllerKind::Nmpc, plan(), &sc) {
        Err(wip_track::TrackError::Scenario { field, .. }) => assert_eq!(field, "nmpc.solver"),
        other => panic!("expected a scenario error, got {:?}", other.map(|_| ())),
    }
}

/// The Riccati solver reads no clock: a wall-clock budget is refused, naming it.
#[test]
fn the_riccati_horizon_solver_refuses_a_wall_clock_budget() {
    let sc =
        r#"{"controller": "nmpc", "nmpc": {"solver": "riccati", "budget": {"seconds": 0.01}}}"#;
    match wip_track::Scenario::from_json_str(sc) {
        Err(wip_track::TrackError::Scenario { field, .. }) => {
            assert_eq!(field, "nmpc.budget.seconds")
        }
        other => panic!("expected a scenario error, got {:?}", other.map(|_| ())),
    }
}
