//! Fuzz target: the CalculiX frd/dat readers must return Ok or an error,
//! never panic, on any input. The input is split at the first NUL byte into
//! an frd part and a dat part.
#![no_main]

use libfuzzer_sys::fuzz_target;
use modal_core::io::calculix;
use std::io::Cursor;

fuzz_target!(|data: &[u8]| {
    let (frd, dat) = match data.iter().position(|&b| b == 0) {
        Some(p) => (&data[..p], &data[p + 1..]),
        None => (data, &data[..0]),
    };
    let _ = calculix::looks_like_frd(frd);
    let _ = calculix::read_frd(Cursor::new(frd));
    let _ = calculix::read_dat_modes(Cursor::new(dat));
    let _ = calculix::read_frd_with_dat(Cursor::new(frd), Cursor::new(dat));
});
