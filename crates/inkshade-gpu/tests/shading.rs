//! Analytic checks of the GPU shading against the paper's formulas (Eq. 1-5) and the CPU mirror
//! `inkshade_core::illum::shade`, on a unit sphere seen head-on through an orthographic camera.
//!
//! Orthographic, yaw 0: view space is world space shifted along Z, the view vector is +Z, and
//! the sphere's normal at a pixel follows from the pixel's position:
//! `n = (x, y, sqrt(1 - x² - y²))` in units of the sphere's pixel radius.

mod common;

use common::{count, disk_radius, pixels, renderer, srgb8, unit_bounds};
use glam::{Vec2, Vec3, Vec4};
use inkshade_core::camera::{Camera, CameraParams};
use inkshade_core::illum::{
    AaMode, Band, Evaluate, LightSpace, Rim, ShadingModel, ShadingParams, SpecularModel, shade,
};
use inkshade_core::mesh::{Material, Mesh, Texture};
use inkshade_core::procedural;
use inkshade_gpu::{Frame, FrameOptions, GpuError, GpuMesh, Image, RasterTuning, Renderer};

const SIZE: u32 = 512;
const BASE: Vec3 = Vec3::new(0.8, 0.3, 0.2);

fn sphere(r: &mut Renderer) -> GpuMesh {
    let mut mesh = procedural::uv_sphere(128, 256);
    mesh.materials[0].base_color = BASE.extend(1.0);
    r.upload(&mesh).expect("upload the sphere")
}

fn ortho_camera(yaw: f32) -> Camera {
    let p = {
        let mut o = CameraParams::default();
        o.ortho = true;
        o.yaw_deg = yaw;
        o
    };
    Camera::frame(unit_bounds(), &p, SIZE, SIZE)
}

fn transparent() -> FrameOptions {
    let mut o = FrameOptions::default();
    o.width = SIZE;
    o.height = SIZE;
    o.background = [0.0; 4];
    o
}

/// Toon, no highlight, no AA, head-on light.
fn flat_params(t_h: f32) -> ShadingParams {
    let mut o = ShadingParams::default();
    o.shading = ShadingModel::Toon;
    o.diffuse_threshold = t_h;
    o.specular_enabled = false;
    o.aa = AaMode::None;
    o.light = Vec3::Z;
    o.light_space = LightSpace::View;
    o
}

fn render(r: &mut Renderer, mesh: &GpuMesh, cam: &Camera, p: &ShadingParams) -> Image {
    frame(r, mesh, cam, p).image
}

/// The frame, with its report.
fn frame(r: &mut Renderer, mesh: &GpuMesh, cam: &Camera, p: &ShadingParams) -> Frame {
    r.render(mesh, cam, p, &transparent()).expect("render")
}

/// Number of pixels the sphere covers (opaque), and their radius.
fn sphere_radius(img: &Image) -> (usize, f32) {
    let n = img.rgba8.chunks_exact(4).filter(|p| p[3] == 255).count();
    (n, disk_radius(n))
}

#[test]
fn lit_disk_radius_follows_t_h() {
    let Some(mut r) = renderer() else { return };
    let mesh = sphere(&mut r);
    let cam = ortho_camera(0.0);
    for t_h in [0.5f32, -0.5, 0.0, 0.9] {
        let p = flat_params(t_h);
        let img = render(&mut r, &mesh, &cam, &p);
        let (n_sphere, big_r) = sphere_radius(&img);
        // The framing puts the unit sphere at pixels_per_unit pixels of radius.
        assert!(
            (big_r - cam.pixels_per_unit()).abs() < 1.0,
            "sphere radius {big_r} px vs camera {}",
            cam.pixels_per_unit()
        );
        let lit = srgb8(shade(&p, Vec3::Z, Vec3::Z, Vec3::Z, BASE));
        let dark = srgb8(p.ambient_light * BASE);
        let n_lit = count(&img, lit);
        let n_dark = count(&img, dark);
        // Hard thresholds: every sphere pixel has one of the two tones.
        assert_eq!(n_lit + n_dark, n_sphere, "t_h {t_h}: other colours present");
        if t_h < 0.0 {
            // The visible hemisphere has L·n >= 0 > t_h everywhere: all of it is lit.
            assert_eq!(n_lit, n_sphere, "t_h {t_h}: {n_dark} dark pixels");
        } else {
            let want = big_r * (1.0 - t_h * t_h).sqrt();
            let got = disk_radius(n_lit);
            assert!(
                (got - want).abs() <= 1.0,
                "t_h {t_h}: lit radius {got} px, expected {want} (R = {big_r})"
            );
        }
    }
}

