//! Helpers shared by the GPU tests.
#![allow(dead_code, reason = "each test file uses a different subset")]

pub mod scenes;

use glam::Vec3;
use inkshade_core::mesh::Aabb;
use inkshade_gpu::{GpuOptions, Renderer, linear_to_srgb};

/// A renderer, or `None` (after a visible SKIP line) when this machine has no wgpu adapter.
pub fn renderer() -> Option<Renderer> {
    match Renderer::new(&GpuOptions::default()) {
        Ok(r) => Some(r),
        Err(e) => {
            eprintln!("SKIP: no wgpu adapter ({e})");
            None
        }
    }
}

/// The bounds of the unit sphere.
pub fn unit_bounds() -> Aabb {
    Aabb {
        min: Vec3::splat(-1.0),
        max: Vec3::splat(1.0),
    }
}

/// A linear colour as the 8-bit sRGB the target stores.
pub fn srgb8(c: Vec3) -> [u8; 3] {
    [c.x, c.y, c.z].map(|v| (linear_to_srgb(v) * 255.0).round() as u8)
}

/// Iterates the RGB of every pixel with its coordinates.
pub fn pixels(img: &inkshade_gpu::Image) -> impl Iterator<Item = (u32, u32, [u8; 3])> + '_ {
    img.rgba8.chunks_exact(4).enumerate().map(move |(i, p)| {
        let i = i as u32;
        (i % img.width, i / img.width, [p[0], p[1], p[2]])
    })
}

/// Number of pixels whose RGB equals `c`.
pub fn count(img: &inkshade_gpu::Image, c: [u8; 3]) -> usize {
    pixels(img).filter(|(_, _, p)| *p == c).count()
}

/// Radius of a disk with `n` pixels.
pub fn disk_radius(n: usize) -> f32 {
    (n as f32 / std::f32::consts::PI).sqrt()
}
