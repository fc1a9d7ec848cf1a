//! Issue 16, "Safe at the boundaries", the core side: a discrete design with
//! a non-finite observer gain is refused naming it (it would step NaN forces
//! on the rig), and a cancelled simulation stops early.

use faer::Mat;
use modal_core::cancel::{with_token, Cancel};
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::place::PlaceOptions;
use modal_core::design::{DesignError, DiscreteDesign, DiscreteObserverGain};
use modal_core::error::{ArgumentError, Classify};
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::sim::{Integrator, Length, RunRequest};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

fn plant() -> ModalPlant {
    let model = simply_supported_beam(&Beam::THESIS, &AnalyticBeamOptions::default()).unwrap();
    ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", 11, Dof::Y)],
            disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
            sensors: &[Sensor::point("sensor", 10, Dof::Y, Quantity::Displacement)],
        },
    )
    .unwrap()
}

#[test]
fn discrete_design_refuses_a_non_finite_ld_naming_it() {
    let (ctrl, _) = plant().split(&[1]).unwrap();
    let k = ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(0.7)], Allocation::RequireExact)
        .unwrap()
        .k;
    for bad in [f64::NAN, f64::INFINITY] {
        let ld = Mat::from_fn(2, 1, |i, _| if i == 0 { bad } else { 0.1 });
        let e = DiscreteDesign::new(
            &ctrl,
            &k,
            DiscreteObserverGain::Gain(&ld),
            1e-3,
            &PlaceOptions::default(),
        )
        .unwrap_err();
        assert!(e.is_input(), "{e}");
        assert!(
            matches!(&e, DesignError::Argument(ArgumentError::NonFinite { arg }) if arg == "Ld"),
            "{e}"
        );
    }
    let ld = Mat::from_fn(2, 1, |_, _| 0.1);
    assert!(DiscreteDesign::new(
        &ctrl,
        &k,
        DiscreteObserverGain::Gain(&ld),
        1e-3,
        &PlaceOptions::default()
    )
    .is_ok());
}

#[test]
fn a_cancelled_simulation_stops_at_its_next_poll() {
    let p = plant();
    let request = || RunRequest {
        solver: Integrator::RungeKutta(modal_core::sim::Method::Rk4),
        ..RunRequest::new(1e-4, Length::Steps(100_000))
    };
    let full = request().run(&p).unwrap();
    assert_eq!(full.t.len(), 100_000);
    let token = Cancel::new();
    token.cancel();
    let cut = with_token(&token, || request().run(&p)).unwrap();
    assert!(cut.t.len() < 100_000, "{} samples", cut.t.len());
}
