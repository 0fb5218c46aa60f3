//! Loader tests: every shared model against the README's triangle counts, and small hand-made
//! fixtures for each format feature and failure mode.

use std::path::{Path, PathBuf};

use base64::Engine as _;
use glam::{Vec2, Vec3, Vec4};

use inkshade_core::io::{Format, LoadError, Location, load, load_bytes};
use inkshade_core::{Loaded, Mesh};

/// Loads a shared model, or prints a skip line and returns `None` when it is missing.
fn model(name: &str) -> Option<Loaded> {
    let path = inkshade_testkit::model(name)?;
    let t = std::time::Instant::now();
    let loaded = load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    eprintln!(
        "{name}: {} tris, {} verts, {:?}, warnings {:?}",
        loaded.mesh.triangle_count(),
        loaded.mesh.vertex_count(),
        t.elapsed(),
        loaded.warnings
    );
    loaded.mesh.validate().unwrap();
    Some(loaded)
}

#[test]
fn shared_models_match_readme_triangle_counts() {
    let expected = [
        ("Armadillo.ply", 345_944),
        ("BoxAnimated.glb", 254),
        ("DamagedHelmet.glb", 15_452),
        ("Duck.glb", 4_212),
        ("bun_zipper.ply", 69_451),
        ("fandisk.obj", 12_946),
        ("featuretype.STL", 3_476),
        ("octagonal_pocket.ply", 3_262),
        ("sphere.obj", 1_280),
        ("spot/spot_triangulated.obj", 5_856),
        ("stanford-bunny.obj", 69_451),
        ("suzanne-gltf/Suzanne.gltf", 3_936),
        ("suzanne.obj", 968),
        ("teapot.obj", 6_320),
    ];
    for (name, tris) in expected {
        let Some(l) = model(name) else { continue };
        assert_eq!(l.mesh.triangle_count(), tris, "{name}");
        assert!(!l.mesh.materials.is_empty());
    }
}

#[test]
fn shared_model_attributes() {
    if let Some(l) = model("suzanne-gltf/Suzanne.gltf") {
        assert!(l.mesh.normals.is_some() && l.mesh.uvs.is_some());
        let tex = l.mesh.materials.iter().find_map(|m| m.texture.as_ref());
        let tex = tex.expect("Suzanne has a base colour texture");
        assert_eq!(tex.rgba8.len(), (tex.width * tex.height * 4) as usize);
        // Unit normals after the node transform.
        let n = l.mesh.normals.as_ref().unwrap();
        assert!(n.iter().all(|v| (v.length() - 1.0).abs() < 1e-3));
    }
    if let Some(l) = model("Duck.glb") {
        assert!(l.mesh.materials.iter().any(|m| m.texture.is_some()));
        assert!(l.mesh.uvs.is_some() && l.mesh.normals.is_some());
    }
    if let Some(l) = model("DamagedHelmet.glb") {
        // The base colour texture is an embedded JPEG.
        let tex = l.mesh.materials.iter().find_map(|m| m.texture.as_ref());
        let tex = tex.expect("DamagedHelmet has a base colour texture");
        assert_eq!(tex.rgba8.len(), (tex.width * tex.height * 4) as usize);
        assert!(l.mesh.uvs.is_some() && l.mesh.normals.is_some());
    }
    if let Some(l) = model("spot/spot_triangulated.obj") {
        let uvs = l.mesh.uvs.as_ref().expect("spot has uvs");
        // The file's UVs lie in about [-0.05, 1.0] (a little outside the unit square).
        assert!(
            uvs.iter()
                .all(|t| (-0.1..=1.1).contains(&t.x) && (-0.1..=1.1).contains(&t.y))
        );
        assert_eq!(uvs.len(), l.mesh.vertex_count());
        assert!(l.mesh.normals.is_none());
    }
    if let Some(l) = model("bun_zipper.ply") {
        assert!(l.mesh.normals.is_none() && l.mesh.colors.is_none());
        // File vertices are kept, unreferenced ones included.
        assert_eq!(l.mesh.vertex_count(), 35_947);
    }
    if let Some(l) = model("suzanne.obj") {
        assert!(l.mesh.normals.is_some());
        let b = l.mesh.bounds().unwrap();
        assert!(b.min.x > -4.0 && b.max.x < -1.0, "{b:?}");
    }
    if let Some(l) = model("stanford-bunny.obj") {
        assert_eq!(l.mesh.vertex_count(), 35_947);
    }
    if let Some(l) = model("featuretype.STL") {
        assert_eq!(l.mesh.vertex_count(), 3 * 3_476);
        assert_eq!(l.format, "STL binary");
    }
}

