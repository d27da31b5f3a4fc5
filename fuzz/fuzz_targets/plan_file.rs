//! Plan files as read by `wip replay`, `wip track`, `wip report` and warm starts.
#![no_main]
use libfuzzer_sys::fuzz_target;
use wip_format::Document;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(plan) = wip_format::Plan::<serde_json::Value>::from_json_str(text, "fuzz") {
        if plan.n_steps <= 4000 {
            let _ = wip_model::layout::Layout::new(plan.n_steps).pack(&plan.states, &plan.controls);
            let _ = wip_plan::replay(&plan, 0.01);
            let _ = wip_track::Reference::from_plan(&plan);
        }
    }
});