#[test]
fn flat_colour_at_threshold_ends() {
    let Some(mut r) = renderer() else { return };
    let mesh = sphere(&mut r);
    let cam = ortho_camera(0.0);
    for (t_h, want_lit) in [(-1.0f32, true), (1.0, false)] {
        let p = {
            let mut o = flat_params(t_h);
            o.light = Vec3::new(1.0, 0.3, 0.2);
            o
        };
        let img = render(&mut r, &mesh, &cam, &p);
        let (n_sphere, _) = sphere_radius(&img);
        let want = if want_lit {
            srgb8((p.ambient_light + p.diffuse_light) * BASE)
        } else {
            srgb8(p.ambient_light * BASE)
        };
        assert_eq!(
            count(&img, want),
            n_sphere,
            "t_h {t_h}: not one flat colour"
        );
    }
}

#[test]
fn phong_highlight_disk_radius() {
    let Some(mut r) = renderer() else { return };
    let mesh = sphere(&mut r);
    let cam = ortho_camera(0.0);
    for t_s in [0.95f32, 0.5] {
        let p = {
            let mut o = flat_params(-1.0);
            o.specular_enabled = true;
            o.specular = SpecularModel::Phong;
            o.specular_threshold = t_s;
            o
        };
        let img = render(&mut r, &mesh, &cam, &p);
        let (_, big_r) = sphere_radius(&img);
        let white = srgb8(shade(&p, Vec3::Z, Vec3::Z, Vec3::Z, BASE));
        assert_eq!(white, [255; 3]);
        // Head-on: R·v = 2(n·L)² - 1 >= t_s  <=>  n_z >= sqrt((1 + t_s) / 2).
        let want = big_r * ((1.0 - t_s) / 2.0).sqrt();
        let got = disk_radius(count(&img, white));
        assert!(
            (got - want).abs() <= 1.0,
            "t_s {t_s}: highlight radius {got} px, expected {want}"
        );
    }
}

/// Compares GPU pixels with `shade` at the analytic sphere normal, skipping pixels within
/// `margin` (in dot-product units) of a band, highlight or rim edge.
fn compare_with_cpu(r: &mut Renderer, mesh: &GpuMesh, p: &ShadingParams, margin: f32) -> usize {
    let cam = ortho_camera(0.0);
    let img = render(r, mesh, &cam, p);
    let centre = cam.project(Vec3::ZERO);
    let ppu = cam.pixels_per_unit();
    let l = cam.light_view(p);
    let v = Vec3::Z;
    let mut thresholds: Vec<f32> = p.effective_bands().iter().map(|b| b.threshold).collect();
    if p.shading == ShadingModel::Phong {
        thresholds.clear();
    }
    let mut checked = 0;
    for (x, y, rgb) in pixels(&img).filter(|(x, y, _)| x % 5 == 0 && y % 5 == 0) {
        let q = Vec2::new(
            (x as f32 + 0.5 - centre.x) / ppu,
            -(y as f32 + 0.5 - centre.y) / ppu,
        );
        if q.length_squared() > 0.81 {
            continue;
        }
        let n = Vec3::new(q.x, q.y, (1.0 - q.length_squared()).sqrt());
        let ln = l.dot(n);
        let near_band = thresholds.iter().any(|t| (ln - t).abs() < margin);
        let spec = inkshade_core::illum::specular_dot(p.specular, n, l, v);
        let near_spec = p.specular_enabled
            && (p.shading == ShadingModel::Toon && (spec - p.specular_threshold).abs() < margin
                || ln.abs() < margin);
        let near_rim = p
            .rim
            .is_some_and(|rim| (1.0 - n.dot(v) - rim.threshold).abs() < margin);
        if near_band || near_spec || near_rim {
            continue;
        }
        let want = srgb8(shade(p, n, l, v, BASE));
        for c in 0..3 {
            assert!(
                (rgb[c] as i32 - want[c] as i32).abs() <= 2,
                "{:?} pixel ({x}, {y}) n {n}: GPU {rgb:?} vs CPU {want:?}",
                p.shading
            );
        }
        checked += 1;
    }
    checked
}

