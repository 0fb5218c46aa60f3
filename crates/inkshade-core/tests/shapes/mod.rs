//! Analytic test shapes generated in code, for the curvature and shape-line tests.
#![allow(dead_code)]

use std::collections::HashMap;

use glam::Vec3;
use inkshade_core::mesh::{Material, Mesh};

/// Finishes a mesh: one material, one object, no normals (the topology computes them).
pub fn finish(positions: Vec<Vec3>, indices: Vec<[u32; 3]>) -> Mesh {
    let n = indices.len();
    Mesh {
        positions,
        indices,
        material_ids: vec![0; n],
        materials: vec![Material::default()],
        objects: vec!["shape".to_owned()],
        ..Mesh::default()
    }
}

/// A geodesic sphere of radius `r`: an icosahedron subdivided `level` times (20·4^level
/// triangles), vertices projected to the sphere, counter-clockwise from outside.
pub fn icosphere(level: u32, r: f32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut pos: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| Vec3::from_array(*p).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid: HashMap<(u32, u32), u32> = HashMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        let mut m = |a: u32, b: u32, pos: &mut Vec<Vec3>| {
            let key = (a.min(b), a.max(b));
            *mid.entry(key).or_insert_with(|| {
                pos.push((pos[a as usize] + pos[b as usize]).normalize());
                (pos.len() - 1) as u32
            })
        };
        for [a, b, c] in tris {
            let ab = m(a, b, &mut pos);
            let bc = m(b, c, &mut pos);
            let ca = m(c, a, &mut pos);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    finish(pos.into_iter().map(|p| p * r).collect(), tris)
}

/// An open cylinder of radius `r` around Z from `-h/2` to `h/2`, `around` segments and
/// `along` rows, normals outward.
pub fn cylinder(r: f32, h: f32, around: u32, along: u32) -> Mesh {
    let mut pos = Vec::new();
    for i in 0..=along {
        let z = -h / 2.0 + h * i as f32 / along as f32;
        for j in 0..around {
            let a = std::f32::consts::TAU * j as f32 / around as f32;
            pos.push(Vec3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    let id = |i: u32, j: u32| i * around + j % around;
    let mut tris = Vec::new();
    for i in 0..along {
        for j in 0..around {
            let (a, b, c, d) = (id(i, j), id(i, j + 1), id(i + 1, j), id(i + 1, j + 1));
            tris.push([a, b, d]);
            tris.push([a, d, c]);
        }
    }
    finish(pos, tris)
}

/// A closed surface `p(d) = radius(d) · d` over the directions of an icosphere (star-shaped).
pub fn star_shaped(level: u32, radius: impl Fn(Vec3) -> Vec3) -> Mesh {
    let mut m = icosphere(level, 1.0);
    for p in &mut m.positions {
        *p = radius(*p);
    }
    m
}

/// A height field `z = f(x, y)` over `[-s, s]²` with `n × n` cells, normals up (+Z).
pub fn height_field(s: f32, n: u32, f: impl Fn(f32, f32) -> f32) -> Mesh {
    let mut pos = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let x = -s + 2.0 * s * j as f32 / n as f32;
            let y = -s + 2.0 * s * i as f32 / n as f32;
            pos.push(Vec3::new(x, y, f(x, y)));
        }
    }
    let w = n + 1;
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let a = i * w + j;
            tris.push([a, a + 1, a + w + 1]);
            tris.push([a, a + w + 1, a + w]);
        }
    }
    finish(pos, tris)
}

/// The cube `[-h, h]³` with edges and corners rounded to radius `r` (`r < h`): the surface at
/// distance `r` from the box `[-(h-r), h-r]³`, sampled by pushing the points of a subdivided
/// cube (`n × n` cells per side) onto it. `r = 0` gives the plain box with `n × n` cells per
/// side.
pub fn rounded_box(h: f32, r: f32, n: u32) -> Mesh {
    let inner = h - r;
    let mut pos = Vec::new();
    let mut tris = Vec::new();
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    // Six faces of a grid cube [-1, 1]^3, welded by grid coordinates.
    let axes = [
        (Vec3::X, Vec3::Y, Vec3::Z),
        (-Vec3::X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::Z, Vec3::X),
        (-Vec3::Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (-Vec3::Z, Vec3::Y, Vec3::X),
    ];
    for (nrm, u, v) in axes {
        let mut ids = Vec::new();
        for i in 0..=n {
            for j in 0..=n {
                let a = -1.0 + 2.0 * j as f32 / n as f32;
                let b = -1.0 + 2.0 * i as f32 / n as f32;
                let q = nrm + u * a + v * b;
                let key = q.to_array().map(|c| (c * n as f32).round() as i64);
                let id = *index.entry(key).or_insert_with(|| {
                    // Spread the grid so that about the same number of cells covers the
                    // flat part and the fillet: map [-1, 1] to the box with a smooth warp.
                    let warp = |c: f32| {
                        let s = c.signum();
                        let t = c.abs();
                        // t in [0, 1]: flat part to t0, then the fillet.
                        let t0 = 0.6;
                        if r <= 0.0 {
                            s * h * t
                        } else if t <= t0 {
                            s * inner * t / t0
                        } else {
                            s * (inner + r * (t - t0) / (1.0 - t0))
                        }
                    };
                    let p = Vec3::new(warp(q.x), warp(q.y), warp(q.z));
                    let c = p.clamp(Vec3::splat(-inner), Vec3::splat(inner));
                    let d = p - c;
                    let surf = if d.length() > 0.0 {
                        c + d.normalize() * r
                    } else {
                        p
                    };
                    pos.push(surf);
                    (pos.len() - 1) as u32
                });
                ids.push(id);
            }
        }
        let w = n + 1;
        for i in 0..n {
            for j in 0..n {
                let a = (i * w + j) as usize;
                let (b, c, d) = (a + 1, a + w as usize, a + w as usize + 1);
                tris.push([ids[a], ids[b], ids[d]]);
                tris.push([ids[a], ids[d], ids[c]]);
            }
        }
    }
    finish(pos, tris)
}
