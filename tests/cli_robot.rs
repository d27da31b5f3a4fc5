//! `wip robot`: the parameters of a robot from its shapes. The lab robot's
//! params file in `examples/lab/` is what the command makes of its geometry;
//! flags give the same robot as the file; bad shapes are named.

mod common;

use common::{assert_bad_input, example, scratch, stderr, wip};
use wip_model::Params;

fn robot(args: &[&str]) -> std::process::Output {
    wip().arg("robot").args(args).output().unwrap()
}

fn params_of(out: &std::process::Output) -> Params {
    assert!(out.status.success(), "{}", stderr(out));
    Params::from_json_str(&String::from_utf8_lossy(&out.stdout)).unwrap()
}

#[test]
fn the_lab_robots_params_file_is_what_wip_robot_makes_of_its_geometry() {
    let geometry = example("lab/robot-geometry.json");
    let made = params_of(&robot(&[geometry.to_str().unwrap()]));
    let shipped =
        Params::from_json_str(&std::fs::read_to_string(example("lab/robot.json")).unwrap())
            .unwrap();
    assert_eq!(made, shipped);
    // By hand: 0.5 kg discs of radius 0.08 m, 0.03 m wide; a 4 kg box
    // 0.12 × 0.26 × 0.5 m with its centre of mass 0.25 m above the axle.
    assert_eq!(
        (made.rw, made.dw, made.mw, made.mb, made.b),
        (0.08, 0.15, 0.5, 4.0, 0.25)
    );
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b;
    assert!(close(made.i_wyy, 0.5 * 0.5 * 0.08 * 0.08));
    assert!(close(made.i_wzz, 0.5 * (3.0 * 0.0064 + 0.0009) / 12.0));
    assert!(close(made.i_bxx, 4.0 * (0.0676 + 0.25) / 12.0));
    assert!(close(made.i_byy, 4.0 * (0.0144 + 0.25) / 12.0));
    assert!(close(made.i_bzz, 4.0 * (0.0144 + 0.0676) / 12.0));
    // The same robot from flags alone, and a flag over the file's value.
    let flags = robot(&[
        "--wheel-shape",
        "disc",
        "--wheel-radius",
        "0.08",
        "--wheel-mass",
        "0.5",
        "--wheel-width",
        "0.03",
        "--half-track",
        "0.15",
        "--body-shape",
        "box",
        "--body-mass",
        "4",
        "--com-height",
        "0.25",
        "--body-depth",
        "0.12",
        "--body-width",
        "0.26",
        "--body-height",
        "0.5",
    ]);
    assert_eq!(params_of(&flags), made);
    let heavier = params_of(&robot(&[geometry.to_str().unwrap(), "--body-mass", "5"]));
    assert_eq!(heavier.mb, 5.0);
    assert!(close(heavier.i_byy, 5.0 * (0.0144 + 0.25) / 12.0));
}

#[test]
fn the_params_file_is_written_atomically_and_bad_shapes_are_named() {
    let dir = scratch("robot");
    let geometry = dir.join("geometry.json");
    std::fs::write(
        &geometry,
        r#"{"wheels": {"shape": "ring", "radius": 0.1, "mass": 0.3},
            "half_track": 0.2,
            "body": {"shape": "cylinder", "mass": 3, "com_height": 0.2, "radius": 0.1, "height": 0.4}}"#,
    )
    .unwrap();
    let out = dir.join("robot.json");
    let o = robot(&[geometry.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p = Params::from_json_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert!((p.i_wyy - 0.3 * 0.01).abs() < 1e-15 && (p.i_bzz - 0.5 * 3.0 * 0.01).abs() < 1e-15);
    // A spec can name it.
    let spec = dir.join("spec.json");
    std::fs::write(
        &spec,
        r#"{"params": "robot.json", "h": 0.05, "start": {"x": 0, "y": 0, "theta": 0},
            "goal": {"t": 2, "x": 1, "y": 0, "theta": 0}, "bounds": {"tau_max": 1, "v_max": 20}}"#,
    )
    .unwrap();
    let spec = wip_plan::Spec::from_file(&spec).unwrap();
    assert_eq!(spec.params, p);
    // Bad input: the field, and where it came from; the old file stays.
    let before = std::fs::read_to_string(&out).unwrap();
    assert_bad_input(
        &robot(&[
            geometry.to_str().unwrap(),
            "--body-mass",
            "-1",
            "-o",
            out.to_str().unwrap(),
        ]),
        &["--body-mass", "`body.mass`", "positive"],
    );
    std::fs::write(
        &geometry,
        r#"{"wheels": {"shape": "disc", "radius": 0.1}, "half_track": 0.2}"#,
    )
    .unwrap();
    assert_bad_input(
        &robot(&[geometry.to_str().unwrap(), "-o", out.to_str().unwrap()]),
        &["geometry.json", "line 1", "`wheels`", "`mass`"],
    );
    std::fs::write(
        &geometry,
        r#"{"wheels": {"shape": "disc", "radius": 0.1, "mass": 1}, "half_track": 0.2,
            "body": {"shape": "sphere", "mass": 1, "com_height": 0.1}}"#,
    )
    .unwrap();
    assert_bad_input(
        &robot(&[geometry.to_str().unwrap(), "-o", out.to_str().unwrap()]),
        &["`body.shape`", "`sphere`", "`box`", "`cylinder`"],
    );
    assert_bad_input(
        &robot(&[geometry.to_str().unwrap(), "-o", geometry.to_str().unwrap()]),
        &["-o", "the geometry"],
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}
