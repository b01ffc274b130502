//! Criterion benchmarks of the KYP layer at scale (issue 8): `verify` growth up to n = 400,
//! the SDP path (`riccati: false`) side by side with the default path, and the L2-gain index.
//!
//! Instances: `benches/support/kyp_scale.rs` (seeded lightly damped systems of
//! `qsr_sched::generators::families`, 1 input, 1 output, feedthrough; the L2 supply at
//! 1.05·‖G‖∞, strictly dissipative). Every benchmarked call is checked once, outside the timing
//! loop, to return `Verdict::Dissipative` / `IndexAnswer::Certified`, so the timings measure
//! the real work.
//!
//! Run: `cargo bench --bench kyp_scale -- --warm-up-time 1 --measurement-time 3`; one group:
//! `cargo bench --bench kyp_scale -- 'verify growth'`.

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use qsr_sched::kyp::indices::{index, IndexAnswer, IndexKind};
use qsr_sched::kyp::{verify, KypSettings};
use qsr_sched::{StateSpace, SupplyRate, Verdict};

#[path = "support/kyp_scale.rs"]
mod kyp_scale;

/// A copy of `sys` built anew, so that no answer memoised on the system (its Hurwitz test) is
/// carried from one timed call to the next.
fn fresh(sys: &StateSpace) -> StateSpace {
    StateSpace::new(
        sys.a().clone(),
        sys.b().clone(),
        sys.c().clone(),
        sys.d().clone(),
    )
    .expect("a valid system stays valid")
}

fn assert_dissipative(sys: &StateSpace, supply: &SupplyRate, settings: &KypSettings, what: &str) {
    let v = verify(sys, supply, settings).expect("verify runs");
    assert!(
        matches!(v, Verdict::Dissipative(_)),
        "{what}: expected dissipative, got {}",
        v.name()
    );
}

/// `verify` with the default settings (pencil witness search, Riccati storages, rigorous check).
fn bench_verify_growth(c: &mut Criterion) {
    let settings = KypSettings::default();
    let mut g = c.benchmark_group("verify growth (lightly damped, L2 at 1.05 gain)");
    g.sample_size(10);
    for n in [10usize, 26, 50, 100, 200, 400] {
        let (sys, _, supply) = kyp_scale::instance(n);
        assert_dissipative(&sys, &supply, &settings, &format!("verify n = {n}"));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_batched(
                || fresh(&sys),
                |s| verify(&s, &supply, &settings).expect("verify"),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

/// The SDP path (`riccati: false`) and the default path on the same instances, in one group.
fn bench_sdp_vs_default(c: &mut Criterion) {
    let default = KypSettings::default();
    let sdp = KypSettings {
        riccati: false,
        ..KypSettings::default()
    };
    let mut g = c.benchmark_group("verify sdp vs default");
    g.sample_size(10);
    for n in [8usize, 16, 32] {
        let (sys, _, supply) = kyp_scale::instance(n);
        assert_dissipative(&sys, &supply, &sdp, &format!("sdp path n = {n}"));
        assert_dissipative(&sys, &supply, &default, &format!("default path n = {n}"));
        g.bench_with_input(BenchmarkId::new("sdp", n), &n, |b, _| {
            b.iter_batched(
                || fresh(&sys),
                |s| verify(&s, &supply, &sdp).expect("verify"),
                BatchSize::SmallInput,
            )
        });
        g.bench_with_input(BenchmarkId::new("default", n), &n, |b, _| {
            b.iter_batched(
                || fresh(&sys),
                |s| verify(&s, &supply, &default).expect("verify"),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

/// `index --kind l2` (level-set bracket and its certificate).
fn bench_index_l2(c: &mut Criterion) {
    let settings = KypSettings::default();
    let mut g = c.benchmark_group("index l2 (lightly damped)");
    g.sample_size(10);
    for n in [10usize, 100] {
        let sys = kyp_scale::system(n);
        let answer = index(&sys, &IndexKind::L2Gain, &settings).expect("index runs");
        assert!(
            matches!(answer, IndexAnswer::Certified(_)),
            "index l2 n = {n}: expected certified, got {answer:?}"
        );
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter_batched(
                || fresh(&sys),
                |s| index(&s, &IndexKind::L2Gain, &settings).expect("index"),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    bench_verify_growth,
    bench_sdp_vs_default,
    bench_index_l2
);
criterion_main!(benches);
