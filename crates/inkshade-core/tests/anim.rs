//! Animation end to end: generated skinned and morphing glTF files and BoxAnimated.glb,
//! loaded, evaluated, written into a prepared mesh, and their silhouettes checked against
//! shapes built directly.

use std::collections::HashSet;
use std::path::Path;

use glam::{Mat4, Quat, Vec2, Vec3};
use inkshade_core::anim::{Deformer, Rig};
use inkshade_core::io::{Format, LoadOptions, load_animated_bytes_with};
use inkshade_core::lines::{LineExtractor, LineKinds, LineOptions};
use inkshade_core::linework::viewpoint;
use inkshade_core::mesh::Mesh;
use inkshade_core::rescale::Rescale;
use inkshade_core::topology::{PrepareOptions, Prepared, prepare};
use inkshade_core::{Camera, CameraParams};
use inkshade_testkit::gltf::{
    CYLINDER, Corruption, Fixture, JOINT_HEIGHTS, MORPH_AXES, morph_sphere, skinned_cylinder,
};
use proptest::prelude::*;

const SIZE: u32 = 256;

fn load(glb: &[u8]) -> Result<(Mesh, Rig), String> {
    load_animated_bytes_with(
        glb,
        Path::new("fixture.glb"),
        Format::Glb,
        &LoadOptions::default(),
    )
    .map(|(l, r)| (l.mesh, r))
    .map_err(|e| e.to_string())
}

fn prepared(mesh: Mesh) -> Prepared {
    prepare(mesh, &PrepareOptions::default()).expect("prepare")
}

/// The camera every comparison uses: framing a sphere around the bent cylinder, from an angle.
fn camera(center: Vec3, radius: f32) -> Camera {
    let mut p = CameraParams::default();
    p.yaw_deg = 30.0;
    p.pitch_deg = 20.0;
    Camera::frame_sphere(center, radius, &p, SIZE, SIZE)
}

/// Silhouette edges of `p` seen by `cam`, each as its two endpoints' lowest mesh vertices.
fn silhouettes(ex: &mut LineExtractor, p: &Prepared, cam: &Camera) -> HashSet<(u32, u32)> {
    let topo = &p.topology;
    let mut rep = vec![u32::MAX; topo.welded_positions.len()];
    for (v, &w) in topo.weld.iter().enumerate().rev() {
        rep[w as usize] = v as u32;
    }
    let lines = ex
        .extract(&p.mesh, topo, &viewpoint(cam), &LineOptions::default())
        .expect("extract");
    lines
        .iter()
        .filter(|l| l.kinds.contains(LineKinds::SILHOUETTE))
        .map(|l| {
            let [a, b] = topo.edges[l.edge as usize].map(|w| rep[w as usize]);
            (a.min(b), a.max(b))
        })
        .collect()
}