#[test]
fn gpu_matches_cpu_shade() {
    let Some(mut r) = renderer() else { return };
    let mesh = sphere(&mut r);
    let light = Vec3::new(1.0, 1.0, 2.0);
    let cases = [
        {
            let mut o = ShadingParams::default();
            o.aa = AaMode::None;
            o.light = light;
            o
        },
        {
            let mut o = ShadingParams::default();
            o.aa = AaMode::All;
            o.light = light;
            o
        },
        {
            let mut o = ShadingParams::default();
            o.shading = ShadingModel::Phong;
            o.aa = AaMode::None;
            o.light = light;
            o
        },
        {
            let mut o = ShadingParams::default();
            o.specular = SpecularModel::Blinn;
            o.specular_threshold = 0.97;
            o.diffuse_material = Some(Vec3::new(0.1, 0.5, 0.9));
            o.aa = AaMode::None;
            o.light = Vec3::new(-1.0, 0.5, 1.0);
            o
        },
        {
            let mut o = ShadingParams::default();
            o.bands = vec![
                Band {
                    threshold: 0.1,
                    color: Vec3::splat(0.4),
                },
                Band {
                    threshold: 0.6,
                    color: Vec3::new(1.0, 0.9, 0.8),
                },
            ];
            o.rim = Some(Rim {
                color: Vec3::new(0.0, 0.2, 0.4),
                threshold: 0.5,
                lit_only: true,
            });
            o.ambient_material = Some(Vec3::new(0.2, 0.2, 0.5));
            o.aa = AaMode::None;
            o.light = light;
            o
        },
        // The paper's per-vertex colour, Gouraud-interpolated: exact away from band edges
        // (a triangle spans up to about 0.035 in L·n and 0.07 in R·v here).
        {
            let mut o = ShadingParams::default();
            o.evaluate = Evaluate::Vertex;
            o.aa = AaMode::None;
            o.light = light;
            o
        },
    ];
    for p in &cases {
        let margin = if p.evaluate == Evaluate::Vertex {
            0.1
        } else {
            0.03
        };
        let checked = compare_with_cpu(&mut r, &mesh, p, margin);
        assert!(checked > 1000, "only {checked} pixels compared for {p:?}");
    }
}

