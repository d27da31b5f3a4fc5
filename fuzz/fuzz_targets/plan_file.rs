//! Plan files as read by `wip replay`, `wip track` and warm starts.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(plan) = serde_json::from_str::<wip_plan::Plan>(text) {
        if plan.check().is_ok() && plan.n_steps <= 4000 {
            let _ = plan.to_vector();
            let _ = wip_plan::verify::replay(&plan, 0.01);
        }
    }
});
