//! Numerical building blocks of the three-link manipulator example of the paper
//! (Section VI, `sec:simulation`): plant model, reference trajectory and scheduling
//! signals, LQR design, linearizations, an RK45 integrator that reproduces the step
//! control of scipy's `solve_ivp(method="RK45")`, the scalar and matrix schedules, and the
//! scheduled closed loop. The synthesis SDP for $B_{c,i}$ is not here: [`closed_loop`] takes
//! the synthesized subcontrollers as inputs.
//!
//! All angles inside this module are in radians and all times in seconds; degrees
//! appear only in named constants transcribed from the paper's tables and in the
//! reported RMS errors (Table III is in degrees).

pub mod closed_loop;
pub mod error;
pub mod integrator;
pub mod linearization;
pub mod lqr;
pub mod manipulator;
pub mod schedules;
pub mod trajectory;

pub use error::RobotError;
