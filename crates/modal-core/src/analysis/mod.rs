pub mod closed_loop;
pub mod kalman;
