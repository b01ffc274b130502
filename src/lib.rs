//! # qsr-sched
//!
//! Executable, re-checkable certificates for the paper *Matrix-Scheduling of QSR-Dissipative
//! Systems* (S. Moalemi and J. R. Forbes).
//!
//! | paper | module |
//! |---|---|
//! | Definition `def:QSR-Dissipativity`, truncated inner products | [`supply`] |
//! | LTI systems, frequency response, exact ZOH simulation | [`lti`] |
//! | The KYP LMI of Lemma `eqn:QSR_LMI_Lemma` (appendix): certificates, witnesses, best indices | [`kyp`] |
//! | The modelling layer over Clarabel used by every SDP | [`lmi`] |
//! | Random valid instances for property tests | [`generators`] |
//!
//! Every certificate returned by the crate has passed a check that does not trust the SDP
//! solver which produced it (Cholesky for $P \succ 0$, a symmetric eigenvalue computation for
//! the LMI), against tolerances from [`tolerance`] scaled by the data's norm and dimension.



pub(crate) mod linalg;

pub mod lmi;
pub mod lti;
pub mod robot;
pub mod supply;
pub mod tolerance;


pub use lti::StateSpace;
pub use supply::SupplyRate;
