//! Load-time benchmarks on the shared models (missing models are skipped with a SKIP line).
//!
//! `cargo bench -p inkshade-core --bench load -- --quick`

use criterion::{Criterion, criterion_group, criterion_main};
use inkshade_core::io::{Format, load_bytes};

fn bench_loaders(c: &mut Criterion) {
    let mut group = c.benchmark_group("load");
    group.sample_size(10);
    for name in [
        "stanford-bunny.obj",
        "bun_zipper.ply",
        "Armadillo.ply",
        "armadillo-loop1.ply",
    ] {
        let Some(path) = inkshade_testkit::model(name) else {
            continue;
        };
        // Read once outside the timing so the numbers are parse time, not disk time.
        let Ok(data) = std::fs::read(&path) else {
            eprintln!("SKIP: {} cannot be read", path.display());
            continue;
        };
        let Some(format) = Format::from_path(&path) else {
            continue;
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                let loaded = load_bytes(&data, &path, format);
                std::hint::black_box(loaded.map(|l| l.mesh.triangle_count()).ok())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_loaders);
criterion_main!(benches);
