//! The plan page as a file, read without a browser: it refers to nothing
//! outside itself, its time charts hold every run over its whole time (in
//! enough detail to zoom into a 0.5 s push of a 20 s run), and the path's
//! pose labels keep off the obstacles and their margins.

mod common;

use common::*;
use serde_json::{json, Value};
use wip_format::Document;
use wip_report::{plan_report, Plan, Track};

/// A 20 s plan along the x axis (0.1 m/s), N = 400 steps of 0.05 s.
fn straight_plan_json() -> Value {
    let mut plan = synthetic_plan_json();
    let (n, h) = (400usize, 0.05);
    let t: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
    let states: Vec<Vec<f64>> = t
        .iter()
        .map(|&t| {
            vec![
                0.1 * t,
                0.0,
                0.0,
                0.0,
                0.1 * t / RW,
                0.1 * t / RW,
                0.0,
                0.1 / RW,
                0.1 / RW,
            ]
        })
        .collect();
    plan["t"] = json!(t);
    plan["n_steps"] = json!(n);
    plan["states"] = json!(states);
    plan["controls"] = json!(vec![[0.0, 0.0]; n]);
    plan["waypoints"] = json!([
        { "node": 0, "t": 0.0, "x": 0.0, "y": 0.0, "theta": 0.0 },
        { "node": n, "t": 20.0, "x": 2.0, "y": 0.0, "theta": 0.0 }
    ]);
    plan
}

/// The tilt of run `run` at plant time `t`: a push's response (a bump of
/// `peak` rad centred at `at` s, about 0.2 s wide) over a slow wave.
fn tilt(run: usize, t: f64, at: f64, peak: f64) -> f64 {
    0.01 * (0.3 * t + run as f64).sin() + peak * (-((t - at) / 0.08).powi(2)).exp()
}

/// A run over [`straight_plan_json`] at a plant step of 1 ms (50 substeps):
/// 20001 samples, pushed at 10.25 s.
fn pushed_run(plan: &Value, run: usize, peak: f64) -> Track {
    let sub = 50usize;
    let n = plan["n_steps"].as_u64().unwrap() as usize;
    let t: Vec<f64> = (0..=n * sub).map(|k| k as f64 * 1e-3).collect();
    let reference: Vec<Vec<f64>> = t
        .iter()
        .map(|&t| vec![0.1 * t, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        .collect();
    let states: Vec<Vec<f64>> = reference
        .iter()
        .zip(&t)
        .map(|(r, &t)| {
            let mut s = r.clone();
            s[3] = tilt(run, t, 10.25, peak);
            s
        })
        .collect();
    let zeros = vec![0.0; t.len()];
    let j = json!({
        "format": "wip-track/1", "controller": "tvlqr", "scenario": format!("push-{run}"),
        "seed": 0, "h": 0.05, "plant_substeps": sub,
        "t": t, "states": states, "reference": reference,
        "controls": vec![[0.0, 0.0]; n * sub],
        "position_error": zeros, "heading_error": zeros,
        "metrics": { "max_position_error": 0.0, "final_position_error": 0.0,
                     "final_heading_error": 0.0, "max_abs_alpha": peak, "fell": false,
                     "fell_at": null, "control_effort": 0.0 }
    });
    Track::from_json_str(&j.to_string(), "track").expect("the run loads")
}

/// The data of time chart `id` (its embedded JSON).
fn chart_spec(html: &str, id: &str) -> Value {
    let start = html
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("{id}: not in the page"));
    let rest = &html[start..];
    let open = "class=\"chart-data\">";
    let from = rest.find(open).expect("chart data") + open.len();
    let to = from + rest[from..].find("</script>").unwrap();
    serde_json::from_str(&rest[from..to]).expect("chart data is JSON")
}

fn numbers(v: &Value) -> Vec<Option<f64>> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(Value::as_f64)
        .collect()
}

