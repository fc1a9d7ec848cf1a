//! Benchmarks live in `benches/*.rs`; this crate only carries them.
pub mod thesis_loop;
