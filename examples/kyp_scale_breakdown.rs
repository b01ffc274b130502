//! Timing breakdown of `verify` (the exact pencil witness search, the Riccati candidates, their
//! rigorous checks) and of `index --kind l2` on the seeded lightly damped systems of
//! `benches/kyp_scale.rs`: the level-set (frequency) side, then, for each relative back-off of
//! `certify_near` (θ = γ², 1e-9 … 1e-3), the Riccati candidates and their rigorous checks.
//! Informational (one call each, `std::time::Instant`).
//!
//! `cargo run --release --example kyp_scale_breakdown -- [n ...]` (default 10 100)

use std::time::Instant;

use nalgebra::DMatrix;
use qsr_sched::__kyp_levelset_testing::{level_set_index, LevelSet};
use qsr_sched::__kyp_pencil_testing::exact_frequency_witness;
use qsr_sched::kyp::hinf::hinf_norm;
use qsr_sched::kyp::{check_certificate, verify, KypSettings};
use qsr_sched::{riccati_storages_hidden, SupplyRate};

#[path = "../benches/support/kyp_scale.rs"]
mod kyp_scale;

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("n"))
        .collect();
    let sizes = if sizes.is_empty() {
        vec![10, 100]
    } else {
        sizes
    };
    for n in sizes {
        let sys = kyp_scale::system(n);
        let t = Instant::now();
        let g = hinf_norm(&sys).expect("stable");
        println!(
            "n = {n}: hinf_norm {:.1?} (‖G‖∞ ∈ [{:.12e}, {:.12e}])",
            t.elapsed(),
            g.lower,
            g.upper
        );
        verify_breakdown(&sys, n);
        index_breakdown(&sys);
    }
}

/// `verify` at the benchmark's supply, then its parts one by one.
fn verify_breakdown(sys: &qsr_sched::StateSpace, n: usize) {
    let sys = sys.clone();
    let (_, _, supply) = kyp_scale::instance(n);
    let t = Instant::now();
    let v = verify(&sys, &supply, &KypSettings::default()).expect("verify");
    println!("  verify at 1.05‖G‖∞: {:.1?} ({})", t.elapsed(), v.name());
    let t = Instant::now();
    let w = exact_frequency_witness(&sys, &supply).expect("pencil");
    println!(
        "    exact frequency witness search: {:.1?} (witness: {})",
        t.elapsed(),
        w.is_some()
    );
    let t = Instant::now();
    let cands = riccati_storages_hidden(&sys, &supply).unwrap_or_default();
    println!(
        "    riccati_storages: {:.1?} ({} candidates)",
        t.elapsed(),
        cands.len()
    );
    for c in cands.iter().take(4) {
        let p = (&c.p + c.p.transpose()) * 0.5;
        let t = Instant::now();
        let ok = check_certificate(&sys, &supply, &p)
            .map(|r| r.accepted)
            .unwrap_or(false);
        println!(
            "    check_certificate: {:.1?} (accepted: {ok})",
            t.elapsed()
        );
        if ok {
            break;
        }
    }
}

/// The level set of the L2 family, then the Riccati candidates and checks at each back-off.
fn index_breakdown(sys: &qsr_sched::StateSpace) {
    let sys = sys.clone();
    let z = |r, c| DMatrix::<f64>::zeros(r, c);
    let t = Instant::now();
    let ls = level_set_index(
        &sys,
        &(-DMatrix::<f64>::identity(1, 1)),
        &z(1, 1),
        &z(1, 1),
        &z(1, 1),
        &z(1, 1),
        &DMatrix::identity(1, 1),
        false,
        1e-10,
    )
    .expect("level set");
    let theta = match ls {
        LevelSet::Bracket { feasible, .. } => feasible,
        other => panic!("level set: {other:?}"),
    };
    println!(
        "  level set (L2 family): {:.1?}, θ* = {theta:e} (γ = {:.12e})",
        t.elapsed(),
        theta.sqrt()
    );
    let data_scale = sys.scale().max(1e-300);
    for beta in [1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3] {
        let th = theta + beta * theta.abs().max(data_scale * 1e-3);
        let supply = SupplyRate::l2_gain(1, 1, th.sqrt()).expect("γ > 0");
        let t = Instant::now();
        let cands = riccati_storages_hidden(&sys, &supply).unwrap_or_default();
        let t_ric = t.elapsed();
        let t = Instant::now();
        let mut accepted = None;
        for (i, c) in cands.iter().take(4).enumerate() {
            let p = (&c.p + c.p.transpose()) * 0.5;
            if check_certificate(&sys, &supply, &p)
                .map(|r| r.accepted)
                .unwrap_or(false)
            {
                accepted = Some(i);
                break;
            }
        }
        println!("  back-off {beta:e}: riccati {t_ric:.1?} ({} candidates), checks {:.1?}, accepted: {accepted:?}", cands.len(), t.elapsed());
        if accepted.is_some() {
            break;
        }
    }
}
