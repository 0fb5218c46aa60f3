#[allow(dead_code, missing_docs, clippy::all)]
#[path = "/tmp/old_lines.rs"]
mod old_lines;
use glam::Vec3;
use inkshade_core::lines::*;
use inkshade_core::{PrepareOptions, prepare};
fn cpu_ms() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap();
    let rest = stat.rsplit_once(')').unwrap().1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) * 10.0
}
fn sched_ns() -> f64 {
    let mut t = 0.0;
    for e in std::fs::read_dir("/proc/self/task").unwrap() {
        let p = e.unwrap().path().join("schedstat");
        if let Ok(s) = std::fs::read_to_string(p) {
            t += s.split_whitespace().next().unwrap().parse::<f64>().unwrap();
        }
    }
    t
}
#[test]
fn probe() {
    let names: Vec<String> = std::env::var("PROBE_MODELS").map(|s| s.split(',').map(String::from).collect()).unwrap_or(vec!["stanford-bunny.obj".into(), "Armadillo.ply".into(), "armadillo-loop1.ply".into()]);
    for name in names {
        let path = std::path::PathBuf::from("/work/shared/models").join(&name);
        let l = inkshade_core::io::load(&path).unwrap();
        let p = prepare(l.mesh, &PrepareOptions::default()).unwrap();
        let b = p.mesh.bounds().unwrap();
        let (c, r) = (b.center(), b.diagonal() * 0.5);
        let opts = LineOptions::default();
        let mut ex = LineExtractor::new();
        let mut old = old_lines::LineExtractor::new();
        for _ in 0..2 {
            let (t, c0) = (std::time::Instant::now(), cpu_ms());
            ex.prepare_static(&p.mesh, &p.topology, &opts).unwrap();
            let (w, c1) = (t.elapsed(), cpu_ms());
            old.prepare_static(&p.mesh, &p.topology, &old_lines::LineOptions::default()).unwrap();
            eprintln!("{name}: prepare new {:?} ({} cpu ms), old {:?} ({} cpu ms)", w, c1 - c0, t.elapsed() - w, cpu_ms() - c1);
        }
        let frames: usize = std::env::var("PROBE_FRAMES").ok().and_then(|s| s.parse().ok()).unwrap_or(64);
        let eyes: Vec<Vec3> = (0..frames).map(|k| { let a = k as f32 * 0.7; c + Vec3::new(a.cos(), 0.45, a.sin()).normalize() * r * 3.0 }).collect();
        let rounds: usize = std::env::var("PROBE_ROUNDS").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
        let cold = std::env::var_os("PROBE_COLD").is_some();
        let mut junk: Vec<u64> = if cold { vec![1; 8 << 20] } else { vec![] };
        let sleep = std::env::var_os("PROBE_SLEEP").is_some();
        let mut flush = |junk: &mut Vec<u64>| { for x in junk.iter_mut() { *x = x.wrapping_mul(3); } std::hint::black_box(&junk); if sleep { std::thread::sleep(std::time::Duration::from_millis(30)); } };
        for round in 0..rounds {
            let (mut tn, mut to) = (vec![], vec![]);
            let mut sched: Vec<f64> = vec![];
            let (mut cn, mut co) = (0.0, 0.0);
            let (mut m, mut f, mut e, mut n) = (0, 0, 0, 0);
            for eye in &eyes {
                if cold { flush(&mut junk); }
                let old_only = std::env::var_os("PROBE_OLD_ONLY").is_some();
                let (t, c0) = (std::time::Instant::now(), sched_ns());
                let a = if old_only { 0 } else { ex.extract(&p.mesh, &p.topology, &Viewpoint::Perspective { eye: *eye }, &opts).unwrap().len() };
                tn.push(t.elapsed().as_secs_f64() * 1e3); let dc = (sched_ns() - c0) / 1e6; cn += dc; sched.push(dc);
                let s = ex.stats();
                m += s.mixed_clusters; f += s.faces_tested; e += s.edges_tested; n = s.clusters;
                if std::env::var_os("PROBE_NEW_ONLY").is_some() { continue; }
                if cold { flush(&mut junk); }
                let (t, c0) = (std::time::Instant::now(), cpu_ms());
                let bb = old.extract(&p.mesh, &p.topology, &old_lines::Viewpoint::Perspective { eye: *eye }, &old_lines::LineOptions::default()).unwrap().len();
                to.push(t.elapsed().as_secs_f64() * 1e3); co += cpu_ms() - c0;
                if !old_only { assert_eq!(a, bb); }
            }
            tn.sort_by(f64::total_cmp); to.sort_by(f64::total_cmp); sched.sort_by(f64::total_cmp);
            eprintln!("SCHED min {:.3} p10 {:.3} med {:.3}", sched[0], sched[frames / 10], sched[frames / 2]);
            let fr = frames as f64;
            eprintln!("{name} r{round}: clusters {n} mixed {:.3} faces {:.3} edges {:.3}; new best {:.2} med {:.2} cpu {:.2}; old best {:.2} med {:.2} cpu {:.2}",
                m as f64 / fr / n as f64, f as f64 / fr / p.mesh.indices.len() as f64, e as f64 / fr / p.topology.edges.len() as f64,
                tn[0], tn[frames/2], cn / fr, to.first().copied().unwrap_or(0.0), to.get(frames/2).copied().unwrap_or(0.0), co / fr);
        }
    }
}
