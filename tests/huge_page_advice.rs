//! The `wip` binary's global allocator (`ipopt_kkt::HugePageAllocator`)
//! asks for transparent huge pages on large allocations unless
//! `IPOPT_KKT_NO_HUGE_PAGES` is set: set at all, whatever its value, the
//! same rule as `IPOPT_KKT_NO_SIMD`. `wip doctor` says which applies.

mod common;

/// `wip doctor`'s huge-page line with `IPOPT_KKT_NO_HUGE_PAGES` set to
/// `value` (`None`: not set).
fn doctor_line(value: Option<&str>) -> String {
    let mut command = common::wip();
    command.arg("doctor").env_remove("IPOPT_KKT_NO_HUGE_PAGES");
    if let Some(v) = value {
        command.env("IPOPT_KKT_NO_HUGE_PAGES", v);
    }
    let out = command.output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    text.lines()
        .find(|l| l.starts_with("huge pages: "))
        .unwrap_or_else(|| panic!("no huge-page line in:\n{text}"))
        .to_string()
}

#[test]
fn the_advice_is_on_unless_the_variable_is_set_to_anything() {
    const OFF: &str = "huge pages: off (IPOPT_KKT_NO_HUGE_PAGES is set)";
    let default = doctor_line(None);
    assert_ne!(default, OFF);
    assert!(default.contains("asked for"), "{default}");
    for value in ["1", "0", "", "no"] {
        assert_eq!(
            doctor_line(Some(value)),
            OFF,
            "IPOPT_KKT_NO_HUGE_PAGES={value:?}"
        );
    }
}