fn seg_dist(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

/// The largest distance in pixels from a midpoint of an edge of `a` not in `b` to the nearest
/// edge of `b` (0 when `a ⊆ b`).
fn stray_px(a: &HashSet<(u32, u32)>, b: &HashSet<(u32, u32)>, pos: &[Vec3], cam: &Camera) -> f32 {
    let px = |v: u32| cam.project(pos[v as usize]).truncate();
    a.difference(b)
        .map(|&(u, v)| {
            let m = (px(u) + px(v)) * 0.5;
            b.iter()
                .map(|&(x, y)| seg_dist(m, px(x), px(y)))
                .fold(f32::INFINITY, f32::min)
        })
        .fold(0.0, f32::max)
}

/// The cylinder bent by the analytic joint matrices at the end of its clip: joints 1 and 2
/// each turned 45° about Z, weights renormalised.
fn bent_cylinder(f: &Fixture) -> Vec<Vec3> {
    let r = Quat::from_rotation_z(std::f32::consts::FRAC_PI_4);
    let j0 = Mat4::IDENTITY;
    let j1 = Mat4::from_translation(Vec3::Y * JOINT_HEIGHTS[1]) * Mat4::from_quat(r);
    let j2 = j1
        * Mat4::from_translation(Vec3::Y * (JOINT_HEIGHTS[2] - JOINT_HEIGHTS[1]))
        * Mat4::from_quat(r);
    let skin: Vec<Mat4> = [j0, j1, j2]
        .iter()
        .zip(JOINT_HEIGHTS)
        .map(|(j, y)| *j * Mat4::from_translation(-Vec3::Y * y))
        .collect();
    f.positions
        .iter()
        .zip(f.joints.iter().zip(&f.weights))
        .map(|(p, (j, w))| {
            let sum: f32 = w.iter().sum();
            let p = Vec3::from(*p);
            (0..4)
                .map(|k| skin[j[k] as usize].transform_point3(p) * (w[k] / sum))
                .sum()
        })
        .collect()
}

fn static_mesh(f: &Fixture, positions: Vec<Vec3>) -> Mesh {
    Mesh {
        positions,
        indices: f.indices.clone(),
        material_ids: vec![0; f.indices.len()],
        materials: vec![Default::default()],
        ..Mesh::default()
    }
}

#[test]
fn the_bent_cylinder_has_the_silhouettes_of_the_same_shape_built_statically() {
    let f = skinned_cylinder(Corruption::None);
    let (mesh, rig) = load(&f.glb).unwrap();
    assert_eq!(rig.clips.len(), 1);
    assert_eq!(rig.skins[0].joints.len(), 3);
    let mut anim = prepared(mesh);
    let mut deformer = Deformer::new(&rig, &anim, Rescale::IDENTITY).unwrap();
    let g0 = anim.topology.generation;
    let pose = rig.pose(Some(0), 1.0);
    deformer.apply(&rig, &pose, &mut anim.mesh, &mut anim.topology);
    assert_ne!(
        anim.topology.generation, g0,
        "deforming bumps the generation"
    );

    let bent = bent_cylinder(&f);
    for (v, want) in bent.iter().enumerate() {
        let got = anim.mesh.positions[v];
        assert!(got.distance(*want) < 1e-4, "vertex {v}: {got} vs {want}");
    }
    // The bend is 90°: the top of the cylinder points along -X.
    let top = anim.mesh.positions[f.positions.len() - 1];
    let (_, h) = CYLINDER;
    assert!(
        top.y < 2.0 + 1e-3 && top.x < -(h - 2.0) + 1e-3,
        "top at {top}"
    );

    let still = prepared(static_mesh(&f, bent.clone()));
    let (c, r) = still.mesh.bounding_sphere().unwrap();
    let cam = camera(c, r);
    let a = silhouettes(&mut LineExtractor::new(), &anim, &cam);
    let b = silhouettes(&mut LineExtractor::new(), &still, &cam);
    assert!(a.len() > 20, "{} silhouette edges", a.len());
    let stray = stray_px(&a, &b, &bent, &cam).max(stray_px(&b, &a, &bent, &cam));
    assert!(
        a == b || stray <= 0.5,
        "{} vs {} edges, {} differ, up to {stray} px apart",
        a.len(),
        b.len(),
        a.symmetric_difference(&b).count()
    );
}

#[test]
fn a_deformed_frame_gives_a_reused_extractor_the_silhouettes_of_a_fresh_one() {
    let f = skinned_cylinder(Corruption::None);
    let (mesh, rig) = load(&f.glb).unwrap();
    let mut anim = prepared(mesh);
    let mut deformer = Deformer::new(&rig, &anim, Rescale::IDENTITY).unwrap();
    let cam = camera(Vec3::new(-0.5, 1.5, 0.0), 2.0);
    let mut reused = LineExtractor::new();
    // Several frames on the same extractor: the first plain, the next with clusters.
    for t in [0.0, 0.0, 0.3, 0.6, 0.6, 1.0] {
        let pose = rig.pose(Some(0), t);
        deformer.apply(&rig, &pose, &mut anim.mesh, &mut anim.topology);
        let got = silhouettes(&mut reused, &anim, &cam);
        let want = silhouettes(&mut LineExtractor::new(), &anim, &cam);
        assert_eq!(got, want, "t = {t}");
    }
}

#[test]
fn deformed_normals_and_face_planes_match_a_fresh_prepare() {
    let f = skinned_cylinder(Corruption::None);
    let (mesh, rig) = load(&f.glb).unwrap();
    let mut anim = prepared(mesh);
    let mut deformer = Deformer::new(&rig, &anim, Rescale::IDENTITY).unwrap();
    let pose = rig.pose(Some(0), 1.0);
    deformer.apply(&rig, &pose, &mut anim.mesh, &mut anim.topology);
    let fresh = Topology::build(&anim.mesh, 0.0);
    for (t, (a, b)) in anim
        .topology
        .face_normals
        .iter()
        .zip(&fresh.face_normals)
        .enumerate()
    {
        assert!(a.distance(*b) < 1e-5, "face {t}");
    }
    // Vertex normals stay unit and point away from the bent axis: a side vertex's normal is
    // perpendicular to the cylinder there, so it is close to the direction to the vertex from
    // the analytic axis point, which is within the radius.
    let normals = anim.mesh.normals.as_ref().unwrap();
    assert!(normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-4));
    let mid_ring = 2 * 24;
    let ring = anim.mesh.positions[mid_ring..mid_ring + 24]
        .iter()
        .zip(&normals[mid_ring..mid_ring + 24]);
    for (k, (&p, n)) in ring.enumerate() {
        let axis = Vec3::new(0.0, p.y, 0.0);
        assert!(
            n.dot((p - axis).normalize()) > 0.95,
            "vertex {}",
            mid_ring + k
        );
    }
}