/// Every tracked run's series in every time chart of the runs, defined from
/// the run's first time to its last; its values are the run's own samples
/// (to the six digits embedded); the 0.5 s window around the push holds at
/// least 50 of them per run and the push's peak within 1 %.
#[test]
fn the_charts_data_covers_every_run_over_its_whole_time() {
    let plan_json = straight_plan_json();
    let plan: Plan = Plan::from_json_str(&plan_json.to_string(), "plan").expect("the plan loads");
    let peaks = [0.05, 0.08, 0.12];
    let tracks: Vec<Track> = peaks
        .iter()
        .enumerate()
        .map(|(i, &p)| pushed_run(&plan_json, i, p))
        .collect();
    let html = plan_report(&plan, &tracks).expect("the report builds");
    for id in [
        "fig-applied",
        "fig-tilt",
        "fig-heading",
        "fig-position-error",
        "fig-heading-error",
        "fig-energy",
    ] {
        let spec = chart_spec(&html, id);
        let x: Vec<f64> = numbers(&spec["x"]).into_iter().flatten().collect();
        for (i, tr) in tracks.iter().enumerate() {
            let series: Vec<&Value> = spec["series"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|s| s["run"].as_u64() == Some(i as u64))
                .collect();
            assert!(!series.is_empty(), "{id}: run #{} has no series", i + 1);
            for s in series {
                let y = numbers(&s["y"]);
                assert_eq!(y.len(), x.len(), "{id}: one value per time");
                let defined: Vec<usize> = (0..y.len()).filter(|&k| y[k].is_some()).collect();
                let (first, last) = (x[defined[0]], x[*defined.last().unwrap()]);
                // The torques end a plant step before the states.
                let samples = if id == "fig-applied" {
                    tr.controls.len()
                } else {
                    tr.t.len()
                };
                let (t0, t1) = (tr.t[0], tr.t[samples - 1]);
                assert!(
                    (first - t0).abs() < 1e-9 && (last - t1).abs() < 1e-6 * t1,
                    "{id}: run #{} drawn over {first}..{last} s of its {t0}..{t1} s",
                    i + 1
                );
            }
        }
    }
    let spec = chart_spec(&html, "fig-tilt");
    let x: Vec<f64> = numbers(&spec["x"]).into_iter().flatten().collect();
    for (i, (tr, peak)) in tracks.iter().zip(peaks).enumerate() {
        let s = spec["series"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["run"].as_u64() == Some(i as u64))
            .unwrap();
        let y = numbers(&s["y"]);
        let mut in_window = 0;
        let mut window_max = f64::NEG_INFINITY;
        for (k, (&t, v)) in x.iter().zip(&y).enumerate() {
            let v = v.unwrap_or_else(|| panic!("run #{} undefined at {t} s", i + 1));
            // The run's own sample at that time (its times are the grid's).
            let own = tr.t.partition_point(|&s| s < t - 1e-9);
            assert!(
                tr.t.get(own).is_some_and(|&s| (s - t).abs() < 1e-9),
                "{t} s (grid point {k}) is no time of the run"
            );
            let want = tr.states[own][3];
            assert!(
                (v - want).abs() <= 1e-5 * want.abs().max(1e-3),
                "run #{} at {t} s: {v} in the chart, {want} in the run",
                i + 1
            );
            if (10.0..=10.5).contains(&t) {
                in_window += 1;
                window_max = window_max.max(v);
            }
        }
        assert!(
            in_window >= 50,
            "run #{}: {in_window} points in the 0.5 s of the push",
            i + 1
        );
        let true_max = (10_000..=10_500)
            .map(|k| tilt(i, k as f64 * 1e-3, 10.25, peak))
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (window_max - true_max).abs() <= 0.01 * true_max,
            "run #{}: the push peaks at {window_max} rad in the chart, {true_max} rad in the run",
            i + 1
        );
    }
}

/// The values of attribute `name` (quoted either way) in `html`.
fn attribute_values<'a>(html: &'a str, name: &str) -> Vec<&'a str> {
    let mut out = Vec::new();
    for quote in ['"', '\''] {
        let key = format!("{name}={quote}");
        let mut rest = html;
        while let Some(at) = rest.find(&key) {
            let before = rest[..at].chars().next_back();
            rest = &rest[at + key.len()..];
            let end = rest.find(quote).unwrap_or(rest.len());
            if before.is_some_and(char::is_whitespace) {
                out.push(&rest[..end]);
            }
        }
    }
    out
}

