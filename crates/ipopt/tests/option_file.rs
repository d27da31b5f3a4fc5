//! IPOPT reads `./ipopt.opt` by default; the layer turns that off so that a
//! stray file cannot change results. Its own test binary, because it changes
//! the (process-wide) current folder.

use ipopt::{Hs071, Options, SolveStatus};

#[test]
fn a_stray_ipopt_opt_is_ignored_unless_asked_for() {
    let dir = std::env::temp_dir().join(format!("ipopt-opt-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("ipopt.opt");
    std::fs::write(&file, "max_iter 1\n").unwrap();
    std::env::set_current_dir(&dir).unwrap();

    let default = ipopt::solve(&mut Hs071, &Options::new(), None);
    let asked = ipopt::solve(&mut Hs071, &Options::new().option_file(&file), None);
    let _ = std::fs::remove_dir_all(&dir);

    let default = default.unwrap();
    assert_eq!(default.status, SolveStatus::SolveSucceeded);
    assert!(default.iterations > 1);
    let asked = asked.unwrap();
    assert_eq!(asked.status, SolveStatus::MaximumIterationsExceeded);
    assert_eq!(asked.iterations, 1);
}
