//! Back-face culling of open meshes through hole patches (`inkshade_core::topology::HoleCaps`):
//! the culled frame, with its back faces drawn again where a patch faces the eye, equals the
//! unculled frame from every side, including views straight into a hole.

mod common;

use common::renderer;
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::{AaMode, ShadingParams};
use inkshade_core::mesh::Mesh;
use inkshade_core::procedural;
use inkshade_core::topology::{CapRefusal, HoleCaps, Prepared, prepare};
use inkshade_gpu::{Frame, FrameOptions, Image, Renderer};

const SIZE: u32 = 256;

/// A UV sphere (poles on ±Z) without the triangles whose centroid `cut` selects.
fn holed_sphere(cut: impl Fn(glam::Vec3) -> bool) -> Mesh {
    let mut mesh = procedural::uv_sphere(48, 96);
    let p = &mesh.positions;
    let keep: Vec<bool> = mesh
        .indices
        .iter()
        .map(|t| !cut((p[t[0] as usize] + p[t[1] as usize] + p[t[2] as usize]) / 3.0))
        .collect();
    let mut k = keep.iter();
    mesh.indices.retain(|_| *k.next().unwrap_or(&true));
    if mesh.material_ids.len() == keep.len() {
        let mut k = keep.iter();
        mesh.material_ids.retain(|_| *k.next().unwrap_or(&true));
    }
    mesh
}

fn prepared(mesh: Mesh) -> Prepared {
    prepare(mesh, &Default::default()).expect("prepare")
}

fn frame(r: &mut Renderer, mesh: &inkshade_gpu::GpuMesh, cam: &Camera) -> Frame {
    let p = {
        let mut o = ShadingParams::default();
        o.aa = AaMode::None;
        o
    };
    let opts = {
        let mut o = FrameOptions::default();
        o.width = SIZE;
        o.height = SIZE;
        o.background = [0.0; 4];
        o
    };
    r.render(mesh, cam, &p, &opts).expect("render")
}

fn differing(a: &Image, b: &Image) -> usize {
    a.rgba8
        .chunks_exact(4)
        .zip(b.rgba8.chunks_exact(4))
        .filter(|(x, y)| x != y)
        .count()
}

/// Renders `p` from around it with its patches, with none (the reference), and declared closed
/// (culling with no redraw, which is wrong where a hole shows); returns the views that culled,
/// that drew back faces again, and the most pixels that culling without the redraw changed.
fn check(
    name: &str,
    r: &mut Renderer,
    p: &Prepared,
    views: &[(f32, f32)],
) -> (usize, usize, usize) {
    let caps = HoleCaps::build(p).expect("the holes can be patched");
    let mut with = r.upload(&p.mesh).expect("upload");
    with.set_hole_caps(Some(caps));
    let plain = r.upload(&p.mesh).expect("upload");
    let mut closed = r.upload(&p.mesh).expect("upload");
    closed.set_closed(true);
    let sphere = p.mesh.bounding_sphere().expect("a sphere");
    let (mut culled, mut redrawn, mut worst_closed) = (0, 0, 0);
    for &(yaw, pitch) in views {
        let params = {
            let mut o = CameraParams::default();
            o.yaw_deg = yaw;
            o.pitch_deg = pitch;
            o
        };
        let cam = Camera::frame_sphere(sphere.0, sphere.1, &params, SIZE, SIZE);
        let reference = frame(r, &plain, &cam);
        assert!(!reference.report.culled, "{name}: no patches, no culling");
        let reference = reference.image;
        let Frame { image: img, report } = frame(r, &with, &cam);
        culled += usize::from(report.culled);
        // Culling never sends more than twice the mesh (else the frame is drawn unculled).
        let [sent, again] = report.drawn_triangles;
        assert!(
            sent + again <= 2 * p.mesh.triangle_count(),
            "{name}: {sent} + {again}"
        );
        redrawn += usize::from(!report.hole_redraw.is_empty());
        let redraw = &report.hole_redraw;
        let n = differing(&reference, &img);
        // As for closed meshes: a pixel on a silhouette may see the front face and the back
        // face folded behind it at nearly equal depth, and rounding may pick either.
        assert!(
            n <= (SIZE * SIZE / 10_000) as usize,
            "{name} yaw {yaw} pitch {pitch}: {n} pixels differ from the unculled frame \
             (culled {}, redraw {redraw:?})",
            report.culled
        );
        worst_closed = worst_closed.max(differing(&reference, &frame(r, &closed, &cam).image));
    }
    eprintln!(
        "{name}: {culled} of {} views culled, {redrawn} with a redraw; culling without it \
         changed up to {worst_closed} pixels",
        views.len()
    );
    (culled, redrawn, worst_closed)
}