/// Nothing the browser would fetch: no external element or style import, no
/// `src`/`href`/`url()` but in-page (`#…`) or `data:`, no script API that
/// reaches the network, no address but XML namespaces and the embedded
/// library's credit; uPlot itself is in the page.
#[test]
fn the_page_refers_to_nothing_outside_itself() {
    let plan_json = synthetic_plan_json();
    let plan: Plan = Plan::from_json_str(&plan_json.to_string(), "plan").unwrap();
    let tracks: Vec<Track> = ["push", "noise"]
        .iter()
        .map(|s| Track::from_json_str(&synthetic_track_json(&plan_json, s, false).to_string(), "t"))
        .collect::<Result<_, _>>()
        .unwrap();
    let html = plan_report(&plan, &tracks).unwrap();
    let lower = html.to_lowercase();
    for tag in [
        "<link", "<iframe", "<object", "<embed", "<base", "<img", "@import",
    ] {
        assert!(!lower.contains(tag), "the page has {tag}");
    }
    for api in [
        "fetch(",
        "xmlhttprequest",
        "websocket",
        "eventsource",
        "sendbeacon",
        "importscripts",
        "import(",
        "new worker",
        "serviceworker",
    ] {
        assert!(!lower.contains(api), "a script of the page calls {api}");
    }
    for name in ["src", "href", "action", "srcset", "poster", "xlink:href"] {
        for v in attribute_values(&lower, name) {
            assert!(
                v.starts_with('#') || v.starts_with("data:"),
                "{name}=\"{v}\" points outside the page"
            );
        }
    }
    let mut rest = lower.as_str();
    while let Some(at) = rest.find("url(") {
        rest = &rest[at + 4..];
        let arg = rest.trim_start_matches(['\'', '"', ' ']);
        assert!(
            arg.starts_with('#') || arg.starts_with("data:"),
            "url({}…) points outside the page",
            &arg[..arg.len().min(40)]
        );
    }
    let allowed = ["http://www.w3.org/", "https://github.com/leeoniya/uplot"];
    let mut rest = lower.as_str();
    while let Some(at) = rest.find("://") {
        let start = rest[..at]
            .rfind(|c: char| !c.is_ascii_alphanumeric())
            .map_or(0, |i| i + 1);
        let address = &rest[start..(at + 60).min(rest.len())];
        assert!(
            allowed.iter().any(|a| address.starts_with(a)),
            "the page names an address: {address}"
        );
        rest = &rest[at + 3..];
    }
    let library = include_str!("../assets/vendor/uPlot.iife.min.js");
    let body = library
        .lines()
        .find(|l| l.len() > 1000)
        .expect("the library's code");
    assert!(html.contains(body), "uPlot is not embedded in the page");
}

/// Pose labels of the path plot as drawn: (text, left, top) in pixels.
fn pose_labels(svg: &str) -> Vec<(String, f64, f64)> {
    svg.split("<text ")
        .skip(1)
        .filter_map(|t| {
            let (attrs, rest) = t.split_once('>')?;
            let text = rest.split_once("</text>")?.0.trim().to_string();
            let pose = ["start (", "goal (", "wp "]
                .iter()
                .any(|p| text.starts_with(p));
            pose.then_some((text, attr_num(attrs, "x")?, attr_num(attrs, "y")?))
        })
        .collect()
}

/// The points of every polyline stroked in `color` (`#RRGGBB`).
fn polylines(svg: &str, color: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline ")
        .skip(1)
        .filter(|p| {
            p.split('>')
                .next()
                .unwrap_or("")
                .contains(&format!("stroke=\"{color}\""))
        })
        .filter_map(|p| {
            let from = p.find("points=\"")? + 8;
            let pts = p[from..].split('"').next()?;
            Some(
                pts.split_whitespace()
                    .filter_map(|xy| {
                        let (x, y) = xy.split_once(',')?;
                        Some((x.parse().ok()?, y.parse().ok()?))
                    })
                    .collect(),
            )
        })
        .collect()
}