#[test]
fn large_binary_ply_loads() {
    if let Some(l) = model("armadillo-loop1.ply") {
        assert_eq!(l.mesh.triangle_count(), 1_383_776);
        assert_eq!(l.mesh.vertex_count(), 691_890);
    }
}

fn obj(text: &str) -> Result<Loaded, LoadError> {
    load_bytes(text.as_bytes(), Path::new("mem.obj"), Format::Obj)
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("inkshade-loaders-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn srgb(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn png_bytes(w: u32, h: u32, rgba: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().unwrap();
    writer.write_image_data(rgba).unwrap();
    writer.finish().unwrap();
    out
}

#[test]
fn obj_crlf_negative_indices_quads_groups_missing_mtl() {
    let text = "# test\r\nmtllib missing.mtl\r\no cube\r\nv 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nv 0 1 0\r\n\
                v 5 5 5\r\ng side a\r\nf -5 -4 -3 -2\r\ng side b\r\nusemtl red\r\nf 1 2 \\\r\n 3\r\n\
                frobnicate 1 2\r\ns off\r\nf 1 3 4";
    let l = obj(text).unwrap();
    let m = &l.mesh;
    assert_eq!(m.vertex_count(), 5, "unreferenced vertex 5 is kept");
    assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 3]]);
    assert_eq!(m.objects, vec!["cube", "side a", "side b"]);
    assert!(m.uvs.is_none() && m.normals.is_none());
    // Faces before `usemtl` use the default material, the others the (undefined) "red".
    assert_eq!(m.materials[m.material_ids[0] as usize].name, "default");
    assert_eq!(m.materials[m.material_ids[2] as usize].name, "red");
    let w = l.warnings.join("\n");
    assert!(w.contains("missing.mtl"), "{w}");
    assert!(w.contains("frobnicate") && w.contains("1 unknown"), "{w}");
    assert!(w.contains("red"), "{w}");
}

#[test]
fn obj_attributes_are_deduplicated_and_v_flipped() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0.25\nvt 0 1\nvn 0 0 1\n\
                f 1/1/1 2/2/1 3/3/1\nf 3/3/1 2/2/1 4/2/1\n";
    let l = obj(text).unwrap();
    let m = &l.mesh;
    // Unique (v, vt, vn) tuples: 1/1/1, 2/2/1, 3/3/1, 4/2/1.
    assert_eq!(m.vertex_count(), 4);
    assert_eq!(m.indices, vec![[0, 1, 2], [2, 1, 3]]);
    let uvs = m.uvs.as_ref().unwrap();
    assert_eq!(uvs[1], Vec2::new(1.0, 0.75));
    assert_eq!(uvs[0], Vec2::new(0.0, 1.0));
    assert_eq!(m.normals.as_ref().unwrap()[3], Vec3::Z);
    assert_eq!(m.positions[3], Vec3::new(1.0, 1.0, 0.0));
}

#[test]
fn obj_vertex_colours_and_v_slash_slash_vn() {
    let text = "v 0 0 0 1 0 0.5\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nvn 0 0 1\nf 1//1 2//1 3//1\n";
    let m = obj(text).unwrap().mesh;
    let c = m.colors.as_ref().unwrap();
    assert_eq!(c.len(), 3);
    assert!((c[0].z - srgb(0.5)).abs() < 1e-6 && c[0].x == 1.0);
    assert!(m.uvs.is_none());
    assert_eq!(m.normals.as_ref().unwrap().len(), 3);
}

