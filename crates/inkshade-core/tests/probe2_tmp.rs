use glam::Vec3;
use inkshade_core::{PrepareOptions, prepare};
// Cone angles of Morton-free kd clusters: reproduce quickly via sorting faces spatially by a simple kd split.
fn split(ids: &mut [u32], cent: &[Vec3], k: usize) {
    let n = ids.len(); let m = n.div_ceil(k); if m <= 1 { return; }
    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for &f in ids.iter() { lo = lo.min(cent[f as usize]); hi = hi.max(cent[f as usize]); }
    let e = hi - lo; let ax = if e.x >= e.y && e.x >= e.z {0} else if e.y >= e.z {1} else {2};
    let left = (m/2)*k;
    ids.select_nth_unstable_by(left, |&a,&b| cent[a as usize][ax].total_cmp(&cent[b as usize][ax]));
    let (l, r) = ids.split_at_mut(left); split(l, cent, k); split(r, cent, k);
}
#[test]
fn probe2() {
    for name in ["Armadillo.ply", "armadillo-loop1.ply"] {
        let path = std::path::PathBuf::from("/work/shared/models").join(name);
        let l = inkshade_core::io::load(&path).unwrap();
        let p = prepare(l.mesh, &PrepareOptions::default()).unwrap();
        let m = &p.mesh; let t = &p.topology;
        let cent: Vec<Vec3> = m.indices.iter().map(|tri| tri.iter().map(|&i| m.positions[i as usize]).sum::<Vec3>() / 3.0).collect();
        for k in [32usize, 64, 128] {
            let mut ids: Vec<u32> = (0..m.indices.len() as u32).collect();
            split(&mut ids, &cent, k);
            let mut maxang = vec![]; let mut q90 = vec![];
            for c in ids.chunks(k) {
                let ax = c.iter().map(|&f| t.face_normals[f as usize]).sum::<Vec3>().normalize_or_zero();
                let mut angs: Vec<f32> = c.iter().map(|&f| t.face_normals[f as usize].dot(ax).clamp(-1.0,1.0).acos().to_degrees()).collect();
                angs.sort_by(f32::total_cmp);
                maxang.push(*angs.last().unwrap());
                q90.push(angs[angs.len() * 9 / 10]);
            }
            maxang.sort_by(f32::total_cmp); q90.sort_by(f32::total_cmp);
            let q = |v: &Vec<f32>, x: f64| v[((v.len() as f64 - 1.0) * x) as usize];
            let avg_sin = maxang.iter().map(|a| a.to_radians().min(1.5707).sin()).sum::<f32>() / maxang.len() as f32;
            let avg_sin90 = q90.iter().map(|a| a.to_radians().min(1.5707).sin()).sum::<f32>() / q90.len() as f32;
            eprintln!("{name} k={k}: max-angle quantiles 10/50/90%: {:.1} {:.1} {:.1}; 90%-angle: {:.1} {:.1} {:.1}; avg sin(max) {avg_sin:.3} avg sin(q90) {avg_sin90:.3}",
              q(&maxang,0.1), q(&maxang,0.5), q(&maxang,0.9), q(&q90,0.1), q(&q90,0.5), q(&q90,0.9));
        }
    }
}
