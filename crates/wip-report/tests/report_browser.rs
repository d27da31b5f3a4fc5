//! The plan report in a real browser: headless Chromium loads the page,
//! plays the animation and takes a screenshot; the test checks that every
//! plot and the animation canvas drew something (pixels of the screenshot
//! that are not background, in the regions the page reports for them) and
//! that the animation's clock and frame counter advanced while playing.
//!
//! Skips with a loud message when Chromium is absent and `CI` is unset;
//! under CI a missing Chromium is a failure.

mod common;
#[path = "common/image.rs"]
mod image;

use common::*;
use image::Image;
use wip_format::Document;
use wip_report::{plan_report, Plan, Track};

/// Window size of both browser runs (the same layout for the DOM and the screenshot).
const WIN: (u32, u32) = (1300, 3400);

fn build_report() -> String {
    let plan_json = synthetic_plan_json();
    let plan: Plan =
        Plan::from_json_str(&plan_json.to_string(), "plan").expect("synthetic plan loads");
    let tracks = [
        synthetic_track_json(&plan_json, "push", false),
        synthetic_track_json(&plan_json, "slope", true),
    ]
    .iter()
    .map(|j| Track::from_json_str(&j.to_string(), "track").expect("synthetic track loads"))
    .collect::<Vec<_>>();
    plan_report(&plan, &tracks).expect("report builds")
}

