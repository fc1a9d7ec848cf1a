//! Benchmarks live in `benches/*.rs`; this crate only carries them.
pub mod care_systems;
// The shared test random generator: the modal-core tests' one copy,
// included by path so that tests and benchmarks draw the same streams.
#[path = "../../crates/modal-core/tests/common/rng.rs"]
pub mod rng;
pub mod runtime_kernels;
pub mod thesis_loop;