#[test]
fn analytic_aa_softens_only_band_edges() {
    let Some(mut r) = renderer() else { return };
    let mesh = sphere(&mut r);
    let cam = ortho_camera(0.0);
    let t_h = 0.5f32;
    let hard = flat_params(t_h);
    let lit = srgb8(shade(&hard, Vec3::Z, Vec3::Z, Vec3::Z, BASE));
    let dark = srgb8(hard.ambient_light * BASE);

    // No AA: exactly three colours in the whole image (background and the two tones).
    let img = render(&mut r, &mesh, &cam, &hard);
    let mut distinct: Vec<[u8; 4]> = img
        .rgba8
        .chunks_exact(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect();
    distinct.sort_unstable();
    distinct.dedup();
    let mut want = vec![
        [0, 0, 0, 0],
        [lit[0], lit[1], lit[2], 255],
        [dark[0], dark[1], dark[2], 255],
    ];
    want.sort_unstable();
    assert_eq!(distinct, want);

    // Analytic AA only: intermediate tones appear on a ring at the band edge, nowhere else,
    // and the silhouette stays hard (no MSAA).
    let soft = {
        let mut o = hard.clone();
        o.aa = AaMode::Analytic;
        o
    };
    let img = render(&mut r, &mesh, &cam, &soft);
    let (_, big_r) = sphere_radius(&img);
    assert!(img.rgba8.chunks_exact(4).all(|p| p[3] == 0 || p[3] == 255));
    let centre = cam.project(Vec3::ZERO);
    let edge = big_r * (1.0 - t_h * t_h).sqrt();
    let mut between = 0;
    for (x, y, rgb) in pixels(&img) {
        if rgb == lit || rgb == dark || rgb == [0; 3] {
            continue;
        }
        between += 1;
        let d = Vec2::new(x as f32 + 0.5 - centre.x, y as f32 + 0.5 - centre.y).length();
        assert!(
            (d - edge).abs() < 2.0,
            "intermediate colour {rgb:?} at ({x}, {y}), {d} px from the centre; edge at {edge}"
        );
        // Between the tones, channel by channel.
        for c in 0..3 {
            let (lo, hi) = (dark[c].min(lit[c]), dark[c].max(lit[c]));
            assert!(
                rgb[c] >= lo && rgb[c] <= hi,
                "{rgb:?} outside {dark:?}..{lit:?}"
            );
        }
    }
    let circumference = std::f32::consts::TAU * edge;
    assert!(
        between as f32 > 0.5 * circumference,
        "only {between} blended pixels on an edge of {circumference} px"
    );

    // MSAA: the silhouette gets partial coverage.
    let msaa = {
        let mut o = hard;
        o.aa = AaMode::Msaa;
        o
    };
    let img = render(&mut r, &mesh, &cam, &msaa);
    let partial = img
        .rgba8
        .chunks_exact(4)
        .filter(|p| p[3] > 0 && p[3] < 255)
        .count();
    assert!(
        partial as f32 > std::f32::consts::TAU * big_r * 0.5,
        "{partial} partly covered pixels"
    );
}

#[test]
fn world_and_view_light_spaces() {
    let Some(mut r) = renderer() else { return };
    let mesh = sphere(&mut r);
    // Camera on +X looking at the sphere: world +Z is the image's left.
    let cam = ortho_camera(90.0);
    let mean_lit_x = |img: &Image, lit: [u8; 3]| {
        let xs: Vec<f32> = pixels(img)
            .filter(|(_, _, c)| *c == lit)
            .map(|(x, _, _)| x as f32)
            .collect();
        xs.iter().sum::<f32>() / xs.len().max(1) as f32
    };
    let world = {
        let mut o = flat_params(0.5);
        o.light = Vec3::Z;
        o.light_space = LightSpace::World;
        o
    };
    let lit = srgb8(shade(&world, Vec3::Z, Vec3::Z, Vec3::Z, BASE));
    let img = render(&mut r, &mesh, &cam, &world);
    assert!(mean_lit_x(&img, lit) < SIZE as f32 * 0.4);
    let view = {
        let mut o = flat_params(0.5);
        o.light = Vec3::X;
        o.light_space = LightSpace::View;
        o
    };
    let img = render(&mut r, &mesh, &cam, &view);
    assert!(mean_lit_x(&img, lit) > SIZE as f32 * 0.6);
}

/// Two quads side by side facing +Z: the left one plain, the right one textured.
fn two_quads() -> Mesh {
    let texture = Texture {
        // Two texels of each colour, so the texel-pair centres sample one colour exactly.
        width: 4,
        height: 1,
        rgba8: vec![
            128, 64, 200, 255, 128, 64, 200, 255, 10, 240, 30, 255, 10, 240, 30, 255,
        ]
        .into(),
        source: "test texture".to_owned(),
    };
    let p = |x: f32, y: f32| Vec3::new(x, y, 0.0);
    Mesh {
        positions: vec![
            p(-1.0, -1.0),
            p(0.0, -1.0),
            p(0.0, 1.0),
            p(-1.0, 1.0),
            p(0.0, -1.0),
            p(1.0, -1.0),
            p(1.0, 1.0),
            p(0.0, 1.0),
        ],
        normals: Some(vec![Vec3::Z; 8]),
        uvs: Some(vec![
            Vec2::new(0.0, 1.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 0.0),
        ]),
        colors: Some(vec![Vec4::new(1.0, 0.5, 1.0, 1.0); 8]),
        indices: vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]],
        material_ids: vec![0, 0, 1, 1],
        materials: vec![
            Material {
                name: "plain".to_owned(),
                base_color: Vec4::new(0.2, 0.6, 0.4, 1.0),
                texture: None,
            },
            Material {
                name: "textured".to_owned(),
                base_color: Vec4::ONE,
                texture: Some(texture),
            },
        ],
        objects: vec![],
    }
}

