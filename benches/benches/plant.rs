//! Modal state-space assembly on a large FE-sized model: 100,000 nodes x 6 DOF
//! x 50 modes (240 MB of shapes), 4 actuators, 2 disturbances, 6 sensors.
//! Only the selected rows are read, so this should take microseconds.

use criterion::{criterion_group, criterion_main, Criterion};
use modal_core::model::{Dof, ModalData, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use std::hint::black_box;

fn big_model() -> ModalModel {
    let (n_nodes, m) = (100_000usize, 50usize);
    let mut rng = modal_benches::rng::XorShift64(0x2545f4914f6cdd1d);
    let shapes = (0..n_nodes * 6 * m).map(|_| rng.centred()).collect();
    ModalModel::new(ModalData {
        frequencies_hz: (1..=m).map(|r| 10.0 * r as f64).collect(),
        damping: vec![0.02],
        node_ids: (1..=n_nodes as u64).map(|i| 10 * i).collect(),
        dofs: Dof::ALL.to_vec(),
        shapes,
        coordinates: None,
        mode_numbers: None,
    })
    .unwrap()
}

fn assembly(c: &mut Criterion) {
    let model = big_model();
    let act: Vec<_> = [(1230, Dof::Z), (55_550, Dof::X), (999_990, Dof::Rz), (42, Dof::Y)]
        .iter()
        .map(|&(n, d)| LoadPattern::point(format!("a{n}"), n / 10 * 10, d))
        .collect();
    let dist = [
        LoadPattern::point("w1", 500_000, Dof::Z),
        LoadPattern::moment_couple("w2", 10, 20, Dof::Ry),
    ];
    let sens: Vec<_> = (1..=6)
        .map(|k| {
            Sensor::point(
                format!("s{k}"),
                100_000 * k as u64,
                Dof::ALL[k - 1],
                Quantity::Acceleration,
            )
        })
        .collect();
    let spec = PlantSpec {
        modes: None,
        actuators: &act,
        disturbances: &dist,
        sensors: &sens,
    };
    c.bench_function("plant_assembly_100k_nodes_50_modes", |b| {
        b.iter(|| ModalPlant::new(black_box(&model), black_box(&spec)).unwrap())
    });
    let plant = ModalPlant::new(&model, &spec).unwrap();
    c.bench_function("dense_matrices_50_modes", |b| b.iter(|| black_box(&plant).matrices()));
}

criterion_group!(benches, assembly);
criterion_main!(benches);
