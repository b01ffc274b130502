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
//! | Section III: scheduling matrices, pseudo-commutativity (`def:pseudo_commutativity`), the construction of `lemma:AS_eq_SB`, activity, the bounds $\bar\sigma$, $\bar\nu$ | [`scheduling`] |
//! | Certify a scheduled design: found supplies, the theorems, the exact check (what `qsr-sched certify` runs) | [`certify`](mod@certify) |
//! | Sections IV–V: Lemma 1, Theorem 1, Lemmas 2–3, Corollary 1, Theorem 2, the special cases and the literature bounds | [`theorems`] |
//! | The exact dissipation checker (Van Loan integrals) and its Monte Carlo cross-check | [`checker`] |
//! | Section VI: the three-link manipulator, LQR, RK45, closed loop, scheduling signals | [`robot`] |
//! | Random valid instances for property tests | [`generators`] |
//! | The campaign: gaps between the bounds and the truth on random instances | [`campaign`] |
//!
//! Every certificate returned by the crate has passed a check that does not trust the SDP
//! solver which produced it and is sound in floating point ([`kyp::check_certificate`]:
//! shifted Cholesky factorizations with a-priori rounding bounds, including the error of
//! forming the KYP matrix); what floating point cannot prove exactly is reported as
//! `dissipative_within` with its $\eta$, never as `dissipative`.
//!
//! ## Using the library
//!
//! [`certify()`] runs what `qsr-sched certify` runs, on a [`Design`] built in Rust; the README's
//! two-lag design with Theorem 2 and the exact check (`examples/certify_two_lags.rs`):
//!
//! ```
#![doc = include_str!("../examples/certify_two_lags.rs")]
//! ```

#[cfg(feature = "figures")]
pub(crate) mod atomic;
pub mod campaign;
pub mod certify;
pub mod checker;
#[cfg(feature = "cli")]
pub mod cli;
pub mod generators;
pub mod kyp;
pub(crate) mod linalg;
pub mod lmi;
pub mod lti;
#[cfg(feature = "paper-checks")]
pub mod paper_checks;
pub mod robot;
pub mod scheduling;
pub mod supply;
pub mod theorems;
pub mod tolerance;

pub use certify::{certify, CertifyReport, CertifySettings, Design};
#[doc(hidden)]
pub use kyp::levelset::testing as __kyp_levelset_testing;
#[doc(hidden)]
pub use kyp::pencil::testing as __kyp_pencil_testing;
#[doc(hidden)]
pub use kyp::riccati::{riccati_search_hidden, riccati_storages_hidden, RiccatiCandidate};
pub use kyp::{verify, Verdict};
pub use lti::StateSpace;
pub use supply::SupplyRate;
