//! The scaling table of `docs/performance.md`: each stage of `prepare` on generated tori of 10k,
//! 100k and 1M triangles and on a 5M-triangle mesh made in memory by subdividing a 1.25M torus
//! (every triangle split in four at its edge midpoints), with the peak resident memory of
//! preparing it.
//!
//! `cargo run --release -p inkshade-core --example topology_scaling [-- --runs N]`
//!
//! Each size runs in a child process of its own (this program with `--one SIZE`), so that
//! the peak memory of one size does not carry over to the next; the peak is reset once the
//! mesh is built (Linux `clear_refs`), so it counts the mesh and what preparing it adds. Times
//! are the median of `--runs` runs (default 5) in that child.

use std::time::Duration;

use inkshade_core::procedural::torus;
use inkshade_core::topology::{PrepareTimings, prepare_timed};
use inkshade_core::{Mesh, PrepareOptions, Topology};

/// The generated sizes: name, triangles wanted.
const SIZES: [(&str, usize); 4] = [
    ("10k", 10_000),
    ("100k", 100_000),
    ("1M", 1_000_000),
    ("5M", 5_000_000),
];

/// Splits every triangle of `mesh` in four at its edges' midpoints (one shared vertex per
/// welded edge, numbered after the mesh's vertices), dropping normals, uvs and colours.
fn subdivide(mesh: &Mesh) -> Mesh {
    let topo = Topology::build(mesh, 0.0);
    let n = mesh.positions.len() as u32;
    let mut positions = mesh.positions.clone();
    positions.extend(topo.edges.iter().map(|&[a, b]| {
        0.5 * (topo.welded_positions[a as usize] + topo.welded_positions[b as usize])
    }));
    let mut indices = Vec::with_capacity(4 * mesh.indices.len());
    let mut material_ids = Vec::with_capacity(4 * mesh.indices.len());
    for ((&[a, b, c], e), &m) in mesh
        .indices
        .iter()
        .zip(&topo.face_edges)
        .zip(&mesh.material_ids)
    {
        let [ab, bc, ca] = e.map(|e| n + e);
        indices.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
        material_ids.extend([m; 4]);
    }
    Mesh {
        positions,
        indices,
        material_ids,
        materials: mesh.materials.clone(),
        ..Mesh::default()
    }
}

/// A torus of about `triangles` triangles (2 per grid cell, 2:1 sides), or for 5M, a
/// subdivided 1.25M torus.
fn mesh_of(triangles: usize) -> Mesh {
    if triangles >= 4_000_000 {
        return subdivide(&mesh_of(triangles / 4));
    }
    let cells = triangles / 2;
    let sides = ((cells as f64 / 2.0).sqrt().round() as u32).max(3);
    let rings = (cells as u32 / sides).max(3);
    let mut m = torus(1.0, 0.35, rings, sides);
    // Generated normals are part of what a loaded scan pays for.
    m.normals = None;
    m
}

/// The peak resident memory of this process in bytes (`VmHWM`), if Linux says.
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn ms(d: Duration) -> String {
    format!("{:.1}", d.as_secs_f64() * 1e3)
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v.get(v.len() / 2).copied().unwrap_or_default()
}

/// Runs one size and prints its table row.
fn one(name: &str, triangles: usize, runs: usize) {
    let mesh = mesh_of(triangles);
    let tris = mesh.indices.len();
    // Reset the peak to what is resident now (the mesh), so the peak counts preparing it.
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    let mut all: Vec<PrepareTimings> = Vec::new();
    for _ in 0..runs.max(1) {
        let (prepared, t) = prepare_timed(mesh.clone(), &PrepareOptions::default())
            .expect("a generated mesh prepares");
        std::hint::black_box(&prepared);
        drop(prepared);
        all.push(t);
    }
    let pick = |f: fn(&PrepareTimings) -> Duration| median(all.iter().map(f).collect());
    let peak = peak_rss().map_or("?".to_owned(), |b| format!("{:.0}", b as f64 / 1e6));
    println!(
        "| {name} ({tris}) | {} | {} | {} | {} | {} | {} | {} | {peak} |",
        ms(pick(|t| t.clean)),
        ms(pick(|t| t.weld)),
        ms(pick(|t| t.adjacency)),
        ms(pick(|t| t.duplicates)),
        ms(pick(|t| t.orient)),
        ms(pick(|t| t.normals)),
        ms(pick(|t| t.total())),
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs = args
        .iter()
        .position(|a| a == "--runs")
        .and_then(|i| args.get(i + 1))
        .and_then(|r| r.parse().ok())
        .unwrap_or(5);
    if let Some(i) = args.iter().position(|a| a == "--one") {
        let name = args.get(i + 1).map_or("", String::as_str);
        match SIZES.iter().find(|(n, _)| *n == name) {
            Some(&(n, t)) => one(n, t, runs),
            None => {
                eprintln!("--one takes one of 10k, 100k, 1M, 5M");
                std::process::exit(2);
            }
        }
        return;
    }
    println!(
        "| mesh (triangles) | clean ms | weld ms | adjacency ms | duplicates ms | orient ms | \
         normals ms | total ms | peak RSS MB |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let exe = std::env::current_exe().expect("the example's own path");
    for (name, _) in SIZES {
        let status = std::process::Command::new(&exe)
            .args(["--one", name, "--runs", &runs.to_string()])
            .status()
            .expect("the example runs itself");
        if !status.success() {
            eprintln!("{name}: failed ({status})");
        }
    }
}
