//! Jitter of the runtime kernels: p50 / p99 / max of one million steps,
//! each timed on its own (information, not a gate: the tail is the
//! machine's, interrupts and other processes included).
//!
//! `cargo run --release -p modal-benches --example runtime_jitter`

use modal_benches::runtime_kernels::{c, c_reference, controller, hil_plant_of};
use modal_core::sim::HilMethod;
use std::hint::black_box;
use std::time::Instant;

const STEPS: usize = 1_000_000;

/// p50, p99 and max (ns) of `STEPS` timed calls of `step`, each with a
/// changing first input.
fn jitter<const NI: usize, const NO: usize>(mut step: impl FnMut(&[f64; NI], &mut [f64; NO])) -> [f64; 3] {
    let (mut input, mut output) = ([0.0; NI], [0.0; NO]);
    let mut ns: Vec<u32> = Vec::with_capacity(STEPS);
    for k in 0..STEPS {
        input[0] = ((k & 255) as f64 - 128.0) * 1e-3;
        let t0 = Instant::now();
        step(black_box(&input), &mut output);
        ns.push(t0.elapsed().as_nanos() as u32);
        black_box(&output);
    }
    ns.sort_unstable();
    [ns[STEPS / 2], ns[STEPS * 99 / 100], ns[STEPS - 1]].map(f64::from)
}

fn row(name: &str, [p50, p99, max]: [f64; 3]) {
    println!("| {name} | {p50:.0} | {p99:.0} | {max:.0} |");
}

fn main() {
    println!("| f64 kernel, {STEPS} steps | p50 (ns) | p99 (ns) | max (ns) |");
    println!("|---|---|---|---|");
    row("clock alone (Instant::now pair)", jitter::<1, 1>(|_, _| {}));
    let mut dense = controller::<f64, 20, 4, 4>();
    row(
        "dense (10, 4, 4)",
        jitter(|y, u| {
            dense.step_arrays(y, u);
        }),
    );
    let mut c_o3 = c_reference::<f64, 20, 4, 4>(c::dense_step_f64_20_4_4_o3);
    row("C dense -O3 (10, 4, 4)", jitter(|y, u| c_o3.step(y, u)));
    let mut dense = controller::<f64, 100, 10, 10>();
    row(
        "dense (50, 10, 10)",
        jitter(|y, u| {
            dense.step_arrays(y, u);
        }),
    );
    let mut c_o3 = c_reference::<f64, 100, 10, 10>(c::dense_step_f64_100_10_10_o3);
    row("C dense -O3 (50, 10, 10)", jitter(|y, u| c_o3.step(y, u)));
    let mut zoh = hil_plant_of::<f64, 50, 10, 10>(HilMethod::Zoh).0;
    row("HIL plant ZOH (50, 10, 10)", jitter(|u, y| zoh.step(u, y)));
}