use inkshade_core::topology::Topology;

/// Points of the analytic outline of the ellipsoid with semi-axes `axes`, seen by `cam`:
/// the tangent points from the eye lie on the polar plane of the eye, a circle on the unit
/// sphere after scaling by `1 / axes`.
fn ellipsoid_outline(axes: Vec3, cam: &Camera) -> Vec<Vec2> {
    let e = cam.eye / axes;
    let d = e.length();
    let centre = e / (d * d);
    let radius = (1.0 - 1.0 / (d * d)).sqrt();
    let n = e / d;
    let u = n.any_orthonormal_vector();
    let w = n.cross(u);
    (0..8192)
        .map(|k| {
            let a = std::f32::consts::TAU * k as f32 / 8192.0;
            let x = (centre + (u * a.cos() + w * a.sin()) * radius) * axes;
            cam.project(x).truncate()
        })
        .collect()
}

#[test]
fn the_morphed_sphere_has_the_outline_of_the_analytic_ellipsoid() {
    let f = morph_sphere(48, 96);
    let (mesh, rig) = load(&f.glb).unwrap();
    assert_eq!(rig.morph_target_count(), 1);
    let mut anim = prepared(mesh);
    let mut deformer = Deformer::new(&rig, &anim, Rescale::IDENTITY).unwrap();
    let axes = Vec3::from(MORPH_AXES);
    let cam = camera(Vec3::ZERO, axes.max_element());
    // At weight 0 (t = 0) the outline is the unit sphere's, at weight 1 the ellipsoid's.
    for (t, shape) in [(0.0, Vec3::ONE), (1.0, axes)] {
        let pose = rig.pose(Some(0), t);
        assert_eq!(pose.weights[0], vec![t]);
        deformer.apply(&rig, &pose, &mut anim.mesh, &mut anim.topology);
        let outline = ellipsoid_outline(shape, &cam);
        let sil = silhouettes(&mut LineExtractor::new(), &anim, &cam);
        assert!(sil.len() > 50);
        // The outline's silhouette edges: those whose both endpoints project near the outline
        // (the others are inner folds, of which an ellipsoid has none).
        let mut worst = 0.0f32;
        for &(a, b) in &sil {
            for v in [a, b] {
                let q = cam.project(anim.mesh.positions[v as usize]).truncate();
                let d = outline
                    .iter()
                    .map(|o| o.distance(q))
                    .fold(f32::INFINITY, f32::min);
                worst = worst.max(d);
            }
        }
        assert!(
            worst <= 1.0,
            "t = {t}: a silhouette vertex is {worst} px off the outline"
        );
        // The normals follow the morph: unit, and normal to the ellipsoid.
        let normals = anim.mesh.normals.as_ref().unwrap();
        for (p, n) in anim
            .mesh
            .positions
            .iter()
            .zip(normals)
            .take(f.positions.len())
        {
            let want = (*p / (shape * shape)).normalize();
            assert!(n.dot(want) > 0.999, "normal {n} at {p}, want {want}");
        }
    }
}

