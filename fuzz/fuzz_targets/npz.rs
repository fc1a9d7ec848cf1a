//! Any bytes into the NPZ reader: an error is fine, a panic is a bug.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = modal_core::io::npz::read_npz(std::io::Cursor::new(data));
});
