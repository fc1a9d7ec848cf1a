//! Controller and observer design: Riccati equations (LQR, Kalman),
//! pole placement, IMSC, coupled control, observers, the discrete observer
//! controller for the runtime and constrained control allocation.

pub mod allocation;
pub mod coupled;
pub mod discrete;
pub mod dyn_controller;
mod error;
pub mod force_limit;
pub mod imsc;
pub mod lqr;
pub mod observer;
pub mod place;
pub mod placement;
pub mod riccati;

pub use allocation::{AllocatingController, AllocationError, AllocationMethod, Allocator};
pub use coupled::{coupled_pole_placement, CoupledDesign};
pub use discrete::{CurrentEstimator, DiscreteDesign, DiscreteObserverGain};
pub use dyn_controller::{ControllerForm, DynController, FormConfig};
pub use error::DesignError;
pub use force_limit::{
    DesignFamily, FamilyName, ForceLimitError, ForceLimitProblem, ForceLimitSettings, ForceLimitSolution,
};
pub use imsc::{optimal_gain, Allocation, ImscDesign, ImscTarget, KeptFrequency, ModalGain};
pub use lqr::{coupled_lqr, dlqe, dlqr, energy_weighting, kalman_observer, lqe, lqr, GainSolution};
pub use observer::{luenberger, luenberger_at, ObserverDesign};
pub use place::{place, place_observer, place_observer_with, place_with, PlaceError, PlaceOptions, PlaceResult};
pub use placement::{
    Candidate, Criterion, PlacementError, PlacementProblem, PlacementSettings, Ranking, Role, Selection,
};
pub use riccati::{
    care, care_general, care_with, dare, dare_general, dare_with, CareMethod, RiccatiError, RiccatiSettings,
    RiccatiSolution,
};

/// `v` as `n` values: one value repeated, or `n` given (one per `each`, e.g.
/// `"controlled mode"`); any other length is a shape error of `arg`.
pub(crate) fn one_or_each<T: Copy>(
    v: &[T],
    n: usize,
    arg: &'static str,
    each: &str,
) -> Result<Vec<T>, crate::error::ArgumentError> {
    match v.len() {
        1 => Ok(vec![v[0]; n]),
        k if k == n => Ok(v.to_vec()),
        k => Err(crate::error::ArgumentError::Shape {
            arg: arg.into(),
            expected: format!("length 1 or {n} (one per {each})"),
            found: format!("length {k}"),
        }),
    }
}
