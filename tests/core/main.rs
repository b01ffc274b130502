//! The core suite: the objects and results of the paper (supply rates, LTI systems, LMIs,
//! scheduling matrices, the exact checker, KYP, the theorems, the registry of claims), one file
//! per area, compiled into one test binary so that a mutation test (README, "Mutation testing")
//! links one binary instead of one per area. A test is named after its area:
//! `cargo test --release --test core -- supply::`, and the expensive suites (`#[ignore]`d)
//! run with `cargo test --release --test core -- --ignored theorems::`.

#[path = "../common/mod.rs"]
mod common;

mod checker;
mod checker_input;
mod checker_reference;
mod checker_scale;
mod kyp;
mod kyp_edges;
mod kyp_levelset;
mod kyp_no_value;
mod kyp_pencil;
mod kyp_riccati;
mod kyp_soundness;
mod kyp_units;
mod kyp_witness;
mod lmi;
mod lti;
mod pseudo_commute;
mod refuted_claims;
mod registry;
mod scale;
mod scheduling;
mod scheduling_bounds;
mod special_case_kinds;
mod special_cases;
mod supply;
mod theorems;
