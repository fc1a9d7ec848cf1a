//! Any bytes into the uff reader, with and without the length hint that
//! sizes the shape array: an error is fine, a panic is a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = modal_core::io::uff::read_uff(data);
    let _ = modal_core::io::uff::read_uff_with_len(data, data.len() as u64);
});
