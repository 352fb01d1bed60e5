//! Any bytes as a case file: the parser and validation return a value or an error that
//! names the file, and never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let file = Path::new("fuzz.toml");
        if let Err(e) = splat::case::parse_case(text, file) {
            assert!(e.to_string().starts_with("fuzz.toml"), "{e}");
        }
    }
});
