//! Loop latency of the runtime controller `step` for (controlled modes,
//! sensors, actuators) = (1,1,1), (2,2,2), (10,4,4), (50,10,10), f32 and f64.

use criterion::{criterion_group, criterion_main, Criterion};
use modal_core::runtime::{Float, ModalController};
use std::hint::black_box;

/// A stable, dense controller with deterministic entries.
fn controller<T: Float, const NX: usize, const NY: usize, const NU: usize>() -> ModalController<T, NX, NY, NU> {
    let mut rng = modal_benches::rng::XorShift64(0x9e3779b97f4a7c15);
    let mut r = move || rng.centred();
    let ad = core::array::from_fn(|i| {
        core::array::from_fn(|j| T::from_f64(if i == j { 0.9 } else { 0.1 * r() / NX as f64 }))
    });
    let bd = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(1e-3 * r())));
    let ld = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(0.1 * r())));
    let cd = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(r())));
    let dd = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(0.0)));
    let k = core::array::from_fn(|_| core::array::from_fn(|_| T::from_f64(r())));
    ModalController::new(ad, bd, ld, cd, dd, k).with_limits([T::from_f64(-10.0); NU], [T::from_f64(10.0); NU])
}

fn bench_one<T: Float, const NX: usize, const NY: usize, const NU: usize>(c: &mut Criterion, name: &str) {
    let mut ctrl = controller::<T, NX, NY, NU>();
    let mut y = [T::from_f64(0.0); NY];
    let mut u = [T::from_f64(0.0); NU];
    let mut k = 0u32;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            y[0] = T::from_f64(((k & 255) as f64 - 128.0) * 1e-3);
            ctrl.step(black_box(&y), &mut u);
            black_box(&u);
        })
    });
}

fn runtime(c: &mut Criterion) {
    bench_one::<f64, 2, 1, 1>(c, "step f64 (1 mode, 1 sensor, 1 actuator)");
    bench_one::<f32, 2, 1, 1>(c, "step f32 (1 mode, 1 sensor, 1 actuator)");
    bench_one::<f64, 4, 2, 2>(c, "step f64 (2 modes, 2 sensors, 2 actuators)");
    bench_one::<f32, 4, 2, 2>(c, "step f32 (2 modes, 2 sensors, 2 actuators)");
    bench_one::<f64, 20, 4, 4>(c, "step f64 (10 modes, 4 sensors, 4 actuators)");
    bench_one::<f32, 20, 4, 4>(c, "step f32 (10 modes, 4 sensors, 4 actuators)");
    bench_one::<f64, 100, 10, 10>(c, "step f64 (50 modes, 10 sensors, 10 actuators)");
    bench_one::<f32, 100, 10, 10>(c, "step f32 (50 modes, 10 sensors, 10 actuators)");
}

criterion_group!(benches, runtime);
criterion_main!(benches);