#[test]
fn obj_with_mtl_kd_and_textures() {
    let dir = temp_dir("mtl");
    let texels = [
        255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 128,
    ];
    std::fs::write(dir.join("my tex.png"), png_bytes(2, 2, &texels)).unwrap();
    std::fs::write(
        dir.join("mat.mtl"),
        "newmtl red\nKd 1 0 0\nd 0.5\nmap_Kd -s 1 1 1 my tex.png\n\nnewmtl blue\nKd 0 0 1\n\
         map_Kd nowhere.png\n",
    )
    .unwrap();
    let obj_path = dir.join("m.obj");
    std::fs::write(
        &obj_path,
        "mtllib mat.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\nusemtl blue\nf 1 3 2\n",
    )
    .unwrap();
    let l = load(&obj_path).unwrap();
    let m = &l.mesh;
    assert_eq!(m.materials.len(), 2);
    let red = &m.materials[m.material_ids[0] as usize];
    assert_eq!(red.name, "red");
    assert_eq!(red.base_color, Vec4::new(1.0, 0.0, 0.0, 0.5));
    let tex = red.texture.as_ref().expect("texture decoded");
    assert_eq!((tex.width, tex.height), (2, 2));
    assert_eq!(&tex.rgba8[..], texels);
    let blue = &m.materials[m.material_ids[1] as usize];
    assert_eq!(blue.base_color, Vec4::new(0.0, 0.0, 1.0, 1.0));
    assert!(blue.texture.is_none());
    assert!(
        l.warnings.iter().any(|w| w.contains("nowhere.png")),
        "{:?}",
        l.warnings
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn obj_errors_name_the_line() {
    let e = obj("v 0 0 0\nv 1 abc 0\n").unwrap_err();
    assert_eq!(e.location, Location::Line(2));
    assert!(e.message.contains("abc"), "{e}");
    let e = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\n\n\nf 1 x 3\n").unwrap_err();
    assert_eq!(e.location, Location::Line(6));
    let e = obj("v 0 0\n").unwrap_err();
    assert_eq!(e.location, Location::Line(1));
    let e = obj("v 0 0 0\nv 1 0 0\n").unwrap_err();
    assert!(e.message.contains("no triangles"), "{e}");
    let e = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n").unwrap_err();
    assert!(
        e.message.contains("every triangle") && e.message.contains("index 9"),
        "{e}"
    );
}

#[test]
fn obj_bad_triangles_are_dropped_with_one_warning() {
    let l =
        obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv nan 0 0\nf 1 2 3\nf 1 2 7\nf 1 2 0\nf 1 2 4\nf 2 3 4\n")
            .unwrap();
    assert_eq!(l.mesh.indices, vec![[0, 1, 2]]);
    assert_eq!(l.mesh.vertex_count(), 4);
    let range: Vec<_> = l
        .warnings
        .iter()
        .filter(|w| w.contains("do not exist"))
        .collect();
    assert_eq!(range.len(), 1);
    assert!(range[0].starts_with("dropped 2 triangle"), "{}", range[0]);
    let nan: Vec<_> = l.warnings.iter().filter(|w| w.contains("NaN")).collect();
    assert_eq!(nan.len(), 1);
    assert!(nan[0].contains("dropped 2 triangle"), "{}", nan[0]);
}

fn ply(bytes: &[u8]) -> Result<Loaded, LoadError> {
    load_bytes(bytes, Path::new("mem.ply"), Format::Ply)
}

#[test]
fn ply_ascii_quads_and_colours() {
    let text = "ply\r\nformat ascii 1.0\r\ncomment hi\r\nobj_info x\r\nelement vertex 4\r\n\
                property float x\r\nproperty float y\r\nproperty float z\r\nproperty uchar red\r\n\
                property uchar green\r\nproperty uchar blue\r\nelement face 2\r\n\
                property list uchar int vertex_indices\r\nend_header\r\n\
                0 0 0 255 0 0\r\n1 0 0 0 255 0\r\n1 1 0 0 0 128\r\n0 1 0 10 20 30\r\n\
                4 0 1 2 3\r\n3 0 2 3\r\n";
    let l = ply(text.as_bytes()).unwrap();
    let m = &l.mesh;
    assert_eq!(l.format, "PLY ASCII");
    assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
    let c = m.colors.as_ref().unwrap();
    assert_eq!(c[0], Vec4::new(1.0, 0.0, 0.0, 1.0));
    assert!((c[2].z - srgb(128.0 / 255.0)).abs() < 1e-6);
    assert_eq!(m.positions[2], Vec3::new(1.0, 1.0, 0.0));
}

/// A binary PLY with mixed property types, an extra face property, a skipped list element and
/// normals/uvs, in either byte order.
fn binary_ply(be: bool) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_{}_endian 1.0\nelement vertex 4\nproperty double x\nproperty float y\n\
         property int16 z\nproperty uchar quality\nproperty float nx\nproperty float ny\n\
         property float nz\nproperty float s\nproperty float t\nelement edge 1\n\
         property list ushort short vertex_pair\nelement face 2\nproperty uchar intensity\n\
         property list uchar uint vertex_indices\nend_header\n",
        if be { "big" } else { "little" }
    )
    .into_bytes();
    macro_rules! put {
        ($v:expr) => {
            out.extend_from_slice(&if be {
                $v.to_be_bytes()
            } else {
                $v.to_le_bytes()
            })
        };
    }
    let verts = [
        (0.0f64, 0.0f32, 0i16),
        (1.0, 0.0, 0),
        (1.0, 1.0, 2),
        (0.0, 1.0, 0),
    ];
    for (i, (x, y, z)) in verts.into_iter().enumerate() {
        put!(x);
        put!(y);
        put!(z);
        out.push(7);
        put!(0.0f32);
        put!(0.0f32);
        put!(1.0f32);
        put!(i as f32 * 0.25);
        put!(0.25f32);
    }
    put!(2u16);
    put!(0i16);
    put!(1i16);
    for face in [[0u32, 1, 2, 3].as_slice(), &[3, 2, 1]] {
        out.push(9);
        out.push(face.len() as u8);
        for &i in face {
            put!(i);
        }
    }
    out
}