fn out_dir() -> std::path::PathBuf {
    // Under target/ so the screenshot can be looked at after the run.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_browser");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn report_renders_and_animation_plays_in_chromium() {
    let html = build_report();
    let dir = out_dir();
    let page = dir.join("report.html");
    std::fs::write(&page, &html).unwrap();
    // Self-contained: nothing is fetched from elsewhere.
    for bad in ["src=\"http", "href=\"http", "<link", "@import", "url(http"] {
        assert!(
            !html.contains(bad),
            "page refers to an outside resource ({bad})"
        );
    }
    let Some(chrome) = chromium_or_skip("report_renders_and_animation_plays_in_chromium") else {
        return;
    };
    let url = format!("file://{}", page.display());
    let size = format!("--window-size={},{}", WIN.0, WIN.1);

    // 1. Play for 3 s of virtual time, then read the DOM.
    let dom = run_chromium(
        &chrome,
        &dir,
        "dom",
        &format!("{url}?autoplay=1"),
        &[
            size.clone(),
            "--virtual-time-budget=3000".into(),
            "--dump-dom".into(),
        ],
    );
    std::fs::write(dir.join("dom.html"), &dom).unwrap();
    assert!(
        dom.contains("data-layout=\"done\""),
        "the page's scripts did not run (no data-layout on <body>)"
    );
    let frame: u64 = attr_of(&dom, "id=\"anim\"", "data-frame")
        .expect("canvas has data-frame")
        .parse()
        .unwrap();
    let time: f64 = attr_of(&dom, "id=\"anim\"", "data-time")
        .expect("canvas has data-time")
        .parse()
        .unwrap();
    // The static page says frame 0 at t = 0; the load draws frame 1; playing draws more.
    assert!(
        frame > 5,
        "animation did not advance: data-frame = {frame} after 3 s of playing"
    );
    assert!(
        time > 0.5 && time <= 8.0,
        "animation clock did not move as played: t = {time} s after 3 s at 1x"
    );
    let nonbg: usize = attr_of(&dom, "id=\"anim\"", "data-nonbg")
        .expect("canvas self-check ran")
        .parse()
        .expect("canvas pixels readable");
    assert!(
        nonbg > 740 * 460 / 50,
        "first canvas frame nearly blank: {nonbg} drawn pixels"
    );

    // 2. The controls, driven by the page's self-test (clicks, slider, select,
    //    drag and wheel events, as a user would).
    let dom2 = run_chromium(
        &chrome,
        &dir,
        "selftest",
        &format!("{url}?selftest=1"),
        &[
            size.clone(),
            "--virtual-time-budget=3000".into(),
            "--dump-dom".into(),
        ],
    );
    let verdict = attr_of(&dom2, "id=\"anim\"", "data-selftest").expect("self-test finished");
    assert_eq!(verdict, "pass", "animation controls self-test");

    // 3. A screenshot of a paused frame at t = 3 s.
    let shot = dir.join("report.png");
    let _ = std::fs::remove_file(&shot);
    run_chromium(
        &chrome,
        &dir,
        "shot",
        &format!("{url}?t=3"),
        &[
            size,
            "--virtual-time-budget=1500".into(),
            format!("--screenshot={}", shot.display()),
        ],
    );
    let img = Image::load(&shot);
    assert_eq!((img.width, img.height), WIN, "screenshot size");

    // The canvas: its background plus plenty of drawing, and the blue robot body.
    let canvas = rect_of(&dom, "id=\"anim\"").expect("canvas position");
    let (drawn, area) = img.count_not(canvas, [0xf4, 0xf7, 0xfb], 24);
    assert!(
        drawn * 50 > area,
        "canvas nearly blank in the screenshot: {drawn} of {area} pixels"
    );
    let (blue, _) = img.count(canvas, |p| {
        p[2] as i32 > p[0] as i32 + 60 && p[2] > 120 && p[1] > 60
    });
    assert!(blue > 100, "robot body (blue) not visible: {blue} pixels");
    let (orange, _) = img.count(canvas, |p| {
        p[0] > 180 && p[1] > 90 && p[1] < 200 && p[2] < 120
    });
    assert!(
        orange > 30,
        "ghost run (orange) not visible: {orange} pixels"
    );

    // Every plot: inside the page, drawn on, and showing series colours.
    let ids = [
        "fig-xy",
        "fig-controls",
        "fig-applied",
        "fig-tilt",
        "fig-rates",
        "fig-heading",
        "fig-position-error",
        "fig-heading-error",
        "fig-energy",
    ];
    for id in ids {
        let marker = format!("id=\"{id}\"");
        let r = rect_of(&dom, &marker).unwrap_or_else(|| panic!("{id}: no data-rect"));
        assert!(
            r[2] >= 300 && r[3] >= 200,
            "{id}: figure too small on the page: {r:?}"
        );
        assert!(
            r[1] + r[3] <= WIN.1,
            "{id}: below the screenshot ({r:?}); make the window taller"
        );
        let (ink, area) = img.count_not(r, [255, 255, 255], 30);
        assert!(
            ink * 100 > area * 2,
            "{id}: plot nearly blank: {ink} of {area} pixels"
        );
        // Tableau blue (31, 119, 180) is the first run's colour, or the first series of a plan-only plot.
        let (series, _) = img.count(r, |p| {
            (p[0] as i32 - 31).abs() < 40
                && (p[1] as i32 - 119).abs() < 40
                && (p[2] as i32 - 180).abs() < 40
        });
        // (The legend's sample line alone is about 40 px; the plan, dashed
        // black, is drawn over the first run.)
        assert!(series > 60, "{id}: first series not drawn ({series} px)");
    }
    eprintln!("report screenshot: {}", shot.display());
}

