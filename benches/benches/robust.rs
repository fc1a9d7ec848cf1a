//! Robustness analysis (analysis::robust) on the ssb-modes12 loop: one
//! Monte-Carlo sample (eigenvalues only, and with the dB reductions), a
//! batch of samples on the machine's threads, and every margin.

use criterion::{criterion_group, criterion_main, Criterion};
use modal_benches::thesis_loop::ssb_modes12_loop;
use modal_core::analysis::robust::{LoopController, Param, RobustOptions, RobustProblem, Uncertainty};
use std::hint::black_box;

fn problem(reductions: bool) -> RobustProblem {
    let (plant, k, l) = ssb_modes12_loop();
    let modes: Vec<u32> = plant.mode_numbers().to_vec();
    let ctrl = LoopController::new(&plant, &modes, &k, Some(&l), None).unwrap();
    let u = Uncertainty {
        frequency: Param::uniform(0.02),
        damping: Param::uniform(0.3),
        ..Default::default()
    };
    let options = RobustOptions {
        reductions,
        ..Default::default()
    };
    RobustProblem::new(&plant, None, ctrl, &[1, 2], u, options).unwrap()
}

fn bench(c: &mut Criterion) {
    let fast = problem(false);
    let full = problem(true);
    let mut g = c.benchmark_group("robust");
    g.bench_function("sample_eigenvalues", |b| {
        b.iter(|| black_box(fast.sample(0, black_box(12345))))
    });
    g.bench_function("sample_with_reductions", |b| {
        b.iter(|| black_box(full.sample(0, black_box(12345))))
    });
    g.sample_size(10);
    g.bench_function("samples_10000_threads", |b| {
        b.iter(|| black_box(fast.samples(7, 0, 10_000)))
    });
    g.bench_function("margins", |b| b.iter(|| black_box(fast.margins().unwrap())));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
