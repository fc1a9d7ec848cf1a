pub mod closed_loop;
pub mod filters;
pub mod frf;
pub mod gramian;
pub mod kalman;
pub mod metrics;
pub mod robust;
pub mod spectral;