#[test]
fn materials_textures_and_vertex_colours() {
    let Some(mut r) = renderer() else { return };
    let mesh = r.upload(&two_quads()).expect("upload");
    assert_eq!(mesh.draw_count(), 2);
    let cam = ortho_camera(0.0);
    // All lit, head-on: the colour is exactly the base colour (a_l + d_l = 1).
    let p = flat_params(-1.0);
    let img = render(&mut r, &mesh, &cam, &p);
    let vc = Vec3::new(1.0, 0.5, 1.0);
    let px = |x: f32, y: f32| {
        let s = cam.project(Vec3::new(x, y, 0.0));
        img.pixel(s.x as u32, s.y as u32).expect("inside the image")
    };
    let near = |got: [u8; 4], want: [u8; 3]| {
        (0..3).all(|c| (got[c] as i32 - want[c] as i32).abs() <= 1) && got[3] == 255
    };
    let plain = srgb8(Vec3::new(0.2, 0.6, 0.4) * vc);
    assert!(
        near(px(-0.5, 0.0), plain),
        "{:?} vs {plain:?}",
        px(-0.5, 0.0)
    );
    let texel = |t: [u8; 3]| {
        let lin = Vec3::from_array(t.map(|c| inkshade_gpu::srgb_to_linear(c as f32 / 255.0)));
        srgb8(lin * vc)
    };
    // u = 0.25 and 0.75 (x = 0.25 and 0.75) lie between two texels of one colour.
    let left = texel([128, 64, 200]);
    let right = texel([10, 240, 30]);
    assert!(near(px(0.25, 0.0), left), "{:?} vs {left:?}", px(0.25, 0.0));
    assert!(
        near(px(0.75, 0.0), right),
        "{:?} vs {right:?}",
        px(0.75, 0.0)
    );
}

#[test]
fn background_and_alpha() {
    let Some(mut r) = renderer() else { return };
    let mesh = sphere(&mut r);
    let cam = ortho_camera(0.0);
    let p = flat_params(0.5);
    for (bg, want) in [
        ([0.0, 0.0, 0.0, 0.0], [0, 0, 0, 0]),
        ([0.5, 0.25, 1.0, 1.0], [188, 137, 255, 255]),
        // Straight alpha in, straight alpha out.
        ([1.0, 0.0, 0.0, 0.5], [255, 0, 0, 128]),
    ] {
        let opts = {
            let mut o = transparent();
            o.background = bg;
            o
        };
        let img = r.render(&mesh, &cam, &p, &opts).expect("render").image;
        assert_eq!(img.pixel(0, 0), Some(want), "background {bg:?}");
        assert_eq!(img.pixel(SIZE / 2, SIZE / 2).map(|c| c[3]), Some(255));
    }
}

#[test]
fn steady_frames_reuse_targets_and_repeat_exactly() {
    let Some(mut r) = renderer() else { return };
    let mesh = sphere(&mut r);
    let cam = ortho_camera(0.0);
    let p = ShadingParams::default();
    let a = render(&mut r, &mesh, &cam, &p);
    let Frame { image: b, report } = frame(&mut r, &mesh, &cam, &p);
    assert_eq!(a, b);
    let t = report.timings;
    assert!(t.render > std::time::Duration::ZERO && t.readback > std::time::Duration::ZERO);
    // Another size, then back.
    let small = Camera::frame(unit_bounds(), &CameraParams::default(), 64, 48);
    let opts = {
        let mut o = FrameOptions::default();
        o.width = 64;
        o.height = 48;
        o
    };
    let img = r
        .render(&mesh, &small, &p, &opts)
        .expect("render small")
        .image;
    assert_eq!(
        (img.width, img.height, img.rgba8.len()),
        (64, 48, 64 * 48 * 4)
    );
    assert_eq!(render(&mut r, &mesh, &cam, &p), a);
}

