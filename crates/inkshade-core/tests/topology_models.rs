//! `prepare` on the shared real models: welded vertex, boundary, non-manifold and component
//! counts must match the independent measurements in `shared/models/README.md` (trimesh).

use std::time::Instant;

use inkshade_core::{PrepareOptions, Prepared, prepare};

/// Expected counts from the models README.
struct Expect {
    file: &'static str,
    tris: usize,
    welded: usize,
    boundary: usize,
    non_manifold: usize,
    components: usize,
}

const fn ex(
    file: &'static str,
    tris: usize,
    welded: usize,
    boundary: usize,
    non_manifold: usize,
    components: usize,
) -> Expect {
    Expect {
        file,
        tris,
        welded,
        boundary,
        non_manifold,
        components,
    }
}

const MODELS: &[Expect] = &[
    ex("Armadillo.ply", 345_944, 172_974, 0, 0, 1),
    ex("BoxAnimated.glb", 254, 88, 82, 133, 129),
    ex("DamagedHelmet.glb", 15_452, 8_661, 1_820, 7, 61),
    ex("Duck.glb", 4_212, 2_108, 0, 0, 1),
    ex("bun_zipper.ply", 69_451, 34_834, 223, 0, 1),
    ex("fandisk.obj", 12_946, 6_475, 0, 0, 1),
    ex("featuretype.STL", 3_476, 1_722, 0, 0, 1),
    ex("octagonal_pocket.ply", 3_262, 1_631, 0, 0, 1),
    ex("sphere.obj", 1_280, 642, 0, 0, 1),
    ex("spot/spot_triangulated.obj", 5_856, 2_930, 0, 0, 1),
    ex("stanford-bunny.obj", 69_451, 34_834, 223, 0, 1),
    ex("suzanne-gltf/Suzanne.gltf", 3_936, 2_012, 84, 0, 3),
    ex("suzanne.obj", 968, 505, 42, 1, 4),
    ex("teapot.obj", 6_320, 3_241, 160, 0, 4),
];

const BIG: Expect = ex("armadillo-loop1.ply", 1_383_776, 691_890, 0, 0, 1);

/// Loads and prepares `e.file`, or prints SKIP and returns `None` when the file or the loader is
/// missing.
fn load_and_prepare(e: &Expect) -> Option<(Prepared, f64, Option<f64>)> {
    let path = inkshade_testkit::model(e.file)?;
    let loaded = match inkshade_core::load(&path) {
        Ok(l) => l,
        Err(err) if err.to_string().contains("not wired yet") => {
            eprintln!("SKIP: {}: {err}", e.file);
            return None;
        }
        Err(err) => panic!("{}: {err}", e.file),
    };
    let (start, cpu0) = (Instant::now(), cpu_seconds());
    let prepared = prepare(loaded.mesh, &PrepareOptions::default())
        .unwrap_or_else(|err| panic!("{}: {err}", e.file));
    let cpu = cpu_seconds().zip(cpu0).map(|(a, b)| a - b);
    Some((prepared, start.elapsed().as_secs_f64(), cpu))
}

fn check(e: &Expect, p: &Prepared) {
    let r = &p.report;
    eprintln!("{}: {r}", e.file);
    assert_eq!(r.input_triangles, e.tris, "{}: triangles", e.file);
    assert_eq!(
        r.dropped_invalid + r.dropped_degenerate,
        0,
        "{}: dropped",
        e.file
    );
    assert_eq!(r.welded_vertices, e.welded, "{}: welded vertices", e.file);
    assert_eq!(r.boundary_edges, e.boundary, "{}: boundary edges", e.file);
    assert_eq!(
        r.non_manifold_edges, e.non_manifold,
        "{}: non-manifold edges",
        e.file
    );
    assert_eq!(r.components, e.components, "{}: components", e.file);
    assert!(
        p.mesh.validate().is_ok(),
        "{}: {:?}",
        e.file,
        p.mesh.validate()
    );
    assert!(p.mesh.normals.is_some());
    let t = &p.topology;
    assert_eq!(t.weld.len(), p.mesh.positions.len());
    assert_eq!(t.edges.len(), r.edges);
    // Each triangle contributes three edge-face incidences.
    assert_eq!(t.edge_faces.len(), 3 * p.mesh.indices.len());
    if e.boundary == 0 && e.non_manifold == 0 {
        // Closed and manifold: every edge has two faces, and the surface faces outward.
        assert_eq!(
            2 * r.edges,
            3 * p.mesh.indices.len(),
            "{}: closed edge count",
            e.file
        );
        let volume: f64 = p
            .mesh
            .indices
            .iter()
            .map(|tri| {
                let [a, b, c] = tri.map(|i| p.mesh.positions[i as usize].as_dvec3());
                a.dot(b.cross(c))
            })
            .sum();
        assert!(volume > 0.0, "{}: closed mesh faces inward", e.file);
    }
}

#[test]
fn real_models_match_the_readme_counts() {
    let mut ran = 0;
    for e in MODELS {
        if let Some((p, secs, _)) = load_and_prepare(e) {
            eprintln!("  prepare: {:.1} ms", secs * 1e3);
            check(e, &p);
            ran += 1;
        }
    }
    eprintln!("checked {ran} of {} models", MODELS.len());
}

/// CPU time (user + system, all threads) of this process in seconds, where Linux reports it.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let fields: Vec<&str> = stat.rsplit(')').next()?.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// The 1.38M-triangle benchmark model: slow in debug builds, so run it with
/// `cargo test --release -p inkshade-core --test topology_models -- --ignored --nocapture`.
///
/// The 0.8 s budget is asserted only with `INKSHADE_TIMING=1`: wall time on a shared machine
/// measures the other jobs as much as this code.
#[test]
#[ignore]
fn armadillo_loop1_matches_and_is_fast() {
    if let Some((p, secs, cpu)) = load_and_prepare(&BIG) {
        eprintln!(
            "{}: prepare {:.1} ms wall, {:.2} s CPU (all threads)",
            BIG.file,
            secs * 1e3,
            cpu.unwrap_or(f64::NAN)
        );
        check(&BIG, &p);
        if std::env::var_os("INKSHADE_TIMING").is_some() && !cfg!(debug_assertions) {
            assert!(secs < 0.8, "prepare took {secs:.3} s, budget 0.8 s");
        }
    }
}