fn around() -> Vec<(f32, f32)> {
    let mut v = Vec::new();
    for pitch in [-80.0, -50.0, -20.0, 0.0, 20.0, 50.0, 80.0] {
        for yaw in [0.0, 60.0, 120.0, 180.0, 240.0, 300.0] {
            v.push((yaw, pitch));
        }
    }
    v
}

#[test]
fn open_spheres_culled_with_patches_match_the_unculled_frame() {
    let Some(mut r) = renderer() else { return };
    // One flat hole at a pole; a wavy (not flat) hole and a second one on the side.
    let flat = prepared(holed_sphere(|c| c.z > 0.75));
    let wavy = prepared(holed_sphere(|c| {
        let a = c.y.atan2(c.x);
        c.z > 0.45 + 0.1 * (3.0 * a).sin() || c.y < -0.9
    }));
    // The wavy patch tilts toward more views, and two holes on different sides leave fewer
    // views that see neither; the patches face more views.
    for (name, p, least) in [("flat hole", &flat, 30), ("wavy holes", &wavy, 5)] {
        let (culled, redrawn, worst_closed) = check(name, &mut r, p, &around());
        // Some views see no patch at all, some look into a hole (and cull with a redraw, or
        // not at all when the hole fills the view), and culling without the redraw is wrong.
        assert!(culled >= least, "{name}: {culled} views culled");
        assert!(
            redrawn >= 1,
            "{name}: {redrawn} views drew back faces again"
        );
        assert!(worst_closed > 200, "{name}: {worst_closed}");
    }
}

/// [`check`] on a shared model, or `None` (after a skip line) when it or the GPU is missing.
fn check_model(file: &str, name: &str) -> Option<(usize, usize, usize)> {
    let path = inkshade_testkit::model(file)?;
    let mut r = renderer()?;
    let p = prepared(inkshade_core::load(&path).expect("load the model").mesh);
    Some(check(name, &mut r, &p, &around()))
}

#[test]
fn bunny_culled_with_patches_matches_the_unculled_frame() {
    let Some((culled, redrawn, worst_closed)) = check_model("bun_zipper.ply", "bunny") else {
        return;
    };
    assert!(culled >= 30 && redrawn >= 1, "{culled} {redrawn}");
    assert!(worst_closed > 0);
}

#[test]
fn teapot_culled_with_patches_matches_the_unculled_frame() {
    // Open seams in several parts that pass through each other (the spout enters the body):
    // parts may cross each other's patches.
    let Some((culled, _, _)) = check_model("teapot.obj", "teapot") else {
        return;
    };
    assert!(culled >= 10, "{culled}");
}

#[test]
fn what_cannot_be_patched_is_refused() {
    // A closed mesh has no holes.
    let closed = prepared(procedural::uv_sphere(16, 32));
    assert_eq!(HoleCaps::build(&closed), Err(CapRefusal::NoHoles));
    // A spike from the far side of the sphere through its hole: the patch crosses it.
    // Made as a thin cone from the south pole region up through the opening at the north.
    let mut pierced = holed_sphere(|c| c.z > 0.75);
    let base = pierced.positions.len() as u32;
    pierced.positions.extend([
        glam::Vec3::new(0.05, 0.0, -0.5),
        glam::Vec3::new(-0.05, 0.05, -0.5),
        glam::Vec3::new(-0.05, -0.05, -0.5),
        glam::Vec3::new(0.0, 0.0, 1.5),
    ]);
    if let Some(n) = pierced.normals.as_mut() {
        n.extend([glam::Vec3::Z; 4]);
    }
    if let Some(uv) = pierced.uvs.as_mut() {
        uv.extend([glam::Vec2::ZERO; 4]);
    }
    // A closed tetrahedron: its own component, so it does not stop the sphere's patch...
    let tet = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]].map(|t: [u32; 3]| t.map(|i| base + i));
    pierced.indices.extend(tet);
    if !pierced.material_ids.is_empty() {
        pierced.material_ids.extend([0; 4]);
    }
    let separate = prepared(pierced);
    assert!(
        HoleCaps::build(&separate).is_ok(),
        "another part may pass through a hole"
    );
    // ...and an inward-wound open sphere encloses no positive volume.
    let mut inward = holed_sphere(|c| c.z > 0.75);
    for t in &mut inward.indices {
        t.swap(1, 2);
    }
    if let Some(n) = inward.normals.as_mut() {
        n.iter_mut().for_each(|v| *v = -*v);
    }
    let inward = prepared(inward);
    assert_eq!(HoleCaps::build(&inward), Err(CapRefusal::NotOutward));
}
