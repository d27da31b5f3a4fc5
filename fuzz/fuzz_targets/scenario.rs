//! Scenario parsing and validation.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(s) = wip_track::Scenario::from_json_str(text) {
        let _ = s.validate();
        let _ = s.design.controller.name();
        let _ = s.plant_params(&wip_model::Params::default());
        let _ = s.check_against(8.0);
    }
});