/// An L-shaped route that starts at a corner of its scene, (0, 0) → (4, 0)
/// → (4, 3) in 8 s, turned by `angle` (rad) about the origin.
fn corner_plan(angle: f64) -> Plan {
    let mut j = synthetic_plan_json();
    let n = j["n_steps"].as_u64().unwrap() as usize;
    let (s, c) = angle.sin_cos();
    let turn = |x: f64, y: f64| (c * x - s * y, s * x + c * y);
    let pose = |k: usize| {
        let u = 2.0 * k as f64 / n as f64;
        let (x, y, th) = if u <= 1.0 {
            (4.0 * u, 0.0, 0.0)
        } else {
            (4.0, 3.0 * (u - 1.0), std::f64::consts::FRAC_PI_2)
        };
        let (x, y) = turn(x, y);
        (x, y, th + angle)
    };
    let states: Vec<Vec<f64>> = (0..=n)
        .map(|k| {
            let (x, y, th) = pose(k);
            vec![x, y, th, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        })
        .collect();
    j["states"] = states.into();
    j["waypoints"] = [0, n / 2, n]
        .iter()
        .map(|&k| {
            let (x, y, th) = pose(k);
            serde_json::json!({ "node": k, "t": j["t"][k], "x": x, "y": y, "theta": th })
        })
        .collect::<Vec<_>>()
        .into();
    Plan::from_json_str(&j.to_string(), "plan").expect("the corner plan loads")
}

/// Wherever the robot starts on the route (at the scene's corner nearest
/// the camera, and, turned half a turn, at the farthest), the 3-D
/// view's first frame draws it whole: inside the canvas and clear of the
/// text box drawn over the scene (the boxes the page reports, in CSS px).
#[test]
fn the_first_frame_of_the_3d_view_shows_the_whole_robot_in_chromium() {
    let dir = out_dir().join("first-frame");
    std::fs::create_dir_all(&dir).unwrap();
    let Some(chrome) =
        chromium_or_skip("the_first_frame_of_the_3d_view_shows_the_whole_robot_in_chromium")
    else {
        return;
    };
    // The pages load side by side (a browser start each).
    let doms: Vec<String> = std::thread::scope(|scope| {
        let loads: Vec<_> = [0, 2]
            .into_iter()
            .map(|quarter| {
                let (chrome, dir) = (&chrome, &dir);
                scope.spawn(move || {
                    let plan = corner_plan(f64::from(quarter) * std::f64::consts::FRAC_PI_2);
                    let page = dir.join(format!("turned-{quarter}.html"));
                    std::fs::write(&page, plan_report(&plan, &[]).expect("report builds")).unwrap();
                    run_chromium(
                        chrome,
                        dir,
                        &format!("dom-{quarter}"),
                        &format!("file://{}", page.display()),
                        &[
                            "--window-size=1300,1200".into(),
                            "--virtual-time-budget=500".into(),
                            "--dump-dom".into(),
                        ],
                    )
                })
            })
            .collect();
        loads.into_iter().map(|l| l.join().unwrap()).collect()
    });
    for (quarter, dom) in [0, 2].into_iter().zip(&doms) {
        let boxed = |attr: &str| -> [f64; 4] {
            let v: Vec<f64> = attr_of(dom, "id=\"anim\"", attr)
                .unwrap_or_else(|| panic!("turned {quarter}: the canvas has no {attr}"))
                .split(',')
                .map(|s| s.parse().expect("a number"))
                .collect();
            v.try_into().expect("four numbers")
        };
        let size =
            |attr: &str| -> f64 { attr_of(dom, "id=\"anim\"", attr).unwrap().parse().unwrap() };
        let (w, h) = (size("width"), size("height"));
        let robot = boxed("data-robot-box");
        let hud = boxed("data-hud-box");
        assert!(
            robot[0] >= 0.0 && robot[1] >= 0.0 && robot[2] <= w && robot[3] <= h,
            "turned {quarter}: the robot is drawn at {robot:?}, the canvas is {w}×{h}"
        );
        let over_hud =
            robot[0] < hud[2] && hud[0] < robot[2] && robot[1] < hud[3] && hud[1] < robot[3];
        assert!(
            !over_hud,
            "turned {quarter}: the robot {robot:?} is under the HUD {hud:?}"
        );
        // Not a dot: the robot is drawn at a size one can see.
        assert!(
            robot[2] - robot[0] > 8.0 && robot[3] - robot[1] > 8.0,
            "turned {quarter}: the robot is drawn {robot:?}"
        );
    }
}

/// The page of 20 runs (the scale of `make demo`'s 18): some fallen, one with
/// torques above τmax, names long and alike.
fn many_runs() -> (Plan, Vec<Track>) {
    let plan_json = synthetic_plan_json();
    let plan: Plan = Plan::from_json_str(&plan_json.to_string(), "plan").unwrap();
    let scenarios = [
        "nominal",
        "push",
        "noise",
        "mismatch",
        "saturation",
        "substeps",
        "mismatch-integral",
        "mismatch-push-noise",
        "mismatch-push-noise-dob",
        "mismatch-push-noise-adaptive",
        "mismatch-push2-noise",
        "sensor-noise",
        "substeps-plant-rate",
        "substeps-fine-design",
        "mismatch-push2-noise-dob",
        "saturation-mismatch-push-noise",
        "mismatch-push-noise-final",
        "slope",
        "long-name-of-a-scenario-somebody-wrote",
        "x",
    ];
    let tracks = scenarios
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let mut j = synthetic_track_json(&plan_json, name, i % 7 == 3);
            // Within the bound, but for one spike.
            for u in j["controls"].as_array_mut().unwrap() {
                for v in u.as_array_mut().unwrap() {
                    *v = v.as_f64().unwrap().clamp(-0.09, 0.09).into();
                }
            }
            if *name == "push" {
                // A spike above τmax = 0.1 N m.
                j["controls"][30] = serde_json::json!([0.105, -0.02]);
            }
            Track::from_json_str(&j.to_string(), "track").unwrap()
        })
        .collect();
    (plan, tracks)
}

