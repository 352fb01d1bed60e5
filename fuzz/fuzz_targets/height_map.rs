//! Any bytes as a height-map CSV: a height field or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(field) = splat::surface::parse_height_map(text) {
            let _ = field;
        }
    }
});
