//! The thesis 5.2.2.1 set-up shared by the closed-loop tests: the 6-mode
//! simply supported beam (1 % damping), disturbance at node 6, displacement
//! sensor at node 10, actuator at node 11, mode 1 controlled by IMSC pole
//! placement to damping 1/sqrt(2).
// Each test crate uses a subset of these helpers.
#![allow(dead_code)]

/// The one test random generator (also used by the benchmarks).
pub mod rng;

use faer::Mat;
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use modal_core::model::{Dof, ModalModel};
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::sim::{ChirpKind, Signal};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

/// The design damping of mode 1.
pub const ZETA_D: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// The analytic thesis beam and its 5.2.2.1 plant (every modelled mode).
pub fn thesis_plant() -> (ModalModel, ModalPlant) {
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
    (model, plant)
}

/// The IMSC pole-placement gain K (1, 2) of mode 1 to damping [`ZETA_D`].
pub fn mode1_gain(plant: &ModalPlant) -> Mat<f64> {
    let (ctrl, _) = plant.split(&[1]).unwrap();
    ImscDesign::pole_placement(&ctrl, &[ImscTarget::Damping(ZETA_D)], Allocation::RequireExact)
        .unwrap()
        .k
}

/// The plant, the mode-1 gain K and a Luenberger observer gain L (2, 1) on
/// mode 1 with poles `factor` times the plant's.
pub fn mode1_loop(factor: f64) -> (ModalPlant, Mat<f64>, Mat<f64>) {
    let (_, plant) = thesis_plant();
    let k = mode1_gain(&plant);
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let l = luenberger(&ctrl, factor, &PlaceOptions::default()).unwrap().l;
    (plant, k, l)
}

/// The thesis chirp: 1 N, 2 Hz to 100 Hz linearly over 100 s.
pub fn thesis_chirp() -> Signal {
    Signal::Chirp {
        amplitude: 1.0,
        f0_hz: 2.0,
        f1_hz: 100.0,
        t1: 100.0,
        kind: ChirpKind::Linear,
        t0: 0.0,
    }
}
