//! The thesis 5.2.2.1 closed loop shared by the simulation benchmark and
//! the peer comparison: 6-mode beam (1 % damping), disturbance node 6,
//! sensor node 10, actuator node 11; mode 1 by IMSC pole placement to
//! 1/sqrt(2) with a Luenberger observer on mode 1 at 2x (stable by the
//! spillover analysis); the thesis chirp 2-100 Hz over 100 s.

use faer::Mat;
use modal_core::design::imsc::{Allocation, ImscDesign, ImscTarget};
use modal_core::design::observer::luenberger;
use modal_core::design::place::PlaceOptions;
use modal_core::model::Dof;
use modal_core::plant::{LoadPattern, ModalPlant, PlantSpec, Quantity, Sensor};
use modal_core::sim::{ChirpKind, Signal};
use modal_core::structures::{simply_supported_beam, AnalyticBeamOptions, Beam};

/// The 5.2.2.1 plant: every modelled mode, actuator node 11, disturbance
/// node 6, displacement sensor node 10.
pub fn thesis_plant() -> ModalPlant {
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

/// The plant, the gain K (1 x 2) and the observer gain L (2 x 1).
pub fn thesis_loop() -> (ModalPlant, Mat<f64>, Mat<f64>) {
    let plant = thesis_plant();
    let (ctrl, _) = plant.split(&[1]).unwrap();
    let k = ImscDesign::pole_placement(
        &ctrl,
        &[ImscTarget::Damping(std::f64::consts::FRAC_1_SQRT_2)],
        Allocation::RequireExact,
    )
    .unwrap()
    .k;
    let l = luenberger(&ctrl, 2.0, &PlaceOptions::default()).unwrap().l;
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

/// The ssb-modes12 example's loop (thesis 5.2.2.2): the 20-element
/// Timoshenko beam (6 modes, 1 % damping), actuator at node 14, disturbance
/// at node 6, displacement sensors at nodes 7 and 14; coupled pole
/// placement of modes 1-2 to 1/sqrt(2) with a Kalman observer on all 6
/// modes (process noise 1 N^2 s, sensor noise 1e-11 m^2 s). Returns the
/// plant, the gain K (1, 12) over the observer state and L (12, 2).
pub fn ssb_modes12_loop() -> (ModalPlant, Mat<f64>, Mat<f64>) {
    use modal_core::design::coupled::coupled_pole_placement;
    use modal_core::design::lqr::kalman_observer;
    use modal_core::plant::widen_gain;
    use modal_core::structures::FeBeam;
    let model = FeBeam::thesis().solve(6, 0.01).unwrap().model;
    let plant = ModalPlant::new(
        &model,
        &PlantSpec {
            modes: None,
            actuators: &[LoadPattern::point("actuator", 14, Dof::Y)],
            disturbances: &[LoadPattern::point("disturbance", 6, Dof::Y)],
            sensors: &[
                Sensor::point("sensor7", 7, Dof::Y, Quantity::Displacement),
                Sensor::point("sensor14", 14, Dof::Y, Quantity::Displacement),
            ],
        },
    )
    .unwrap();
    let (ctrl, _) = plant.split(&[1, 2]).unwrap();
    let k = coupled_pole_placement(
        &ctrl,
        &[ImscTarget::Damping(std::f64::consts::FRAC_1_SQRT_2)],
        &PlaceOptions::default(),
    )
    .unwrap()
    .k;
    let all: Vec<u32> = plant.mode_numbers().to_vec();
    let l = kalman_observer(&plant, &[1.0], &[1e-11]).unwrap().gain;
    let k = widen_gain(&k, &[1, 2], &all).unwrap();
    (plant, k, l)
}