#[test]
fn ply_binary_both_byte_orders() {
    let le = ply(&binary_ply(false)).unwrap();
    let be = ply(&binary_ply(true)).unwrap();
    assert_eq!(le.format, "PLY binary little-endian");
    assert_eq!(be.format, "PLY binary big-endian");
    assert_eq!(le.mesh, be.mesh);
    let m = &le.mesh;
    assert_eq!(m.indices, vec![[0, 1, 2], [0, 2, 3], [3, 2, 1]]);
    assert_eq!(m.positions[2], Vec3::new(1.0, 1.0, 2.0));
    assert_eq!(m.normals.as_ref().unwrap()[1], Vec3::Z);
    assert_eq!(m.uvs.as_ref().unwrap()[2], Vec2::new(0.5, 0.75));
}

#[test]
fn ply_truncated_binary_reports_byte_offset() {
    let full = binary_ply(false);
    for cut in [full.len() - 3, full.len() - 20, full.len() - 60] {
        let e = ply(&full[..cut]).unwrap_err();
        let Location::Byte(at) = e.location else {
            panic!("{e}")
        };
        assert!(at as usize <= cut, "{e}");
        assert!(e.message.contains("truncated"), "{e}");
    }
    let e = ply(
        b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                 property float z\nend_header\n0 0 0\n1 0 0\n1 1",
    )
    .unwrap_err();
    assert_eq!(e.location, Location::Line(10), "{e}");
    let e = ply(b"ply\nformat binary_middle_endian 1.0\nend_header\n").unwrap_err();
    assert_eq!(e.location, Location::Line(2));
    let e =
        ply(b"ply\nformat ascii 1.0\nelement vertex 1\nproperty flt x\nend_header\n").unwrap_err();
    assert_eq!(e.location, Location::Line(4));
}

