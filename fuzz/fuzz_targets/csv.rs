//! Any bytes into the csv reader: an error is fine, a panic is a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = modal_core::io::csv::read_csv(data);
});
