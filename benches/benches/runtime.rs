//! Runtime kernels: one criterion group per (scalar, modes, sensors,
//! actuators), so each kernel is timed beside the plain C reference of the
//! same dense step (`benches/c/dense_step.c`, at -O3 and at -O3
//! -ffast-math) in one run. `cargo run --release -p modal-benches
//! --example runtime_ratios` prints the ratios afterwards.
//!
//! A new kernel is one `bench_step` line in `size`.

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion};
use modal_benches::runtime_kernels::{c_reference, controller, current, hil_plant_of, modal_blocks, CStep};
use modal_core::runtime::Float;
use modal_core::runtime::{CurrentState, ModalBlockState};
use modal_core::sim::HilMethod;
use std::hint::black_box;

/// Times `step` (NI inputs to NO outputs) under `name`, with a changing
/// first input so no call repeats the previous one.
fn bench_step<T: Float, R, const NI: usize, const NO: usize>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    name: &str,
    mut step: impl FnMut(&[T; NI], &mut [T; NO]) -> R,
) {
    let (mut input, mut output, mut k) = ([T::ZERO; NI], [T::ZERO; NO], 0u32);
    g.bench_function(name, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            input[0] = T::from_f64(((k & 255) as f64 - 128.0) * 1e-3);
            black_box(step(black_box(&input), &mut output));
            black_box(&output);
        })
    });
}

/// Every kernel at one size: `NX` = 2 `NM` states, `NY` sensors, `NU`
/// actuators; `c` the two C references of the size.
fn size<T: Float, const NM: usize, const NX: usize, const NY: usize, const NU: usize>(
    c: &mut Criterion,
    scalar: &str,
    (c_o3, c_fast): (CStep<T>, CStep<T>),
) {
    let mut g = c.benchmark_group(format!("runtime {scalar} ({NM} modes, {NY} sensors, {NU} actuators)"));
    let mut dense = controller::<T, NX, NY, NU>();
    bench_step(&mut g, "dense", |y, u| dense.step_arrays(y, u));
    let modal = modal_blocks::<T, NM, NY, NU>();
    let mut modal_state = ModalBlockState::new();
    bench_step(&mut g, "modal blocks", |y, u| modal.step(&mut modal_state, y, u));
    let cur = current::<T, NX, NY, NU>();
    let mut cur_state = CurrentState::new();
    // The latency path alone (the estimate does not move), then output + update.
    bench_step(&mut g, "current output", |y, u| cur.output(&mut cur_state, y, u));
    let mut cur_state = CurrentState::new();
    bench_step(&mut g, "current output+update", |y, u| cur.step(&mut cur_state, y, u));
    for (name, f) in [("C dense -O3", c_o3), ("C dense -O3 -ffast-math", c_fast)] {
        let mut reference = c_reference::<T, NX, NY, NU>(f);
        bench_step(&mut g, name, |y, u| reference.step(y, u));
    }
    let mut zoh = hil_plant_of::<T, NM, NU, NY>(HilMethod::Zoh).0;
    bench_step(&mut g, "HIL plant ZOH", |u, y| zoh.step(u, y));
    let (mut rk4, substeps) = hil_plant_of::<T, NM, NU, NY>(HilMethod::Rk4 {
        substeps: 1.try_into().unwrap(),
    });
    bench_step(&mut g, &format!("HIL plant RK4 x{substeps}"), |u, y| rk4.step(u, y));
    g.finish();
}

fn runtime(c: &mut Criterion) {
    use modal_benches::runtime_kernels::c::*;
    size::<f64, 1, 2, 1, 1>(c, "f64", (dense_step_f64_2_1_1_o3, dense_step_f64_2_1_1_fast));
    size::<f32, 1, 2, 1, 1>(c, "f32", (dense_step_f32_2_1_1_o3, dense_step_f32_2_1_1_fast));
    size::<f64, 2, 4, 2, 2>(c, "f64", (dense_step_f64_4_2_2_o3, dense_step_f64_4_2_2_fast));
    size::<f32, 2, 4, 2, 2>(c, "f32", (dense_step_f32_4_2_2_o3, dense_step_f32_4_2_2_fast));
    size::<f64, 10, 20, 4, 4>(c, "f64", (dense_step_f64_20_4_4_o3, dense_step_f64_20_4_4_fast));
    size::<f32, 10, 20, 4, 4>(c, "f32", (dense_step_f32_20_4_4_o3, dense_step_f32_20_4_4_fast));
    size::<f64, 50, 100, 10, 10>(c, "f64", (dense_step_f64_100_10_10_o3, dense_step_f64_100_10_10_fast));
    size::<f32, 50, 100, 10, 10>(c, "f32", (dense_step_f32_100_10_10_o3, dense_step_f32_100_10_10_fast));
}

criterion_group!(benches, runtime);
criterion_main!(benches);
