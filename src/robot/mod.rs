//! Numerical building blocks of the three-link manipulator example of the paper
//! (Section VI, `sec:simulation`): plant model, reference trajectory and scheduling
//! signals, LQR design, linearizations, an RK45 integrator that reproduces the step
//! control of scipy's `solve_ivp(method="RK45")`, the scalar and matrix schedules, the
//! scheduled closed loop, the synthesis SDP for $B_{c,i}$ ([`synthesis`]), the certificates
//! (KYP, Theorem 2, stability: [`certificates`]), the whole Section VI pipeline with Table III
//! ([`pipeline`]) and its figures ([`figures`]).
//!
//! All angles inside this module are in radians and all times in seconds; degrees
//! appear only in named constants transcribed from the paper's tables and in the
//! reported RMS errors (Table III is in degrees).

pub mod certificates;
pub mod closed_loop;
pub mod configuration;
pub mod error;
#[cfg(feature = "figures")]
pub mod figures;
pub mod integrator;
pub mod linearization;
pub mod lqr;
pub mod manipulator;
pub mod pipeline;
pub mod schedules;
pub mod stability;
pub mod synthesis;
pub mod trajectory;

pub use configuration::{Configuration, PublishedRow, ScheduledConfiguration};
pub use error::RobotError;
