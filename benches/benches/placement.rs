//! Sensor/actuator placement on the CalculiX bracket (1430 nodes x 3 DOFs =
//! 4290 candidates, 10 modes, 2 % damping): targets modes 1-3, residual 4-10,
//! k = 3 actuators. Setup (the candidate plant and closed-form Gramians),
//! the greedy choice and the clarabel relaxation with rounding.

use criterion::{criterion_group, criterion_main, Criterion};
use modal_core::design::placement::{PlacementProblem, PlacementSettings, Role};
use modal_core::io::calculix;
use modal_core::model::ModalModel;
use std::hint::black_box;
use std::io::Cursor;

fn bracket() -> ModalModel {
    let dir = format!("{}/../crates/modal-cli/data", env!("CARGO_MANIFEST_DIR"));
    let read = |n: &str| std::fs::read(format!("{dir}/{n}")).expect("bracket fixture");
    let (mut m, _) = calculix::read_frd_with_dat(Cursor::new(read("bracket.frd")), Cursor::new(read("bracket.dat")))
        .expect("bracket model");
    m.set_damping_all(0.02).expect("damping");
    m
}

fn bench(c: &mut Criterion) {
    let model = bracket();
    let settings = PlacementSettings::default();
    let setup = || PlacementProblem::new(&model, &[1, 2, 3], None, None, Role::Actuator, settings).expect("problem");
    let mut g = c.benchmark_group("placement_bracket_4290");
    g.sample_size(10);
    g.bench_function("setup", |b| b.iter(|| black_box(setup())));
    let prob = setup();
    g.bench_function("greedy_k3", |b| b.iter(|| black_box(prob.greedy(3).expect("greedy"))));
    g.bench_function("relaxed_k3", |b| {
        b.iter(|| black_box(prob.relaxed(3).expect("relaxed")))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