#[test]
fn ply_tristrips() {
    let text = "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\n\
                property float z\nelement tristrips 1\nproperty list int int vertex_indices\n\
                end_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 2 0\n1 2 0\n9 0 1 2 3 -1 2 3 4 5\n";
    let m = ply(text.as_bytes()).unwrap().mesh;
    assert_eq!(m.indices, vec![[0, 1, 2], [2, 1, 3], [2, 3, 4], [4, 3, 5]]);
    // Alternating winding keeps every triangle facing the same way.
    for t in 0..m.triangle_count() {
        assert_eq!(m.face_normal(t), Vec3::Z, "triangle {t}");
    }
}

fn stl_binary(header: &[u8], tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut out = vec![b' '; 80];
    out[..header.len()].copy_from_slice(header);
    out.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        out.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

#[test]
fn stl_binary_with_solid_header() {
    let tris = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ];
    let data = stl_binary(b"solid looks like ascii", &tris);
    assert_eq!(Format::sniff(&data), Some(Format::Stl));
    let l = load_bytes(&data, Path::new("a.stl"), Format::Stl).unwrap();
    assert_eq!(l.format, "STL binary");
    assert_eq!(l.mesh.vertex_count(), 6);
    assert_eq!(l.mesh.indices, vec![[0, 1, 2], [3, 4, 5]]);
    assert_eq!(l.mesh.positions[4], Vec3::new(1.0, 1.0, 0.0));
    // One byte short: neither binary nor valid ASCII.
    let e = load_bytes(&data[..data.len() - 1], Path::new("a.stl"), Format::Stl).unwrap_err();
    assert!(
        e.message.contains("should be 184 bytes") && e.message.contains("183"),
        "{e}"
    );
}

#[test]
fn stl_binary_with_trailing_bytes_loads_the_declared_triangles() {
    let tris = [
        [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        [[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
    ];
    for header in [&b"binary"[..], &b"solid but binary"[..]] {
        let mut data = stl_binary(header, &tris);
        data.extend_from_slice(&[0xAB; 37]);
        let l = load_bytes(&data, Path::new("a.stl"), Format::Stl).unwrap();
        assert_eq!(l.format, "STL binary");
        assert_eq!(l.mesh.indices, vec![[0, 1, 2], [3, 4, 5]]);
        assert_eq!(l.mesh.positions[4], Vec3::new(1.0, 1.0, 0.0));
        assert!(
            l.warnings
                .iter()
                .any(|w| w.contains("37 bytes longer") && !w.contains("truncated")),
            "{:?}",
            l.warnings
        );
    }
}

#[test]
fn stl_ascii_multiple_solids_crlf() {
    let text = "solid one\r\n  facet normal 0 0 1\r\n    outer loop\r\n      vertex 0 0 0\r\n\
                \tvertex 1 0 0\r\n      vertex 0 1 0\r\n    endloop\r\n  endfacet\r\nendsolid one\r\n\
                solid two\r\nfacet normal 0 0 0\r\nouter loop\r\nvertex 0 0 1\r\nvertex 1 0 1\r\n\
                vertex 0 1 1\r\nendloop\r\nendfacet\r\nendsolid";
    let l = load_bytes(text.as_bytes(), Path::new("a.stl"), Format::Stl).unwrap();
    assert_eq!(l.format, "STL ASCII");
    assert_eq!(l.mesh.triangle_count(), 2);
    assert_eq!(l.mesh.vertex_count(), 6);
    assert_eq!(l.mesh.positions[3], Vec3::new(0.0, 0.0, 1.0));
    assert_eq!(l.mesh.objects, vec!["one", "two"]);
    let e = load_bytes(
        b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 zero 0\n",
        Path::new("a.stl"),
        Format::Stl,
    )
    .unwrap_err();
    assert_eq!(e.location, Location::Line(4));
}

/// Buffer for the glTF fixtures: 5 positions, 6 u16 indices, a sparse u16 index and a sparse
/// VEC3 value.
fn gltf_buffer() -> Vec<u8> {
    let mut b = Vec::new();
    for p in [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.5, 1.5, 0.0],
    ] {
        for c in p {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2, 2, 1, 3] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b.extend_from_slice(&3u16.to_le_bytes());
    b.extend_from_slice(&[0, 0]);
    for c in [5.0f32, 5.0, 0.0] {
        b.extend_from_slice(&c.to_le_bytes());
    }
    assert_eq!(b.len(), 88);
    b
}

fn gltf_json(buffer: &str) -> String {
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "scene": 0,
  "scenes": [{{"nodes": [0, 2, 3, 4]}}],
  "nodes": [
    {{"name": "root", "scale": [2, 2, 2], "children": [1]}},
    {{"name": "child", "translation": [1, 0, 0], "mesh": 0}},
    {{"name": "strip", "mesh": 1}},
    {{"name": "fan", "mesh": 2, "scale": [-1, 1, 1]}},
    {{"name": "points", "mesh": 3}}
  ],
  "meshes": [
    {{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1}}]}},
    {{"primitives": [{{"attributes": {{"POSITION": 2}}, "mode": 5}}]}},
    {{"primitives": [{{"attributes": {{"POSITION": 3}}, "mode": 6, "material": 0}}]}},
    {{"primitives": [{{"attributes": {{"POSITION": 2}}, "mode": 0}}]}}
  ],
  "materials": [{{"name": "orange", "pbrMetallicRoughness": {{"baseColorFactor": [1, 0.5, 0, 1]}}}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
      "min": [0, 0, 0], "max": [1, 1, 0],
      "sparse": {{"count": 1, "indices": {{"bufferView": 2, "componentType": 5123}},
                  "values": {{"bufferView": 3}}}}}},
    {{"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}},
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]}},
    {{"bufferView": 0, "componentType": 5126, "count": 5, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1.5, 0]}}
  ],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 60}},
    {{"buffer": 0, "byteOffset": 60, "byteLength": 12}},
    {{"buffer": 0, "byteOffset": 72, "byteLength": 2}},
    {{"buffer": 0, "byteOffset": 76, "byteLength": 12}}
  ],
  "buffers": [{{"byteLength": 88{buffer}}}]
}}"#
    )
}

