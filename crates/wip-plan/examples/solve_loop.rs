use wip_plan::{solve, PlanSettings, Spec};
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let n: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(50);
    let spec = Spec::from_file(std::path::Path::new(&path)).unwrap();
    let settings = PlanSettings::default();
    let t = std::time::Instant::now();
    let mut it = 0;
    for _ in 0..n {
        let p = solve(&spec, &settings, None).unwrap();
        it = p.iterations;
    }
    println!(
        "{:.2} ms/solve, {} it",
        1e3 * t.elapsed().as_secs_f64() / n as f64,
        it
    );
}