/// At 20 runs: no text over any plot's data area, nothing spilling out of the
/// pictures, 20 distinct run colours in every plot of the runs, every run's
/// full name in every legend, falls and the torque bound violation marked.
#[test]
fn a_report_of_twenty_runs_stays_readable_in_chromium() {
    let (plan, tracks) = many_runs();
    let html = plan_report(&plan, &tracks).expect("report builds");
    let dir = out_dir().join("twenty");
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("report.html");
    std::fs::write(&page, &html).unwrap();
    let run_plots = [
        "fig-xy",
        "fig-applied",
        "fig-tilt",
        "fig-heading",
        "fig-position-error",
        "fig-heading-error",
        "fig-energy",
    ];
    // The path's legend (SVG) names every run in full (none is cut).
    let svg_texts = |id: &str| -> String {
        let start = html.find(&format!("id=\"{id}\"")).unwrap();
        let end = start + html[start..].find("</svg>").unwrap();
        // The texts in drawing order, joined: a name wrapped onto two legend rows reads whole.
        let texts: Vec<&str> = html[start..end]
            .split("<text")
            .skip(1)
            .filter_map(|t| t.split_once('>').and_then(|(_, r)| r.split_once("</text>")))
            .map(|(content, _)| content.trim())
            .collect();
        texts.join(" ")
    };
    assert_names_every_run("fig-xy", &svg_texts("fig-xy"), &tracks);
    assert!(
        html.contains("above τmax: #2 (0.105 N m)"),
        "the violation is not flagged"
    );
    assert!(
        html.contains("0.105 (above τmax = 0.1)"),
        "the table does not flag it"
    );

    let Some(chrome) = chromium_or_skip("a_report_of_twenty_runs_stays_readable_in_chromium")
    else {
        return;
    };
    let dom = run_chromium(
        &chrome,
        &dir,
        "dom",
        &format!("file://{}", page.display()),
        &[
            "--window-size=1300,2700".into(),
            "--virtual-time-budget=1000".into(),
            "--dump-dom".into(),
        ],
    );
    std::fs::write(dir.join("dom.html"), &dom).unwrap();
    assert!(
        dom.contains("data-layout=\"done\""),
        "the page's scripts did not run"
    );
    // The time charts' legends (drawn by uPlot) name every run in full.
    for id in &run_plots[1..] {
        assert_names_every_run(id, &chart_legend(&dom, id), &tracks);
    }
    let attr = |id: &str, a: &str| -> usize {
        attr_of(&dom, &format!("id=\"{id}\""), a)
            .unwrap_or_else(|| panic!("{id}: no {a}"))
            .parse()
            .unwrap()
    };
    for id in [
        "fig-xy",
        "fig-controls",
        "fig-applied",
        "fig-tilt",
        "fig-rates",
        "fig-heading",
        "fig-position-error",
        "fig-heading-error",
        "fig-energy",
    ] {
        assert_eq!(
            attr(id, "data-text-outside"),
            0,
            "{id}: text outside the picture"
        );
        // The path's pose labels belong in its data area; every other plot has none there.
        if id != "fig-xy" {
            assert_eq!(
                attr(id, "data-text-overlaps"),
                0,
                "{id}: text over the plot area"
            );
        }
    }
    for id in run_plots {
        let colors = attr(id, "data-colors");
        assert!(
            colors >= 20,
            "{id}: only {colors} distinct line colours for 20 runs"
        );
    }
}

