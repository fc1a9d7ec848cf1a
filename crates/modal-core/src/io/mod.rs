//! Readers of modal data from FE solvers.

mod fe_error;

pub use fe_error::{CdHandling, FeReadError, FeReadReport, LocalCdGrid, Normalisation};

pub mod calculix;
pub mod nastran;
