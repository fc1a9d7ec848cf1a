//! Generic dense numerics that faer does not provide. No modal vocabulary.

pub mod eig;
pub mod gen_sym_eigen;
