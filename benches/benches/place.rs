//! Pole placement, `n` = 4, 12, 40 states, single input and two inputs.
//!
//! The systems are seeded random `A` (entries in `[-1, 1) / sqrt(n)`) and `B`;
//! the requested poles are the open-loop eigenvalues shifted left by 0.1. A
//! moderate move keeps even the 40-state single-input problem conditioned
//! well enough to be placed rather than refused (reflecting the unstable
//! eigenvalues instead makes the single-input n = 12 and n = 40 cases, and the
//! two-input n = 40 case, ill-conditioned: `place` then refuses them).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use faer::{c64, Mat};
use modal_benches::rng::Lcg;
use modal_core::design::place::place;
use std::hint::black_box;

fn system(n: usize, m: usize, seed: u64) -> (Mat<f64>, Mat<f64>, Vec<c64>) {
    let mut rng = Lcg(seed);
    let scale = 1.0 / (n as f64).sqrt();
    let a = Mat::from_fn(n, n, |_, _| rng.symmetric() * scale);
    let b = Mat::from_fn(n, m, |_, _| rng.symmetric());
    let poles = a
        .eigenvalues()
        .expect("eigenvalues of a finite matrix")
        .iter()
        .map(|l| c64::new(l.re - 0.1, l.im))
        .collect();
    (a, b, poles)
}

fn bench_place(c: &mut Criterion) {
    let mut group = c.benchmark_group("place");
    for &m in &[1usize, 2] {
        for &n in &[4usize, 12, 40] {
            let (a, b, poles) = system(n, m, 0xbe0c + n as u64 + 100 * m as u64);
            match place(a.as_ref(), b.as_ref(), &poles) {
                Ok(r) => eprintln!(
                    "n = {n}, m = {m}: max_rel_error {:.2e}, cond(X) {:.2e}, sweeps {}",
                    r.max_rel_error, r.eigvec_cond, r.iterations
                ),
                Err(e) => eprintln!("n = {n}, m = {m}: refused ({e})"),
            }
            group.bench_with_input(BenchmarkId::new(format!("m{m}"), n), &n, |bench, _| {
                bench.iter(|| black_box(place(black_box(a.as_ref()), black_box(b.as_ref()), black_box(&poles))))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_place);
criterion_main!(benches);