/// A disc with its margin around every waypoint of the synthetic plan, the
/// margin's rim about 30 px from the waypoint: the usual place of a label
/// (right below its dot) lies across it. Every label as drawn (its text box:
/// Chromium's 4.3 px a character, 10 px high) touches neither an obstacle's
/// outline nor a margin.
#[test]
fn pose_labels_keep_off_obstacles_and_their_margins() {
    let mut plan_json = synthetic_plan_json();
    let obstacles: Vec<Value> = plan_json["waypoints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| json!({ "x": w["x"], "y": w["y"], "radius": 0.15 }))
        .collect();
    plan_json["obstacles"] = json!(obstacles);
    plan_json["robot_radius"] = json!(0.2);
    let plan: Plan = Plan::from_json_str(&plan_json.to_string(), "plan").unwrap();
    plan.validate().unwrap();
    let html = plan_report(&plan, &[]).unwrap();
    let start = html.find("id=\"fig-xy\"").unwrap();
    let svg = &html[start..start + html[start..].find("</svg>").unwrap()];
    let labels = pose_labels(svg);
    assert_eq!(labels.len(), 5, "{labels:?}");
    // The report's obstacle and margin colours (report.rs: OBSTACLE, MARGIN).
    let lines: Vec<Vec<(f64, f64)>> = ["#4A5568", "#A0AEC0"]
        .iter()
        .flat_map(|c| polylines(svg, c))
        .collect();
    assert!(
        lines.len() > 20,
        "the outlines and margins are drawn: {}",
        lines.len()
    );
    let on_a_line = |text: &str, l: f64, t: f64| -> Option<(f64, f64)> {
        let (r, b) = (l + 4.3 * text.chars().count() as f64, t + 10.0);
        lines.iter().flat_map(|line| line.windows(2)).find_map(|w| {
            // Along the segment every half pixel.
            let (a, e) = (w[0], w[1]);
            let n = ((e.0 - a.0).hypot(e.1 - a.1) * 2.0).ceil().max(1.0) as usize;
            (0..=n).find_map(|k| {
                let s = k as f64 / n as f64;
                let (x, y) = (a.0 + s * (e.0 - a.0), a.1 + s * (e.1 - a.1));
                (x >= l && x <= r && y >= t && y <= b).then_some((x, y))
            })
        })
    };
    // The set-up: at most waypoints the usual place (7 px right of the dot,
    // 5 px below it) is on a margin.
    let dots = pose_dots(svg);
    assert_eq!(dots.len(), labels.len(), "{dots:?}");
    let usual_on_a_line = dots
        .iter()
        .zip(&labels)
        .filter(|((x, y), (text, _, _))| on_a_line(text, x + 7.0, y + 5.0).is_some())
        .count();
    assert!(
        usual_on_a_line >= 3,
        "the set-up: {usual_on_a_line} labels' usual place on a line"
    );
    for (text, l, t) in &labels {
        if let Some(at) = on_a_line(text, *l, *t) {
            panic!("\"{text}\" at ({l}, {t}) lies on an obstacle's line at {at:?}");
        }
    }
}

/// The value of number attribute `name` in a tag's attributes.
fn attr_num(attrs: &str, name: &str) -> Option<f64> {
    let attrs = format!(" {attrs}");
    let key = format!(" {name}=\"");
    let from = attrs.find(&key)? + key.len();
    attrs[from..].split('"').next()?.parse().ok()
}

/// The centres of the poses' dots (radius 4 inside the plotting area, not
/// the legend's), in drawing order.
fn pose_dots(svg: &str) -> Vec<(f64, f64)> {
    let area = svg
        .split("data-plot-area=\"1\"")
        .nth(1)
        .expect("the plotting area");
    let area = area.split('>').next().unwrap();
    let [l, t, w, h] = ["x", "y", "width", "height"].map(|n| attr_num(area, n).unwrap());
    let inside = |&(x, y): &(f64, f64)| x >= l && x <= l + w && y >= t && y <= t + h;
    svg.split("<circle ")
        .skip(1)
        .filter_map(|c| {
            let attrs = c.split('>').next()?;
            let num = |name: &str| attr_num(attrs, name);
            (num("r")? == 4.0).then_some((num("cx")?, num("cy")?))
        })
        .filter(inside)
        .collect()
}
