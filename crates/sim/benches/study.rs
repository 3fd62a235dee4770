//! Criterion benchmarks of the study engine's unit of work: one noise-study episode (the
//! trifocal law and its real-points variant, 1000 fixed iterations under 1 px noise) and one
//! basin episode (a sampled pose run to the goal ball, no rows kept).

use criterion::{criterion_group, criterion_main, Criterion};
use sim::{default_study_scenario, run_study, Shard, StudyConfig, StudyKind};
use std::hint::black_box;

fn config(kind: StudyKind, episodes: usize) -> StudyConfig {
    let mut c = StudyConfig::defaults(kind);
    c.methods = vec![servo::Method::Trifocal];
    c.episodes = episodes;
    c
}

fn bench(c: &mut Criterion) {
    let scenario = default_study_scenario().unwrap();
    let one_thread = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let noise = config(StudyKind::Noise, 1);
    c.bench_function(
        "noise episode (trifocal + real points, 1000 iterations)",
        |b| {
            b.iter(|| {
                one_thread.install(|| {
                    black_box(run_study(&noise, &scenario, Shard::WHOLE, &|| {}).unwrap())
                })
            })
        },
    );
    let basin = config(StudyKind::Basin, 8);
    c.bench_function("basin, 8 episodes (trifocal)", |b| {
        b.iter(|| {
            one_thread
                .install(|| black_box(run_study(&basin, &scenario, Shard::WHOLE, &|| {}).unwrap()))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
