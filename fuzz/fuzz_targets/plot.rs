//! The report's plots on arbitrary numbers: every axis range (linear, log,
//! equal aspect) must render in bounded time. Ranges that overflow or sit
//! below the rounding of their ends once sent plotters' tick search into an
//! endless loop (a tampered track file hung `wip report`); libFuzzer's
//! `-timeout` of `make fuzz` turns such a loop into a failure.
#![no_main]
use libfuzzer_sys::fuzz_target;
use wip_report::plot::LinePlot;

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    let values: Vec<f64> = rest
        .chunks_exact(8)
        .take(64)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let half = values.len() / 2;
    let (x, y) = values.split_at(half);
    let y = &y[..half];
    let mut plot = LinePlot::new("fuzz", "x", "y").series("s", x, y);
    if mode & 1 != 0 {
        plot = plot.log_y();
    }
    if mode & 2 != 0 {
        plot = plot.equal_aspect();
    }
    if mode & 4 != 0 {
        if let Some(&h) = y.first() {
            plot = plot.hline(h, "bound");
        }
    }
    if mode & 8 != 0 {
        plot = plot.points("p", y, x);
    }
    let _ = plot.to_svg();
});
