//! Scratch: the paper task with the Riccati interior point, for profiling.
use wip_ocp::{FlatOcp, InteriorPoint, Iterate, Ocp, Settings};
use wip_plan::{objective_scale, stage_map, transcribe, Spec, StagewiseNlp};
fn main() {
    let spec = Spec::from_file("examples/paper-4-waypoints.json".as_ref()).unwrap();
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1);
    let t = transcribe(&spec).unwrap();
    let x0 = t.x0.clone();
    let scale = objective_scale(t.objective_value(&x0)).unwrap_or(1.0);
    let map = stage_map(&t);
    let mut ocp = FlatOcp::new(
        StagewiseNlp {
            nlp: t,
            objective_scale: scale,
        },
        map,
    )
    .unwrap();
    let shape = ocp.shape().clone();
    let mut ip = InteriorPoint::new(&shape, Settings::default()).unwrap();
    let start = std::time::Instant::now();
    let mut iters = 0;
    for _ in 0..reps {
        let mut it = Iterate::zeros(&shape);
        ocp.unflatten(&x0, &mut it.w);
        let out = ip.solve(&mut ocp, &mut it);
        iters = out.iterations;
    }
    let per = start.elapsed().as_secs_f64() / reps as f64;
    println!(
        "{iters} iterations, {:.2} ms per solve, {:.3} ms per iteration",
        per * 1e3,
        per * 1e3 / iters as f64
    );
}
