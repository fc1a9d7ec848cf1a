//! FRF of the thesis 5.2.2.1 closed loop (simply supported beam, 6 modes,
//! IMSC pole placement of mode 1, Luenberger observer on all 6 modes at 5x:
//! 24 states) at 1000 frequencies, 1-1000 Hz. Compare with
//! `benches/frf_peers.py` (python-control's `frequency_response` on the same
//! matrices) and docs/benchmarks-frf.md.

use criterion::{criterion_group, criterion_main, Criterion};
use faer::Mat;
use modal_core::analysis::closed_loop::closed_loop;
use modal_core::analysis::frf::{
    closed_loop_frf, linspace, plant_frf, ClosedLoopOutput, LoopFrf, PlantInput, ResolventMethod,
};
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};
use std::hint::black_box;

fn frf(c: &mut Criterion) {
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
            disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
            sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap();
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let design = ImscDesign::pole_placement(
        &ctrl,
        &[ImscTarget::Damping(std::f64::consts::FRAC_1_SQRT_2)],
        Allocation::RequireExact,
    )
    .unwrap();
    let modes = [1, 2, 3, 4, 5, 6];
    let obs = luenberger(&plant, 5.0, &PlaceOptions::default()).unwrap();
    let mut k = Mat::zeros(1, 12);
    k[(0, 0)] = design.k[(0, 0)];
    k[(0, 6)] = design.k[(0, 1)];
    let freqs = linspace(1.0, 1000.0, 1000);
    let cl = closed_loop(&plant, &modes, &k, Some(&obs.l)).unwrap();

    // From the checked closed loop (as python-control starts from its
    // StateSpace): preparation and all four responses.
    c.bench_function("frf_5221_loop_structured_1000", |b| {
        b.iter(|| {
            let lf = LoopFrf::new(black_box(&plant), &modes, &k, Some(&obs.l), &cl).unwrap();
            lf.eval(black_box(&freqs)).unwrap()
        })
    });
    let lf = LoopFrf::new(&plant, &modes, &k, Some(&obs.l), &cl).unwrap();
    c.bench_function("frf_5221_loop_structured_eval_only_1000", |b| {
        b.iter(|| lf.eval(black_box(&freqs)).unwrap())
    });
    // Including the closed-loop assembly and its stability check (the
    // eigenvalues of the 24 x 24 matrix).
    c.bench_function("frf_5221_loop_structured_with_stability_1000", |b| {
        b.iter(|| {
            let cl = closed_loop(black_box(&plant), &modes, &k, Some(&obs.l)).unwrap();
            let lf = LoopFrf::new(&plant, &modes, &k, Some(&obs.l), &cl).unwrap();
            lf.eval(black_box(&freqs)).unwrap()
        })
    });
    for (name, method) in [
        ("frf_5221_resolvent_auto_1000", ResolventMethod::Auto),
        ("frf_5221_resolvent_dense_lu_1000", ResolventMethod::DenseLu),
        ("frf_5221_resolvent_hessenberg_1000", ResolventMethod::Hessenberg),
        ("frf_5221_resolvent_eigen_1000", ResolventMethod::Eigen),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| closed_loop_frf(black_box(&cl), ClosedLoopOutput::Sensors, black_box(&freqs), method).unwrap())
        });
    }
    c.bench_function("frf_5221_open_loop_modal_sum_1000", |b| {
        b.iter(|| plant_frf(black_box(&plant), PlantInput::Disturbance, black_box(&freqs)).unwrap())
    });
}

criterion_group!(benches, frf);
criterion_main!(benches);
