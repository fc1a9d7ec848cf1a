//! The shared bad-input table (tests/fixtures/error_kinds.json) through the
//! Rust API: each case's error must have the kind the table gives. The CLI
//! and Python run the same table (tests/python/test_error_kinds.py), so the
//! three front ends classify every case alike.

use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::lqr::kalman_observer;
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use modal_core::error::{Classify, ErrorKind};
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

const TABLE: &str = include_str!("../../../tests/fixtures/error_kinds.json");

fn beam(damping: f64) -> ModalModel {
    let opts = AnalyticBeamOptions {
        damping,
        ..AnalyticBeamOptions::default()
    };
    simply_supported_beam(&Beam::THESIS, &opts).unwrap()
}

fn plant(model: &ModalModel, sensor_node: u64) -> Result<ModalPlant, Box<dyn Classify>> {
    plant_acting_at(model, sensor_node, (11, Dof::Y))
}

/// The plant with the actuator at (node, DOF).
fn plant_acting_at(
    model: &ModalModel,
    sensor_node: u64,
    actuator: (u64, Dof),
) -> Result<ModalPlant, Box<dyn Classify>> {
    ModalPlant::new(
        model,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", actuator.0, actuator.1)],
            disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
            sensors: &[Sensor::point("sensor", sensor_node, Dof::Y, Quantity::Displacement)],
        },
    )
    .map_err(|e| Box::new(e) as Box<dyn Classify>)
}

fn boxed<T, E: Classify + 'static>(r: Result<T, E>) -> Result<(), Box<dyn Classify>> {
    r.map(|_| ()).map_err(|e| Box::new(e) as Box<dyn Classify>)
}

/// The case's call; `Err` carries the error whose kind is checked.
fn run(name: &str) -> Result<(), Box<dyn Classify>> {
    let nominal = beam(0.01);
    let p = plant(&nominal, 10)?;
    let modes = |m: &[u32]| p.split(m).unwrap().0;
    match name {
        "luenberger-factor-nan" => boxed(luenberger(&modes(&[1]), f64::NAN, &PlaceOptions::default())),
        "luenberger-factor-negative" => boxed(luenberger(&modes(&[1]), -2.0, &PlaceOptions::default())),
        "kalman-sensor-noise-negative" => boxed(kalman_observer(&modes(&[1]), &[1.0], &[-1.0])),
        "kalman-sensor-noise-zero" => boxed(kalman_observer(&modes(&[1]), &[1.0], &[0.0])),
        "kalman-undetectable-undamped" => {
            let p = plant(&beam(0.0), 11)?;
            boxed(kalman_observer(&p.split(&[1, 2]).unwrap().0, &[1.0], &[1e-12]))
        }
        "imsc-uncontrollable-mode" => boxed(ImscDesign::pole_placement(
            &modes(&[2]),
            &[ImscTarget::Damping(0.7)],
            Allocation::RequireExact,
        )),
        "imsc-damping-above-one" => boxed(ImscDesign::pole_placement(
            &modes(&[1]),
            &[ImscTarget::Damping(1.5)],
            Allocation::RequireExact,
        )),
        "sensor-unknown-node" => plant(&nominal, 99).map(|_| ()),
        "kalman-sensor-noise-wrong-length" => boxed(kalman_observer(&modes(&[1]), &[1.0], &[1.0, 2.0])),
        "imsc-damping-wrong-length" => boxed(ImscDesign::pole_placement(
            &modes(&[1]),
            &[ImscTarget::Damping(0.7), ImscTarget::Damping(0.5)],
            Allocation::RequireExact,
        )),
        "imsc-damping-nan" => boxed(ImscDesign::pole_placement(
            &modes(&[1]),
            &[ImscTarget::Damping(f64::NAN)],
            Allocation::RequireExact,
        )),
        "actuator-unknown-node" => plant_acting_at(&nominal, 10, (99, Dof::Y)).map(|_| ()),
        "actuator-unknown-dof" => plant_acting_at(&nominal, 10, (11, Dof::Z)).map(|_| ()),
        other => panic!("case {other:?} of the table has no Rust call here"),
    }
}

#[test]
fn every_case_of_the_table_has_the_tables_kind_in_rust() {
    let table: serde_json::Value = serde_json::from_str(TABLE).unwrap();
    let cases = table["cases"].as_array().unwrap();
    assert!(cases.len() >= 13, "the table holds {} cases", cases.len());
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let want = match case["kind"].as_str().unwrap() {
            "input" => ErrorKind::Input,
            "computation" => ErrorKind::Computation,
            k => panic!("{name}: unknown kind {k:?}"),
        };
        match run(name) {
            Ok(()) => panic!("{name}: no error"),
            Err(e) => assert_eq!(e.kind(), want, "{name}: {e}"),
        }
    }
}