/// The time charts of a 20-run page are interactive: a drag zooms every
/// chart to a time window, a run's toggle hides it in every chart, and each
/// changes what is drawn. Checked twice: by the page's own self-test
/// (`?charttest=1`: mouse events on a chart, a click on a toggle, the
/// canvas's pixels before and after), and on screenshots of the same page
/// opened on a 0.5 s window (`?window=`) and with run #1 hidden (`?runs=`).
#[test]
fn zooming_and_toggling_runs_change_what_the_charts_draw_in_chromium() {
    let (plan, tracks) = many_runs();
    let html = plan_report(&plan, &tracks).expect("report builds");
    let dir = out_dir().join("interactive");
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("report.html");
    std::fs::write(&page, &html).unwrap();
    let Some(chrome) =
        chromium_or_skip("zooming_and_toggling_runs_change_what_the_charts_draw_in_chromium")
    else {
        return;
    };
    let url = format!("file://{}", page.display());
    let size = "--window-size=1300,4400".to_string();
    let dom = |tag: &str, query: &str| {
        run_chromium(
            &chrome,
            &dir,
            tag,
            &format!("{url}{query}"),
            &[
                size.clone(),
                "--virtual-time-budget=2000".into(),
                "--dump-dom".into(),
            ],
        )
    };
    let selftest = dom("selftest", "?charttest=1");
    assert_eq!(
        attr_of(&selftest, "data-layout=", "data-chart-selftest").as_deref(),
        Some("pass"),
        "the charts' self-test"
    );
    // Opened on a 0.5 s window: every chart shows it.
    let zoomed = dom("zoomed", "?window=2,2.5");
    for id in [
        "fig-controls",
        "fig-tilt",
        "fig-heading-error",
        "fig-energy",
    ] {
        let at = |a: &str| -> f64 {
            attr_of(&zoomed, &format!("id=\"{id}\""), a)
                .unwrap_or_else(|| panic!("{id}: no {a}"))
                .parse()
                .unwrap()
        };
        assert_eq!((at("data-xmin"), at("data-xmax")), (2.0, 2.5), "{id}");
    }
    // Screenshots: the tilt chart as opened, zoomed, and without run #1.
    let rect = rect_of(&zoomed, "id=\"fig-tilt\"").expect("fig-tilt's place");
    assert!(
        rect[1] + rect[3] <= 4400,
        "fig-tilt below the screenshot: {rect:?}"
    );
    let shot = |tag: &str, query: &str| {
        let path = dir.join(format!("{tag}.png"));
        let _ = std::fs::remove_file(&path);
        run_chromium(
            &chrome,
            &dir,
            tag,
            &format!("{url}{query}"),
            &[
                size.clone(),
                "--virtual-time-budget=1500".into(),
                format!("--screenshot={}", path.display()),
            ],
        );
        Image::load(&path)
    };
    let (whole, window) = (shot("whole", ""), shot("window", "?window=2,2.5"));
    let others: String = (1..tracks.len()).map(|i| format!("{i},")).collect();
    let without_first = shot("without-first", &format!("?runs={others}"));
    // Run #1's colour (Tableau blue) in the chart's area.
    let blue = |img: &Image| {
        img.count(rect, |p| {
            (p[0] as i32 - 31).abs() < 25
                && (p[1] as i32 - 119).abs() < 25
                && (p[2] as i32 - 180).abs() < 25
        })
        .0
    };
    assert!(blue(&whole) > 60, "run #1 not drawn: {} px", blue(&whole));
    assert!(
        blue(&without_first) * 4 < blue(&whole),
        "hiding run #1 left {} of its {} px",
        blue(&without_first),
        blue(&whole)
    );
    let changed = (rect[0]..rect[0] + rect[2])
        .flat_map(|x| (rect[1]..rect[1] + rect[3]).map(move |y| (x, y)))
        .filter(|&(x, y)| whole.rgb(x, y) != window.rgb(x, y))
        .count();
    assert!(
        changed * 20 > (rect[2] * rect[3]) as usize,
        "zooming changed only {changed} px of the chart"
    );
}

/// Every run's full name, and the falls, in the legend text `joined` of figure `id`.
fn assert_names_every_run(id: &str, joined: &str, tracks: &[Track]) {
    for (i, tr) in tracks.iter().enumerate() {
        let name = format!("#{} {}", i + 1, tr.label());
        assert!(joined.contains(&name), "{id}: {name} missing or cut");
    }
    assert!(joined.contains("FELL at"), "{id}: the falls are not marked");
}