fn check_gltf_fixture(l: &Loaded) {
    let m = &l.mesh;
    // 2 indexed triangles + 2 strip + 3 fan; the points primitive is skipped with a warning.
    assert_eq!(m.triangle_count(), 7);
    assert!(
        l.warnings.iter().any(|w| w.contains("point or line")),
        "{:?}",
        l.warnings
    );
    assert_eq!(m.objects, vec!["child", "strip", "fan", "points"]);
    // root scale 2 after child translation (1,0,0): p' = 2 (p + (1,0,0)); vertex 3 is sparse.
    assert_eq!(m.positions[0], Vec3::new(2.0, 0.0, 0.0));
    assert_eq!(m.positions[2], Vec3::new(2.0, 2.0, 0.0));
    assert_eq!(m.positions[3], Vec3::new(12.0, 10.0, 0.0));
    assert_eq!(m.indices[0], [0, 1, 2]);
    // Strip triangles 2 and 3 keep one winding (+z).
    assert_eq!(m.indices[2], [4, 5, 6]);
    assert_eq!(m.face_normal(2), Vec3::Z);
    assert_eq!(m.face_normal(3), Vec3::Z);
    // The fan is mirrored in x; the flipped winding keeps its front face at +z.
    assert_eq!(m.positions[9], Vec3::new(-1.0, 0.0, 0.0));
    assert_eq!(m.face_normal(4), Vec3::Z);
    let orange = &m.materials[m.material_ids[4] as usize];
    assert_eq!(orange.name, "orange");
    assert_eq!(orange.base_color, Vec4::new(1.0, 0.5, 0.0, 1.0));
    assert_eq!(m.materials[m.material_ids[0] as usize].name, "default");
}

