//! Fuzz target: the Nastran f06 and punch readers must return Ok or an
//! error, never panic, on any input.
#![no_main]

use libfuzzer_sys::fuzz_target;
use modal_core::io::nastran;
use std::io::Cursor;

fuzz_target!(|data: &[u8]| {
    let _ = nastran::looks_like_f06(data);
    let _ = nastran::looks_like_pch(data);
    let _ = nastran::read_f06(Cursor::new(data));
    let _ = nastran::read_pch(Cursor::new(data));
});