#[test]
fn meshes_without_normals_or_triangles() {
    let Some(mut r) = renderer() else { return };
    // The procedural cube has no normals: face normals, so the front face is one tone.
    let cube = procedural::cube();
    assert!(cube.normals.is_none());
    let mesh = r.upload(&cube).expect("upload cube");
    assert!(mesh.flat_normals());
    let cam = ortho_camera(0.0);
    let p = flat_params(0.5);
    let img = render(&mut r, &mesh, &cam, &p);
    let lit = srgb8(Material::default().base_color.truncate());
    let front = count(&img, lit);
    let (n, _) = sphere_radius(&img);
    assert_eq!(
        front, n,
        "the head-on face of the cube is not uniformly lit"
    );
    // An empty mesh renders the background.
    let empty = Mesh {
        materials: vec![Material::default()],
        ..Default::default()
    };
    let mesh = r.upload(&empty).expect("upload empty");
    let img = render(&mut r, &mesh, &cam, &p);
    assert!(img.rgba8.iter().all(|&b| b == 0));
}

#[test]
fn bad_values_are_refused() {
    let Some(mut r) = renderer() else { return };
    let mesh = sphere(&mut r);
    let cam = ortho_camera(0.0);
    for bad in [
        {
            let mut o = ShadingParams::default();
            o.diffuse_threshold = 1.5;
            o
        },
        {
            let mut o = ShadingParams::default();
            o.diffuse_threshold = -1.5;
            o
        },
        {
            let mut o = ShadingParams::default();
            o.specular_threshold = f32::NAN;
            o
        },
    ] {
        match r.render(&mesh, &cam, &bad, &transparent()) {
            Err(GpuError::InvalidParams(e)) => assert!(e.field.contains("threshold"), "{e}"),
            other => panic!("expected InvalidParams, got {other:?}"),
        }
    }
    let max = r.max_image_side();
    for (w, h) in [(0, 10), (10, 0), (max + 1, 10)] {
        let opts = {
            let mut o = FrameOptions::default();
            o.width = w;
            o.height = h;
            o
        };
        match r.render(&mesh, &cam, &ShadingParams::default(), &opts) {
            Err(e @ GpuError::InvalidSize { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(&format!("{w}x{h}")), "{msg}");
            }
            other => panic!("expected InvalidSize for {w}x{h}, got {other:?}"),
        }
    }
    // A mesh that breaks its invariants is refused at upload.
    let broken = Mesh {
        positions: vec![Vec3::ZERO],
        indices: vec![[0, 1, 2]],
        material_ids: vec![0],
        materials: vec![Material::default()],
        ..Default::default()
    };
    assert!(matches!(r.upload(&broken), Err(GpuError::InvalidMesh(_))));
}

/// Leaving out the triangles that cover no pixel centre changes no pixel of a single-sampled
/// frame, and on a dense mesh seen small it leaves out most of them; with MSAA (samples off the
/// pixel centre) nothing is left out.
#[test]
fn coverage_culling_changes_no_pixel() {
    let Some(mut r) = renderer() else { return };
    // 180,000 triangles, and a knot, framed into small frames: most triangles are sub-pixel.
    let sphere = procedural::uv_sphere(300, 300);
    let knot = procedural::torus_knot(2, 3, 600, 48);
    for (name, mesh) in [("sphere", sphere), ("knot", knot)] {
        let prepared =
            inkshade_core::topology::prepare(mesh, &Default::default()).expect("prepare");
        let mut gpu = r.upload(&prepared.mesh).expect("upload");
        gpu.set_closed(prepared.report.is_closed());
        let bounds = gpu.bounds().expect("bounds");
        for (w, h, yaw, ortho, aa) in [
            (160, 120, 20.0, false, AaMode::None),
            (97, 203, 140.0, true, AaMode::Analytic),
            (320, 240, 75.0, false, AaMode::All),
        ] {
            let params = {
                let mut o = CameraParams::default();
                o.yaw_deg = yaw;
                o.pitch_deg = 25.0;
                o.ortho = ortho;
                o
            };
            let cam = Camera::frame(bounds, &params, w, h);
            let p = {
                let mut o = ShadingParams::default();
                o.aa = aa;
                o
            };
            let opts = {
                let mut o = FrameOptions::default();
                o.width = w;
                o.height = h;
                o.background = [0.0; 4];
                o
            };
            let mut shot = |on: bool| {
                r.set_raster_tuning(RasterTuning {
                    coverage_cull: on,
                    ..RasterTuning::software()
                });
                let Frame { image, report } = r.render(&gpu, &cam, &p, &opts).expect("render");
                (image, report.drawn_triangles[0], report.samples)
            };
            let (all, sent_all, samples) = shot(false);
            let (some, sent_some, _) = shot(true);
            let what = format!("{name} {w}x{h} yaw {yaw} ortho {ortho} {aa:?}");
            let differ = all
                .rgba8
                .chunks_exact(4)
                .zip(some.rgba8.chunks_exact(4))
                .filter(|(x, y)| x != y)
                .count();
            assert_eq!(differ, 0, "{what}: {differ} pixels changed");
            assert!(
                all.rgba8.chunks_exact(4).any(|p| p[3] == 255),
                "{what}: empty"
            );
            if samples > 1 {
                assert_eq!(sent_some, sent_all, "{what}: nothing left out with MSAA");
            } else {
                assert!(
                    sent_some * 2 < sent_all,
                    "{what}: {sent_some} of {sent_all} triangles still sent"
                );
            }
        }
    }
}