#[test]
fn gltf_data_uri_sparse_strip_fan_hierarchy() {
    let b64 = base64::engine::general_purpose::STANDARD.encode(gltf_buffer());
    for mime in ["application/octet-stream", "application/gltf-buffer"] {
        let json = gltf_json(&format!(r#", "uri": "data:{mime};base64,{b64}""#));
        let l = load_bytes(json.as_bytes(), Path::new("a.gltf"), Format::Gltf).unwrap();
        assert_eq!(l.format, "glTF");
        check_gltf_fixture(&l);
    }
}

fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = b"glTF".to_vec();
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

#[test]
fn glb_with_bin_chunk_and_truncation() {
    let data = glb(&gltf_json(""), &gltf_buffer());
    assert_eq!(Format::sniff(&data), Some(Format::Glb));
    let l = load_bytes(&data, Path::new("a.glb"), Format::Glb).unwrap();
    assert_eq!(l.format, "glTF binary (.glb)");
    check_gltf_fixture(&l);
    let e = load_bytes(&data[..data.len() - 10], Path::new("a.glb"), Format::Glb).unwrap_err();
    assert_eq!(e.location, Location::Byte(8), "{e}");
    let e = load_bytes(&data[..10], Path::new("a.glb"), Format::Glb).unwrap_err();
    assert!(matches!(e.location, Location::Byte(_)), "{e}");
}

#[test]
fn gltf_remote_and_missing_buffers_are_errors() {
    let json = gltf_json(r#", "uri": "https://example.com/a.bin""#);
    let e = load_bytes(json.as_bytes(), Path::new("a.gltf"), Format::Gltf).unwrap_err();
    assert!(e.message.contains("remote URIs are not fetched"), "{e}");
    let json = gltf_json(r#", "uri": "no%20such.bin""#);
    let e = load_bytes(json.as_bytes(), Path::new("a.gltf"), Format::Gltf).unwrap_err();
    assert!(e.message.contains("no such.bin"), "{e}");
    let e = load_bytes(b"{\"asset\": ", Path::new("a.gltf"), Format::Gltf).unwrap_err();
    assert!(matches!(e.location, Location::Line(1)), "{e}");
}

#[test]
fn gltf_external_buffer_with_percent_encoded_name() {
    let dir = temp_dir("gltf");
    std::fs::write(dir.join("my buffer.bin"), gltf_buffer()).unwrap();
    let path = dir.join("scene.GLTF");
    std::fs::write(&path, gltf_json(r#", "uri": "my%20buffer.bin""#)).unwrap();
    let l = load(&path).unwrap();
    check_gltf_fixture(&l);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn format_from_path_and_sniff() {
    assert_eq!(Format::from_path(Path::new("a/b.OBJ")), Some(Format::Obj));
    assert_eq!(Format::from_path(Path::new("b.Ply")), Some(Format::Ply));
    assert_eq!(Format::from_path(Path::new("b.stl")), Some(Format::Stl));
    assert_eq!(Format::from_path(Path::new("b.gltf")), Some(Format::Gltf));
    assert_eq!(Format::from_path(Path::new("b.glb")), Some(Format::Glb));
    assert_eq!(Format::from_path(Path::new("b.txt")), None);
    assert_eq!(Format::from_path(Path::new("noext")), None);
    assert_eq!(Format::sniff(b"ply\nformat ascii 1.0\n"), Some(Format::Ply));
    assert_eq!(Format::sniff(b"  {\"asset\":{}}"), Some(Format::Gltf));
    assert_eq!(Format::sniff(b"solid x\nfacet"), Some(Format::Stl));
    assert_eq!(Format::sniff(b"# hi\nv 0 0 0"), Some(Format::Obj));
    assert_eq!(Format::sniff(b"v 0 0 0\n"), Some(Format::Obj));
    assert_eq!(Format::sniff(b"\x00\x01garbage"), None);
}

#[test]
fn load_sniffs_unknown_extensions_and_reports_missing_files() {
    let dir = temp_dir("sniff");
    let path = dir.join("model.dat");
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let l = load(&path).unwrap();
    assert_eq!(l.format, "OBJ");
    std::fs::write(&path, [0u8, 1, 2, 3]).unwrap();
    let e = load(&path).unwrap_err();
    assert!(e.message.contains("unknown model format"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
    let e = load(Path::new("/definitely/not/here.obj")).unwrap_err();
    assert_eq!(e.location, Location::None);
    assert!(e.to_string().starts_with("/definitely/not/here.obj"), "{e}");
}

#[test]
fn every_loaded_mesh_is_valid() {
    // A mixed bag through `finish`: attributes padded, NaN normals zeroed.
    let l = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn nan 0 1\nf 1//1 2//1 3//1\n").unwrap();
    let m: &Mesh = &l.mesh;
    m.validate().unwrap();
    assert!(m.normals.as_ref().unwrap().iter().all(|n| n.is_finite()));
}

#[test]
fn lying_counts_fail_fast_without_huge_allocations() {
    let e = ply(
        b"ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\n\
                 property float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0",
    )
    .unwrap_err();
    assert!(
        matches!(e.location, Location::Byte(_)) && e.message.contains("truncated"),
        "{e}"
    );
    // An element without properties takes no bytes, whatever its count.
    let mut data = b"ply\nformat ascii 1.0\nelement nothing 18446744073709551615\nelement vertex 3\n\
                     property float x\nproperty float y\nproperty float z\nelement face 1\n\
                     property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
        .to_vec();
    assert_eq!(ply(&data).unwrap().mesh.triangle_count(), 1);
    data.truncate(data.len() - 3);
    assert_eq!(ply(&data).unwrap_err().location, Location::Line(14));
    let b64 = base64::engine::general_purpose::STANDARD.encode(gltf_buffer());
    let json = gltf_json(&format!(
        r#", "uri": "data:application/octet-stream;base64,{b64}""#
    ))
    .replace(r#""count": 6,"#, r#""count": 4000000000,"#);
    let e = load_bytes(json.as_bytes(), Path::new("a.gltf"), Format::Gltf).unwrap_err();
    assert!(e.message.contains("4000000000"), "{e}");
}

#[test]
fn obj_bom_and_inline_comments() {
    let l = obj("\u{feff}v 0 0 0\nv 1 0 0 # right\nv 0 1 0\nf 1 2 3 # the face\n").unwrap();
    assert_eq!(l.mesh.vertex_count(), 3);
    assert_eq!(l.mesh.indices, vec![[0, 1, 2]]);
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
}

#[test]
fn stl_ascii_upper_case_keywords() {
    let text = "SOLID part\nFACET NORMAL 0 0 1\nOUTER LOOP\nVERTEX 0 0 0\nVERTEX 1 0 0\nVERTEX 0 1 0\n\
                ENDLOOP\nENDFACET\nENDSOLID part\n";
    let l = load_bytes(text.as_bytes(), Path::new("a.stl"), Format::Stl).unwrap();
    assert_eq!(l.mesh.triangle_count(), 1);
    assert_eq!(l.mesh.objects, vec!["part"]);
}

#[test]
fn gltf_unsupported_required_extension_is_named() {
    let b64 = base64::engine::general_purpose::STANDARD.encode(gltf_buffer());
    let json = gltf_json(&format!(r#", "uri": "data:application/octet-stream;base64,{b64}""#))
        .replacen('{', r#"{"extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"],"#, 1);
    let e = load_bytes(json.as_bytes(), Path::new("a.gltf"), Format::Gltf).unwrap_err();
    assert!(e.message.contains("KHR_draco_mesh_compression"), "{e}");
}

#[test]
fn side_files_must_be_regular_files() {
    let json = gltf_json(r#", "uri": "/dev/zero""#);
    let e = load_bytes(json.as_bytes(), Path::new("a.gltf"), Format::Gltf).unwrap_err();
    assert!(e.message.contains("/dev/zero"), "{e}");
    let l = obj("mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    assert!(
        l.warnings.iter().any(|w| w.contains("/dev/zero")),
        "{:?}",
        l.warnings
    );
}