#[test]
fn box_animated_moves_its_inner_box_rigidly_and_keeps_the_outer_one() {
    let Some(path) = inkshade_testkit::model("BoxAnimated.glb") else {
        return;
    };
    let data = std::fs::read(&path).unwrap();
    let (mesh, rig) = load(&data).unwrap();
    assert_eq!(rig.clips.len(), 1);
    let clip = &rig.clips[0];
    assert_eq!(clip.channels().len(), 2);
    assert!(
        (clip.duration() - 3.708_33).abs() < 1e-3,
        "{}",
        clip.duration()
    );
    let rest = mesh.positions.clone();
    let inner = rig.parts.iter().find(|p| p.mesh == 0).unwrap();
    let outer = rig.parts.iter().find(|p| p.mesh == 1).unwrap();
    let mut anim = prepared(mesh);
    let mut deformer = Deformer::new(&rig, &anim, Rescale::IDENTITY).unwrap();
    let mut highest = 0.0f32;
    for k in 0..=16 {
        let t = clip.duration() * k as f32 / 16.0;
        deformer.apply(
            &rig,
            &rig.pose(Some(0), t),
            &mut anim.mesh,
            &mut anim.topology,
        );
        let pos = &anim.mesh.positions;
        let o = outer.first_vertex..outer.first_vertex + outer.positions.len();
        for v in o {
            assert!(
                pos[v].distance(rest[v]) < 1e-5,
                "outer vertex {v} moved at {t}"
            );
        }
        let i = inner.first_vertex..inner.first_vertex + inner.positions.len();
        let (a, b) = (i.start, i.end - 1);
        let d_rest = rest[a].distance(rest[b]);
        assert!(
            (pos[a].distance(pos[b]) - d_rest).abs() < 1e-4,
            "not rigid at {t}"
        );
        let centre: Vec3 = pos[i.clone()].iter().copied().sum::<Vec3>() / i.len() as f32;
        highest = highest.max(centre.y);
    }
    // The translation channel lifts the inner box by up to 2.52 units.
    assert!(highest > 2.0, "the inner box rose only to {highest}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn corrupt_animation_data_is_an_error_naming_the_accessor(
        which in 0usize..4,
        vertex in 0usize..10_000,
        value in prop_oneof![
            Just(f32::NAN), Just(-1.0f32), Just(f32::INFINITY), -10.0f32..10.0
        ],
        index in 3u32..1000,
    ) {
        let clean = skinned_cylinder(Corruption::None);
        let n = clean.positions.len();
        let (corruption, expect) = match which {
            0 => (Corruption::SamplerIndex(index), Some("sampler")),
            1 => {
                // Key time 1 at or below key time 0 (0.0), or not finite.
                let t = if value.is_finite() { -value.abs() } else { value };
                (Corruption::KeyTime(1, t), Some("input accessor"))
            }
            2 => {
                let v = vertex % n;
                let weighted = clean.weights[v][0] > 0.0;
                (
                    Corruption::Joint(v, index.min(u16::MAX as u32) as u16),
                    weighted.then_some("JOINTS_0 accessor"),
                )
            }
            _ => {
                let bad = !value.is_finite() || value < 0.0;
                (Corruption::Weight(vertex % n, value), bad.then_some("WEIGHTS_0 accessor"))
            }
        };
        let f = skinned_cylinder(corruption);
        let result = std::panic::catch_unwind(|| load(&f.glb));
        prop_assert!(result.is_ok(), "the loader panicked on {corruption:?}");
        match (result.unwrap(), expect) {
            (Err(e), Some(word)) => {
                prop_assert!(e.contains(word), "{corruption:?}: {e}");
                prop_assert!(e.starts_with("fixture.glb"), "{e}");
            }
            (Ok(_), None) => {}
            (Err(e), None) => prop_assert!(false, "{corruption:?} refused: {e}"),
            (Ok(_), Some(_)) => prop_assert!(false, "{corruption:?} was accepted"),
        }
    }
}
