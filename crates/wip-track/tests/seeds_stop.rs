//! A caller's stop flag ends a study of many seeds: a set flag runs no more
//! seeds on any number of threads, an unset one changes nothing.

use std::sync::atomic::AtomicBool;
use wip_track::{run_seeds_parallel, run_seeds_until, Controller, ControllerKind, TrackError};

mod common;
use common::{plan, scenario};

fn noisy() -> wip_track::Scenario {
    scenario(r#"{"torque_noise": 0.005}"#)
}

#[test]
fn a_set_stop_flag_runs_no_further_seed_on_any_number_of_threads() {
    let sc = noisy();
    let c = Controller::design(ControllerKind::Tvlqr, plan(), &sc).unwrap();
    let stop = AtomicBool::new(true);
    for threads in [1, 2] {
        match run_seeds_until(plan(), &c, &sc, 6, threads, &stop) {
            Err(TrackError::Interrupted { seeds }) => assert_eq!(seeds, 6),
            other => panic!("{threads} thread(s): {:?}", other.map(|r| r.summary)),
        }
    }
}

#[test]
fn an_unset_stop_flag_gives_the_uninterrupted_study_bit_for_bit() {
    let sc = noisy();
    let c = Controller::design(ControllerKind::Tvlqr, plan(), &sc).unwrap();
    let stop = AtomicBool::new(false);
    let until = run_seeds_until(plan(), &c, &sc, 6, 2, &stop).unwrap();
    let plain = run_seeds_parallel(plan(), &c, &sc, 6, 1).unwrap();
    let bits = |r: &wip_track::SeedRuns| -> Vec<u64> {
        r.metrics
            .iter()
            .map(|m| m.final_position_error.to_bits())
            .collect()
    };
    assert_eq!(bits(&until), bits(&plain));
}