/// Back-face culling of a closed mesh changes no pixel from outside (up to multisamples on
/// silhouette edges), and is not used once the camera is inside the mesh (where only back
/// faces are in view).
#[test]
fn culling_closed_meshes_keeps_the_image() {
    let Some(mut r) = renderer() else { return };
    for builtin in ["knot", "torus", "cube"] {
        let (kind, res) = procedural::Builtin::parse(builtin)
            .expect("a built-in")
            .expect("a valid resolution");
        let mesh = kind.build(res);
        let prepared =
            inkshade_core::topology::prepare(mesh, &Default::default()).expect("prepare");
        assert!(prepared.report.is_closed(), "{builtin} is closed");
        let mut open = r.upload(&prepared.mesh).expect("upload");
        let mut closed = r.upload(&prepared.mesh).expect("upload");
        open.set_closed(false);
        closed.set_closed(true);
        let bounds = closed.bounds().expect("bounds");
        let sphere = prepared.mesh.bounding_sphere().expect("a sphere");
        // Framed on the box, and on the tight sphere as the CLI frames (its near plane cuts
        // the box's own sphere, so only the tight sphere proves the mesh is beyond it).
        for (yaw, pitch, aa, tight) in [
            (30.0, 20.0, AaMode::None, false),
            (200.0, -40.0, AaMode::All, false),
            (45.0, 35.0, AaMode::None, true),
        ] {
            let p = {
                let mut o = ShadingParams::default();
                o.aa = aa;
                o
            };
            let params = {
                let mut o = CameraParams::default();
                o.yaw_deg = yaw;
                o.pitch_deg = pitch;
                o
            };
            let cam = if tight {
                Camera::frame_sphere(sphere.0, sphere.1, &params, SIZE, SIZE)
            } else {
                Camera::frame(bounds, &params, SIZE, SIZE)
            };
            let a = frame(&mut r, &open, &cam, &p);
            assert!(
                !a.report.culled,
                "a mesh not declared closed is never culled"
            );
            let a = a.image;
            let Frame { image: b, report } = frame(&mut r, &closed, &cam, &p);
            assert!(report.culled, "{builtin} yaw {yaw} tight {tight}: culled");
            // Clusters that all face away are not even sent (the image check below shows that
            // none that faces the eye is lost); the cube's 12 triangles make one cluster.
            let [sent, again] = report.drawn_triangles;
            assert!(
                (sent < closed.triangle_count() || builtin == "cube") && again == 0,
                "{builtin}: {sent} of {} sent",
                closed.triangle_count()
            );
            let differ: Vec<(usize, u8)> = a
                .rgba8
                .chunks_exact(4)
                .zip(b.rgba8.chunks_exact(4))
                .enumerate()
                .filter(|(_, (x, y))| x != y)
                .map(|(i, (x, y))| {
                    let d = x.iter().zip(y).map(|(p, q)| p.abs_diff(*q)).max();
                    (i, d.unwrap_or(0))
                })
                .collect();
            // Exact in real numbers. In the rasterizer, a pixel (or multisample) on a
            // silhouette edge sees the front face and the back face folded behind it at nearly
            // equal depth, and rounding may let the back face win there without culling.
            // Allow such pixels: at most one in 10^4, on silhouettes only.
            let worst = differ.iter().map(|d| d.1).max().unwrap_or(0);
            assert!(
                differ.len() <= (SIZE * SIZE / 10_000) as usize,
                "{builtin} yaw {yaw} {aa:?}: culling changed {} pixels (worst by {worst})",
                differ.len()
            );
        }
        // The eye at the centre of the bounding box: inside the cube, every face is a back
        // face, so a culled frame would be empty.
        if builtin == "cube" {
            let params = {
                let mut o = CameraParams::default();
                o.distance = Some(1e-3);
                o
            };
            let cam = Camera::frame(bounds, &params, SIZE, SIZE);
            let Frame { image: b, report } = frame(&mut r, &closed, &cam, &flat_params(0.5));
            assert!(!report.culled, "not culled from inside");
            let covered = b.rgba8.chunks_exact(4).filter(|p| p[3] == 255).count();
            assert_eq!(
                covered,
                (SIZE * SIZE) as usize,
                "inside the cube, all walls show"
            );
        }
    }
}

