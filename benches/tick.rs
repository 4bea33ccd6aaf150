//! Criterion benchmarks of the pieces of a run, on the default S_VS-P-CMC experiment (the same
//! workloads as `floatsim bench`, which also times whole experiments).

use criterion::{criterion_group, criterion_main, Criterion};
use floatsim::runs::bench::Workloads;

fn pieces(c: &mut Criterion) {
    // One frame at a time, as in a run (see `floatsim::main`): llvmpipe on the calling thread.
    if std::env::var_os("LP_NUM_THREADS").is_none() {
        std::env::set_var("LP_NUM_THREADS", "0");
    }
    let mut w = Workloads::new().expect("the built-in experiment sets up");
    c.bench_function("cmm", |b| b.iter(|| w.cmm()));
    c.bench_function("jacobians", |b| b.iter(|| w.jacobians()));
    c.bench_function("qp_level", |b| b.iter(|| w.qp_level()));
    c.bench_function("qp_level_clarabel", |b| b.iter(|| w.qp_level_clarabel()));
    c.bench_function("control_tick", |b| b.iter(|| w.control_tick()));
    c.bench_function("features", |b| b.iter(|| w.features()));
    c.bench_function("physics_step", |b| b.iter(|| w.physics_step()));
    let mut slow = c.benchmark_group("slow");
    slow.sample_size(20);
    slow.bench_function("render", |b| b.iter(|| w.render()));
    slow.finish();
}

criterion_group!(benches, pieces);
criterion_main!(benches);
