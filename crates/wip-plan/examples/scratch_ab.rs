use wip_plan::{Formulation, PlanSettings, Spec};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let spec = Spec::from_file(std::path::Path::new(&path)).unwrap();
    for model in [Formulation::Explicit, Formulation::Implicit] {
        let mut t = Vec::new();
        let mut last = None;
        for _ in 0..7 {
            let settings = PlanSettings {
                model: Some(model),
                ..Default::default()
            };
            let before = ipopt_kkt::thread_statistics();
            let s = std::time::Instant::now();
            let plan = wip_plan::solve(&spec, &settings, None).unwrap();
            t.push(s.elapsed().as_secs_f64() * 1e3);
            let after = ipopt_kkt::thread_statistics();
            last = Some((
                plan.iterations,
                plan.objective,
                after.factorizations - before.factorizations,
                after.solves - before.solves,
                (after.factorization_time + after.solve_time
                    - before.factorization_time
                    - before.solve_time)
                    .as_secs_f64()
                    * 1e3,
            ));
        }
        t.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!("{model:?} median {:.2} ms {:?}", t[3], last.unwrap());
    }
}
