//! Smoothed shading normals, after the smoothed normals of Rusinkiewicz, Burns and DeCarlo,
//! "Exaggerated Shading for Depicting Shape and Detail" (SIGGRAPH 2006).
//!
//! A scan's normals carry its measurement noise, and a thresholded highlight (Eq. 5) turns
//! every bump into a fleck. Rusinkiewicz et al. smooth the normal field with a Gaussian of
//! scale `σ` over the surface before shading; we do the same with Euclidean distance: each
//! vertex's shading normal becomes the normalized sum, over the vertices `j` within `3σ` of
//! it, of `A_j exp(-d²/2σ²) n_j`, where `A_j` is a third of the area of the triangles around
//! `j` (so the result does not depend on how densely a region is sampled) and only normals
//! that agree with the vertex's own (`n_i · n_j > 0`) count, so the two sides of a thin sheet
//! do not cancel. Feature scale below `σ` leaves the shading; silhouettes and lines still
//! use the true geometry. Neighbours are found in a hash grid of cell `3σ`.
//!
//! `σ` is given relative to the bounding-box diagonal, so one value suits every model size.

use std::collections::HashMap;

use glam::{IVec3, Vec3};

use crate::mesh::Mesh;
use crate::par::prelude::*;

/// The most vertices a grid cell may hold before the radius is refused as too large for the
/// model (the sum would approach `n²`).
const MAX_WORK_PER_VERTEX: usize = 4096;

/// Why no smoothing was done.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SmoothingError {
    /// The radius is not a finite number in `[0, 0.5]`.
    #[error("smoothing radius {0} must be a fraction of the model's size in [0, 0.5], e.g. 0.01")]
    BadRadius(f32),
    /// The mesh has no normals to smooth.
    #[error("the mesh has no normals to smooth")]
    NoNormals,
    /// The radius would average thousands of vertices for each vertex.
    #[error(
        "smoothing radius {0} covers thousands of vertices around each vertex of this model; \
         use a smaller radius (e.g. 0.01)"
    )]
    TooLarge(f32),
}

/// Replaces `mesh.normals` by normals smoothed over `radius` × the bounding-box diagonal (see
/// the module docs). A radius of 0 changes nothing.
///
/// # Errors
/// [`SmoothingError`] for a bad radius, a mesh without normals, or a radius so large the
/// averaging would be quadratic; the mesh is then unchanged.
pub fn smooth_normals(mesh: &mut Mesh, radius: f32) -> Result<(), SmoothingError> {
    if !(radius.is_finite() && (0.0..=0.5).contains(&radius)) {
        return Err(SmoothingError::BadRadius(radius));
    }
    if radius == 0.0 || mesh.indices.is_empty() {
        return Ok(());
    }
    let Some(normals) = mesh.normals.as_ref() else {
        return Err(SmoothingError::NoNormals);
    };
    let Some(bounds) = mesh.bounds() else {
        return Ok(());
    };
    let sigma = radius * bounds.diagonal();
    if !(sigma.is_finite() && sigma > 0.0) {
        return Ok(());
    }
    let n = mesh.positions.len();
    let mut area = vec![0.0f32; n];
    for t in &mesh.indices {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let third = (b - a).cross(c - a).length() / 6.0;
        if third.is_finite() {
            for &i in t {
                area[i as usize] += third;
            }
        }
    }
    let cell = 3.0 * sigma;
    let key = |p: Vec3| (p / cell).floor().as_ivec3();
    let mut grid: HashMap<IVec3, Vec<u32>> = HashMap::new();
    for (i, p) in mesh.positions.iter().enumerate() {
        if area[i] > 0.0 && p.is_finite() {
            grid.entry(key(*p)).or_default().push(i as u32);
        }
    }
    if grid.values().any(|v| v.len() > MAX_WORK_PER_VERTEX) {
        return Err(SmoothingError::TooLarge(radius));
    }
    let inv = 1.0 / (2.0 * sigma * sigma);
    let reach2 = cell * cell;
    let smoothed: Vec<Vec3> = (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let (p, ni) = (mesh.positions[i], normals[i]);
            if area[i] <= 0.0 || !p.is_finite() {
                return ni;
            }
            let k = key(p);
            let mut sum = Vec3::ZERO;
            for dz in -1..=1 {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let Some(cell) = grid.get(&(k + IVec3::new(dx, dy, dz))) else {
                            continue;
                        };
                        for &j in cell {
                            let j = j as usize;
                            let d2 = mesh.positions[j].distance_squared(p);
                            let nj = normals[j];
                            if d2 <= reach2 && nj.dot(ni) > 0.0 {
                                sum += nj * (area[j] * (-d2 * inv).exp());
                            }
                        }
                    }
                }
            }
            sum.try_normalize().unwrap_or(ni)
        })
        .collect();
    mesh.normals = Some(smoothed);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural;
    use crate::topology::{PrepareOptions, prepare};

    /// A sphere with its normals tilted by a deterministic pseudo-random jitter.
    fn noisy_sphere() -> (Mesh, Vec<Vec3>) {
        let mut m = prepare(procedural::uv_sphere(48, 96), &PrepareOptions::default())
            .unwrap()
            .mesh;
        let truth: Vec<Vec3> = m.positions.iter().map(|p| p.normalize()).collect();
        let mut seed = 12345u32;
        let mut rnd = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
        };
        let noisy = truth
            .iter()
            .map(|n| (*n + Vec3::new(rnd(), rnd(), rnd()) * 0.4).normalize())
            .collect();
        m.normals = Some(noisy);
        (m, truth)
    }

    fn mean_error(m: &Mesh, truth: &[Vec3]) -> f32 {
        let n = m.normals.as_ref().unwrap();
        n.iter()
            .zip(truth)
            .map(|(a, b)| a.angle_between(*b))
            .sum::<f32>()
            / truth.len() as f32
    }

    #[test]
    fn smoothing_removes_noise_and_keeps_the_shape() {
        let (mut m, truth) = noisy_sphere();
        let before = mean_error(&m, &truth);
        smooth_normals(&mut m, 0.02).unwrap();
        let after = mean_error(&m, &truth);
        // The noise averages out; the sphere's own curvature over σ costs little.
        assert!(after < 0.35 * before, "{before} -> {after}");
        assert!(
            m.normals
                .as_ref()
                .unwrap()
                .iter()
                .all(|n| (n.length() - 1.0).abs() < 1e-4)
        );
        // Zero changes nothing; bad radii are refused and leave the mesh alone.
        let (mut m, _) = noisy_sphere();
        let orig = m.normals.clone();
        smooth_normals(&mut m, 0.0).unwrap();
        assert_eq!(m.normals, orig);
        for bad in [f32::NAN, -0.1, 0.6] {
            assert!(smooth_normals(&mut m, bad).is_err());
        }
        assert_eq!(m.normals, orig);
    }
}
