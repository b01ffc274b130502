//! Criterion benchmarks with seeded inputs (proptest's deterministic runner drives the
//! generators of `qsr_sched::generators`, so every run measures the same instances).
//!
//! Run: `cargo bench --bench bounds` (release build; criterion reports medians).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;
use qsr_sched::generators;
use qsr_sched::kyp::indices::{index, IndexKind};
use qsr_sched::kyp::{verify, KypSettings};
use qsr_sched::{StateSpace, SupplyRate};

fn seeded<T: std::fmt::Debug>(s: impl Strategy<Value = T>) -> T {
    s.new_tree(&mut TestRunner::deterministic()).expect("strategy").current()
}

/// A supply every seeded system satisfies comfortably: Q = −I, S = 0, R = (‖G‖∞² + 1)·I... found
/// by the generator of certified instances.
fn instance(n: usize, nu: usize, ny: usize) -> (StateSpace, SupplyRate) {
    let inst = seeded(generators::dissipative_instance(n, nu, ny));
    (inst.system, inst.supply)
}

fn bench_verify(c: &mut Criterion) {
    let settings = KypSettings::default();
    let (sys, supply) = instance(6, 3, 2);
    c.bench_function("verify n=6 nu=3 ny=2", |b| b.iter(|| verify(&sys, &supply, &settings).unwrap()));
    let mut g = c.benchmark_group("verify growth (nu=3, ny=2)");
    g.sample_size(10);
    for n in [2usize, 4, 8, 16, 32] {
        let (sys, supply) = instance(n, 3, 2);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| b.iter(|| verify(&sys, &supply, &settings).unwrap()));
    }
    g.finish();
}

fn bench_l2(c: &mut Criterion) {
    let settings = KypSettings::default();
    let sys = seeded(generators::stable_system(6, 3, 2));
    c.bench_function("L2-gain bracket n=6 nu=3 ny=2", |b| b.iter(|| index(&sys, &IndexKind::L2Gain, &settings).unwrap()));
}

criterion_group!(benches, bench_verify, bench_l2);
criterion_main!(benches);