/// The legend labels of chart `id` in the rendered DOM, joined by spaces.
fn chart_legend(dom: &str, id: &str) -> String {
    let start = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("{id}: not in the page"));
    let rest = &dom[start..];
    let end = rest.find("chart-data").unwrap_or(rest.len());
    rest[..end]
        .split("class=\"u-label\">")
        .skip(1)
        .filter_map(|t| t.split_once('<').map(|(label, _)| label.trim()))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A planar pendulum (length 1 m, g = 9.81) integrated three ways, as the
/// pendulum study would: explicit Euler, RK4 and symplectic Euler.
fn pendulum_runs() -> Vec<wip_report::PendulumRunData> {
    let g = 9.81;
    let f = |th: f64, om: f64| (om, -g * th.sin());
    let mut runs = Vec::new();
    for (method, h, steps) in [
        ("FEM", 0.001, 10_000),
        ("RK4", 0.01, 10_000),
        ("RK4", 0.1, 1_000),
        ("VI", 0.01, 10_000),
    ] {
        let (mut th, mut om) = (1.0f64, 0.0f64);
        let mut run = wip_report::PendulumRunData {
            method: method.into(),
            h,
            ..Default::default()
        };
        for k in 0..=steps {
            run.t.push(k as f64 * h);
            run.qx.push(th.sin());
            run.qy.push(-th.cos());
            run.energy.push(0.5 * om * om - g * th.cos());
            run.constraint_error.push(0.0);
            match method {
                "FEM" => {
                    let (a, b) = f(th, om);
                    th += h * a;
                    om += h * b;
                }
                "RK4" => {
                    let k1 = f(th, om);
                    let k2 = f(th + 0.5 * h * k1.0, om + 0.5 * h * k1.1);
                    let k3 = f(th + 0.5 * h * k2.0, om + 0.5 * h * k2.1);
                    let k4 = f(th + h * k3.0, om + h * k3.1);
                    th += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
                    om += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
                }
                _ => {
                    om -= h * g * th.sin();
                    th += h * om;
                }
            }
        }
        runs.push(run);
    }
    runs
}

#[test]
fn pendulum_report_renders_in_chromium() {
    let html = wip_report::pendulum_report(&pendulum_runs());
    let dir = out_dir();
    let page = dir.join("pendulum.html");
    std::fs::write(&page, &html).unwrap();
    assert!(
        html.len() < 3_000_000,
        "page too large: {} bytes",
        html.len()
    );
    let Some(chrome) = chromium_or_skip("pendulum_report_renders_in_chromium") else {
        return;
    };
    let url = format!("file://{}", page.display());
    let win = (1300u32, 2000u32);
    let size = format!("--window-size={},{}", win.0, win.1);
    let dom = run_chromium(
        &chrome,
        &dir,
        "pdom",
        &url,
        &[
            size.clone(),
            "--virtual-time-budget=500".into(),
            "--dump-dom".into(),
        ],
    );
    let shot = dir.join("pendulum.png");
    let _ = std::fs::remove_file(&shot);
    run_chromium(
        &chrome,
        &dir,
        "pshot",
        &url,
        &[
            size,
            "--virtual-time-budget=500".into(),
            format!("--screenshot={}", shot.display()),
        ],
    );
    let img = Image::load(&shot);
    let mut checked = 0;
    for id in [
        "fig-overlay-0",
        "fig-overlay-1",
        "fig-run-0-energy",
        "fig-run-0-phase",
        "fig-run-1-phase",
    ] {
        let r =
            rect_of(&dom, &format!("id=\"{id}\"")).unwrap_or_else(|| panic!("{id}: no data-rect"));
        if r[1] + r[3] > win.1 {
            continue; // below the screenshot
        }
        let (ink, area) = img.count_not(r, [255, 255, 255], 30);
        assert!(
            ink * 100 > area * 2,
            "{id}: plot nearly blank: {ink} of {area} pixels"
        );
        checked += 1;
    }
    assert!(
        checked >= 3,
        "only {checked} pendulum plots inside the screenshot"
    );
    eprintln!("pendulum screenshot: {}", shot.display());
}
