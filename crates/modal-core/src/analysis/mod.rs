pub mod closed_loop;
pub mod gramian;
pub mod kalman;
