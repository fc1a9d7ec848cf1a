//! Controller design: algebraic Riccati equations (LQR, Kalman filtering).

pub mod riccati;