/// Warming up (any combination of settings) leaves no trace: the next frame equals the same
/// frame on a fresh renderer.
#[test]
fn warm_up_changes_nothing_visible() {
    let Some(mut fresh) = renderer() else { return };
    let Some(mut warmed) = renderer() else { return };
    let p = ShadingParams::default();
    for ortho in [false, true] {
        for textured in [false, true] {
            for strokes in [false, true] {
                let kind = inkshade_gpu::WarmUp {
                    ortho,
                    textured,
                    closed: ortho,
                    strokes,
                    surface: !strokes || ortho,
                };
                warmed.warm_up(&p, &kind).expect("warm up");
            }
        }
    }
    let a = sphere(&mut fresh);
    let b = sphere(&mut warmed);
    let cam = ortho_camera(20.0);
    let fa = render(&mut fresh, &a, &cam, &p);
    let fb = render(&mut warmed, &b, &cam, &p);
    assert_eq!((fa.width, fa.height), (SIZE, SIZE));
    assert!(
        fa.rgba8 == fb.rgba8,
        "a warmed-up renderer draws the same frame"
    );
}

/// An open mesh seen from behind is lit on the side that faces the viewer, in per-vertex
/// evaluation as in per-pixel: both flip the normal of back faces.
#[test]
fn vertex_evaluation_lights_back_faces_like_pixel_evaluation() {
    let Some(mut r) = renderer() else { return };
    let mesh = r.upload(&two_quads()).expect("upload");
    let bounds = mesh.bounds().expect("bounds");
    for yaw in [0.0, 180.0] {
        let cam = Camera::frame(
            bounds,
            &{
                let mut o = CameraParams::default();
                o.ortho = true;
                o.yaw_deg = yaw;
                o
            },
            SIZE,
            SIZE,
        );
        let mut p = flat_params(0.5);
        let pixel = render(&mut r, &mesh, &cam, &p);
        p.evaluate = Evaluate::Vertex;
        let vertex = render(&mut r, &mesh, &cam, &p);
        // Head-on light from the viewer: the visible side is lit in both modes.
        for (x, y) in [(SIZE / 4, SIZE / 2), (3 * SIZE / 4, SIZE / 2)] {
            let (a, b) = (pixel.pixel(x, y).unwrap(), vertex.pixel(x, y).unwrap());
            let diff = a
                .iter()
                .zip(&b)
                .map(|(p, q)| p.abs_diff(*q))
                .max()
                .unwrap_or(0);
            assert!(
                diff <= 2,
                "yaw {yaw} at ({x}, {y}): pixel {a:?}, vertex {b:?}"
            );
        }
    }
}
