//! Built-in structures that produce [`ModalModel`](crate::model::ModalModel)s:
//! the analytic simply supported beam and FE beams in bending.

pub mod analytic;
pub mod beam;
pub mod fe_beam;

pub use analytic::{simply_supported_beam, AnalyticBeamOptions};
pub use beam::{Beam, Material, RectangularSection, StructureError};
pub use fe_beam::{BeamTheory, EndCondition, FeBeam, FeBeamModes};
