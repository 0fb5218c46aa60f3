//! Hostile models: references that leave the model's folder, node hierarchies and instancing
//! that expand without bound, decompression bombs, and model "files" that are FIFOs or devices.
//! Every fixture is generated here, in a fresh folder under the system's temp folder.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use base64::Engine as _;
use glam::Vec3;

use inkshade_core::io::{Format, LoadError, LoadOptions, load, load_bytes_with, load_with};
use inkshade_core::{Loaded, Texture};

/// A fresh folder, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "inkshade-hostile-{}-{name}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    /// `rel` under the folder, its parent folders created.
    fn path(&self, rel: &str) -> PathBuf {
        let p = self.0.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        p
    }

    fn write(&self, rel: &str, data: impl AsRef<[u8]>) -> PathBuf {
        let p = self.path(rel);
        std::fs::write(&p, data).unwrap();
        p
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn allow_outside() -> LoadOptions {
    let mut o = LoadOptions::default();
    o.allow_outside_refs = true;
    o
}

/// A marker coordinate that only the "secret" outside buffer holds.
const SECRET_X: f32 = 777.25;
/// The secret file's size: never to be quoted.
const SECRET_LEN: usize = 4099;

/// 36 bytes: a triangle whose first corner is at `x`.
fn triangle_bytes(x: f32) -> Vec<u8> {
    [x, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

/// The secret outside file: a valid triangle buffer, padded to [`SECRET_LEN`] bytes.
fn secret_bytes() -> Vec<u8> {
    let mut b = triangle_bytes(SECRET_X);
    b.resize(SECRET_LEN, 0xA5);
    b
}

/// A glTF whose one buffer (`byte_length` bytes) has the URI `uri` and holds one triangle.
fn gltf_with_buffer(uri: &str, byte_length: usize) -> String {
    let uri = uri.replace('\\', "\\\\").replace('"', "\\\"");
    format!(
        r#"{{"asset":{{"version":"2.0"}},
        "buffers":[{{"uri":"{uri}","byteLength":{byte_length}}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
                       "min":[0,0,0],"max":[1,1,0]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
        "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#
    )
}

/// A folder with `model/` and a sibling `outside/secret.bin`.
fn outside_layout(name: &str) -> (Scratch, PathBuf) {
    let s = Scratch::new(name);
    let secret = s.write("outside/secret.bin", secret_bytes());
    std::fs::create_dir_all(s.0.join("model")).unwrap();
    (s, secret)
}

/// Checks that `text` quotes neither the secret file's size nor its bytes (paths under the
/// scratch folder `root`, whose names hold the process id, are left out first).
fn assert_no_secret(text: &str, root: &Path) {
    let text = text.replace(root.to_str().unwrap(), "ROOT");
    assert!(
        !text.contains(&SECRET_LEN.to_string()),
        "leaks the size: {text}"
    );
    assert!(!text.contains("777.25"), "leaks the content: {text}");
    assert!(!text.contains('\u{a5}'), "leaks the content: {text}");
}

fn assert_refused(e: &LoadError, written: &str, root: &Path) {
    let text = e.to_string();
    assert!(
        text.contains(
            "refused: it lies outside the model's folder; pass --allow-outside-refs to read it"
        ),
        "{text}"
    );
    // Quoted as written (long references are cut at 80 characters).
    let start: String = written.chars().take(60).collect();
    assert!(
        text.contains(&format!("'{start}")),
        "names the reference as written: {text}"
    );
    assert_no_secret(&text, root);
}

fn has_secret(l: &Loaded) -> bool {
    l.mesh.positions.iter().any(|p| p.x == SECRET_X)
}

#[test]
fn gltf_buffers_outside_the_folder_are_refused() {
    let (s, secret) = outside_layout("gltf-outside");
    let abs = secret.to_str().unwrap().to_owned();
    let refs = [
        abs.clone(),
        "../outside/secret.bin".to_owned(),
        "sub/../../outside/secret.bin".to_owned(),
        "%2E%2E%2Foutside%2Fsecret.bin".to_owned(),
        "..%2F..%2F..%2F..%2F..%2F..%2F..%2F..%2F..%2F..%2F..%2F..%2F..".to_owned() + &abs,
        format!("file://{abs}"),
        format!("file://localhost{abs}"),
        format!("FILE://{abs}"),
    ];
    for (i, uri) in refs.iter().enumerate() {
        let model = s.write(&format!("model/m{i}.gltf"), gltf_with_buffer(uri, 36));
        let e = load(&model).expect_err(uri);
        assert_refused(&e, uri, &s.0);
        assert!(e.message.starts_with("buffer 0: buffer file"), "{e}");
        // The same reference loads, outside bytes and all, when the caller allows it.
        let l = load_with(&model, &allow_outside()).unwrap_or_else(|e| panic!("{uri}: {e}"));
        assert!(has_secret(&l), "{uri}");
        assert_eq!(l.mesh.triangle_count(), 1);
    }
    // An absolute path that names a file inside the folder is inside.
    let inside = s.write("model/in.bin", triangle_bytes(2.0));
    let model = s.write(
        "model/abs_inside.gltf",
        gltf_with_buffer(inside.to_str().unwrap(), 36),
    );
    assert_eq!(load(&model).unwrap().mesh.positions[0].x, 2.0);
}

#[test]
fn refusals_touch_nothing_and_loading_from_memory_uses_the_same_rule() {
    // A reference to a file that does not exist is refused the same way as one that does: the
    // refusal cannot tell an outside file's existence.
    let s = Scratch::new("probe");
    let there = s.write("outside/there.bin", triangle_bytes(1.0));
    let missing = there.with_file_name("missing.bin");
    let model = s.path("model/m.gltf");
    for target in [&there, &missing] {
        let json = gltf_with_buffer(target.to_str().unwrap(), 36);
        let e = load_bytes_with(
            json.as_bytes(),
            &model,
            Format::Gltf,
            &LoadOptions::default(),
        )
        .unwrap_err();
        let text = e.to_string().replace(target.to_str().unwrap(), "TARGET");
        assert!(text.contains("'TARGET' refused"), "{text}");
        assert!(!text.contains("os error"), "{text}");
    }
}

#[cfg(unix)]
#[test]
fn symlinks_that_lead_out_are_refused_and_links_inside_are_not() {
    use std::os::unix::fs::symlink;
    let (s, secret) = outside_layout("symlink");
    symlink(&secret, s.path("model/link.bin")).unwrap();
    symlink("../outside", s.path("model/dirlink")).unwrap();
    let real = s.write("model/data/real.bin", triangle_bytes(3.0));
    symlink(&real, s.path("model/alias.bin")).unwrap();
    for uri in ["link.bin", "dirlink/secret.bin"] {
        let model = s.write("model/m.gltf", gltf_with_buffer(uri, 36));
        let e = load(&model).unwrap_err();
        assert_refused(&e, uri, &s.0);
        assert!(e.message.contains("symbolic link"), "{e}");
        assert!(has_secret(&load_with(&model, &allow_outside()).unwrap()));
    }
    // A link that stays inside the folder is fine, and so is a model folder reached through a
    // link.
    let model = s.write("model/m.gltf", gltf_with_buffer("alias.bin", 36));
    assert_eq!(load(&model).unwrap().mesh.positions[0].x, 3.0);
    symlink(s.0.join("model"), s.0.join("linked-model")).unwrap();
    let l = load(&s.0.join("linked-model/m.gltf")).unwrap();
    assert_eq!(l.mesh.positions[0].x, 3.0);
}

#[test]
fn a_short_buffer_quotes_only_the_declared_length() {
    let s = Scratch::new("short");
    s.write("model/b.bin", secret_bytes());
    let model = s.write("model/m.gltf", gltf_with_buffer("b.bin", 5000));
    let e = load(&model).unwrap_err();
    assert!(
        e.message
            .contains("buffer 0 is shorter than the 5000 bytes it declares"),
        "{e}"
    );
    assert_no_secret(&e.to_string(), &s.0);
    // A longer file is read only as far as the buffer declares.
    let model = s.write("model/m.gltf", gltf_with_buffer("b.bin", 36));
    assert!(has_secret(&load(&model).unwrap()));
}

fn obj_text(mtllib: &str) -> String {
    format!("mtllib {mtllib}\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n")
}

#[test]
fn obj_mtllib_outside_the_folder_is_a_warning() {
    let s = Scratch::new("obj-mtl");
    let evil = s.write("outside/evil.mtl", "newmtl red\nKd 1 0 0\n");
    let abs = evil.to_str().unwrap().to_owned();
    for (i, mtllib) in [abs.as_str(), "../outside/evil.mtl", "./../outside/evil.mtl"]
        .into_iter()
        .enumerate()
    {
        let model = s.write(&format!("model/m{i}.obj"), obj_text(mtllib));
        let l = load(&model).unwrap();
        let w = l.warnings.join("\n");
        assert!(
            w.contains(&format!(
                "material library '{mtllib}' refused: it lies outside the model's folder; pass \
                 --allow-outside-refs to read it"
            )),
            "{w}"
        );
        let red = &l.mesh.materials[l.mesh.material_ids[0] as usize];
        assert_eq!(red.name, "red");
        assert_ne!(red.base_color.x, 1.0, "the outside Kd was not read");
        assert_eq!(l.mesh.triangle_count(), 1);
        let l = load_with(&model, &allow_outside()).unwrap();
        let red = &l.mesh.materials[l.mesh.material_ids[0] as usize];
        assert_eq!(red.base_color.truncate(), Vec3::X);
    }
    // An absolute path from another machine falls back to the bare name next to the model.
    s.write("model/evil.mtl", "newmtl red\nKd 0 1 0\n");
    let model = s.write("model/m.obj", obj_text(&abs));
    let l = load(&model).unwrap();
    let red = &l.mesh.materials[l.mesh.material_ids[0] as usize];
    assert_eq!(red.base_color.truncate(), Vec3::Y);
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
fn obj_map_kd_outside_the_folder_is_refused() {
    let s = Scratch::new("obj-tex");
    s.write("outside/tex.png", png_bytes(1, 1, &[1, 2, 3, 255]));
    s.write(
        "model/m.mtl",
        "newmtl red\nKd 1 0 0\nmap_Kd ../outside/tex.png\n",
    );
    let model = s.write("model/m.obj", obj_text("m.mtl"));
    let l = load(&model).unwrap();
    let red = &l.mesh.materials[l.mesh.material_ids[0] as usize];
    assert_eq!(
        red.base_color.truncate(),
        Vec3::X,
        "the .mtl inside was read"
    );
    assert!(red.texture.is_none());
    let w = l.warnings.join("\n");
    assert!(
        w.contains(
            "texture '../outside/tex.png' refused: it lies outside the model's folder; pass \
             --allow-outside-refs to read it"
        ),
        "{w}"
    );
    let l = load_with(&model, &allow_outside()).unwrap();
    let tex = l.mesh.materials[l.mesh.material_ids[0] as usize]
        .texture
        .as_ref()
        .expect("allowed");
    assert_eq!(&tex.rgba8[..], [1, 2, 3, 255]);
}

#[test]
fn gltf_image_outside_the_folder_is_a_warning() {
    let s = Scratch::new("gltf-img");
    s.write("outside/tex.png", png_bytes(1, 1, &[9, 9, 9, 255]));
    let json = textured_gltf(&["../outside/tex.png"]);
    let model = s.write("model/m.gltf", json);
    let l = load(&model).unwrap();
    assert!(l.mesh.materials.iter().all(|m| m.texture.is_none()));
    let w = l.warnings.join("\n");
    assert!(
        w.contains("texture '../outside/tex.png' refused: it lies outside the model's folder"),
        "{w}"
    );
    let l = load_with(&model, &allow_outside()).unwrap();
    assert!(l.mesh.materials.iter().all(|m| m.texture.is_some()));
}

#[test]
fn a_branching_node_dag_stops_quickly() {
    // Every node lists the next one twice: 2^40 paths to the mesh.
    let b64 = base64::engine::general_purpose::STANDARD.encode(triangle_bytes(0.0));
    let nodes: Vec<String> = (0..40)
        .map(|i| format!(r#"{{"children":[{},{}]}}"#, i + 1, i + 1))
        .chain([r#"{"mesh":0}"#.to_owned()])
        .collect();
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},
        "buffers":[{{"uri":"data:;base64,{b64}","byteLength":36}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
                       "min":[0,0,0],"max":[1,1,0]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
        "nodes":[{}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        nodes.join(",")
    );
    let t = Instant::now();
    let e = load_bytes_with(
        json.as_bytes(),
        Path::new("dag.gltf"),
        Format::Gltf,
        &LoadOptions::default(),
    )
    .unwrap_err();
    let took = t.elapsed();
    eprintln!("DAG refused in {took:?}: {e}");
    assert!(took < Duration::from_secs(1), "{took:?}");
    assert!(
        e.message
            .contains("the node hierarchy expands to more than 1000000 node placements"),
        "{e}"
    );
    // A shallow DAG (2^4 paths to node 4) still loads: sharing children is legal glTF.
    let shallow = json.replace(r#"{"children":[5,5]}"#, r#"{"mesh":0}"#);
    let l = load_bytes_with(
        shallow.as_bytes(),
        Path::new("dag.gltf"),
        Format::Gltf,
        &LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(l.mesh.triangle_count(), 16);
}

/// A glTF with one mesh of `verts` vertices (non-indexed, all zero) placed by `nodes` nodes,
/// each translated by its index.
fn instanced_gltf(verts: usize, nodes: usize) -> String {
    let b64 = base64::engine::general_purpose::STANDARD.encode(vec![0u8; verts * 12]);
    let list: Vec<String> = (0..nodes)
        .map(|i| format!(r#"{{"mesh":0,"translation":[{i},0,0]}}"#))
        .collect();
    let roots: Vec<String> = (0..nodes).map(|i| i.to_string()).collect();
    format!(
        r#"{{"asset":{{"version":"2.0"}},
        "buffers":[{{"uri":"data:;base64,{b64}","byteLength":{len}}}],
        "bufferViews":[{{"buffer":0,"byteLength":{len}}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":{verts},"type":"VEC3",
                       "min":[0,0,0],"max":[0,0,0]}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],
        "nodes":[{}],"scenes":[{{"nodes":[{}]}}],"scene":0}}"#,
        list.join(","),
        roots.join(","),
        len = verts * 12
    )
}

#[test]
fn instancing_beyond_the_budget_is_refused_with_the_counts() {
    // 6,000 vertices (2,000 triangles) placed by 10,000 nodes: 60 million vertices.
    let json = instanced_gltf(6_000, 10_000);
    let t = Instant::now();
    let e = load_bytes_with(
        json.as_bytes(),
        Path::new("inst.gltf"),
        Format::Gltf,
        &LoadOptions::default(),
    )
    .unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    assert!(
        e.message.contains(
            "the node hierarchy places 10000 mesh instance(s) that expand to 20000000 \
             triangles and 60000000 vertices, more than the limit of 40000000 vertices"
        ),
        "{e}"
    );
    assert!(e.message.contains("--max-vertices N"), "{e}");
    // The triangle limit names its own flag.
    let mut opts = LoadOptions::default();
    opts.max_triangles = 1_000_000;
    let e =
        load_bytes_with(json.as_bytes(), Path::new("inst.gltf"), Format::Gltf, &opts).unwrap_err();
    assert!(
        e.message.contains(
            "20000000 triangles and 60000000 vertices, more than the limit of 1000000 triangles"
        ),
        "{e}"
    );
    assert!(
        e.message.contains("raise the limit with --max-triangles N"),
        "{e}"
    );
    // A raised limit lets it through... for a smaller count, so the test stays light.
    let json = instanced_gltf(6_000, 3);
    let l = load_bytes_with(
        json.as_bytes(),
        Path::new("inst.gltf"),
        Format::Gltf,
        &LoadOptions::default(),
    )
    .unwrap();
    assert_eq!(l.mesh.triangle_count(), 6_000);
    assert_eq!(l.mesh.vertex_count(), 18_000);
    assert_eq!(l.mesh.positions[12_000], Vec3::new(2.0, 0.0, 0.0));
}

#[test]
fn a_huge_sparse_accessor_shared_by_many_primitives_is_refused() {
    // One accessor of 16 million elements without a buffer view (zeros plus one sparse value),
    // used as POSITION by 64 primitives.
    let mut buf = Vec::new();
    buf.extend_from_slice(&5u32.to_le_bytes());
    buf.extend_from_slice(&triangle_bytes(1.0)[..12]);
    let b64 = base64::engine::general_purpose::STANDARD.encode(&buf);
    let prims: Vec<&str> = vec![r#"{"attributes":{"POSITION":0}}"#; 64];
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},
        "buffers":[{{"uri":"data:;base64,{b64}","byteLength":16}}],
        "bufferViews":[{{"buffer":0,"byteLength":4}},{{"buffer":0,"byteOffset":4,"byteLength":12}}],
        "accessors":[{{"componentType":5126,"count":16000000,"type":"VEC3",
                       "min":[0,0,0],"max":[1,0,0],
                       "sparse":{{"count":1,"indices":{{"bufferView":0,"componentType":5125}},
                                  "values":{{"bufferView":1}}}}}}],
        "meshes":[{{"primitives":[{}]}}],
        "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        prims.join(",")
    );
    let t = Instant::now();
    let e = load_bytes_with(
        json.as_bytes(),
        Path::new("sparse.gltf"),
        Format::Gltf,
        &LoadOptions::default(),
    )
    .unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
    assert!(
        e.message.contains(
            "the node hierarchy places 1 mesh instance(s) that expand to 341333312 triangles \
             and 1024000000 vertices, more than the limit of 40000000 triangles"
        ),
        "{e}"
    );
}

/// A glTF with one triangle and one material per image URI, each with that image as its base
/// colour texture.
fn textured_gltf(uris: &[&str]) -> String {
    let mut buf = triangle_bytes(0.0);
    buf.extend(
        [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0]
            .iter()
            .flat_map(|v| v.to_le_bytes()),
    );
    let b64 = base64::engine::general_purpose::STANDARD.encode(&buf);
    let n = uris.len();
    let images: Vec<String> = uris.iter().map(|u| format!(r#"{{"uri":"{u}"}}"#)).collect();
    let textures: Vec<String> = (0..n).map(|i| format!(r#"{{"source":{i}}}"#)).collect();
    let materials: Vec<String> = (0..n)
        .map(|i| {
            format!(
                r#"{{"name":"m{i}","pbrMetallicRoughness":{{"baseColorTexture":{{"index":{i}}}}}}}"#
            )
        })
        .collect();
    let prims: Vec<String> = (0..n)
        .map(|i| format!(r#"{{"attributes":{{"POSITION":0,"TEXCOORD_0":1}},"material":{i}}}"#))
        .collect();
    format!(
        r#"{{"asset":{{"version":"2.0"}},
        "buffers":[{{"uri":"data:;base64,{b64}","byteLength":60}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":24}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
                       "min":[0,0,0],"max":[1,1,0]}},
                     {{"bufferView":1,"componentType":5126,"count":3,"type":"VEC2"}}],
        "images":[{}],"textures":[{}],"materials":[{}],
        "meshes":[{{"primitives":[{}]}}],
        "nodes":[{{"mesh":0}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        images.join(","),
        textures.join(","),
        materials.join(","),
        prims.join(",")
    )
}

/// The CRC-32 (ISO-HDLC) that PNG chunks carry.
fn crc32(data: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in data {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// A small valid PNG whose header is patched to declare `w` x `h` texels (the CRC fixed, so
/// only the size is a lie).
fn png_declaring(w: u32, h: u32) -> Vec<u8> {
    let mut png = png_bytes(1, 1, &[0, 0, 0, 255]);
    assert_eq!(&png[12..16], b"IHDR");
    png[16..20].copy_from_slice(&w.to_be_bytes());
    png[20..24].copy_from_slice(&h.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    png
}

fn textures(l: &Loaded) -> Vec<Option<&Texture>> {
    l.mesh
        .materials
        .iter()
        .map(|m| m.texture.as_ref())
        .collect()
}

#[test]
fn a_png_bomb_is_refused_from_its_header() {
    let s = Scratch::new("bomb");
    // The crafted header is read as intended: a small lie passes the budget and then fails to
    // decode for want of data; under a smaller budget it is refused for its size.
    s.write("model/small.png", png_declaring(300, 300));
    let model = s.write("model/one.gltf", textured_gltf(&["small.png"]));
    let l = load(&model).unwrap();
    assert!(
        l.warnings
            .join("\n")
            .contains("'small.png' is not a valid PNG"),
        "{:?}",
        l.warnings
    );
    let mut opts = LoadOptions::default();
    opts.max_texture_bytes = 300 * 300 * 4 - 1;
    let l = load_with(&model, &opts).unwrap();
    assert!(
        l.warnings.join("\n").contains("'small.png' refused"),
        "{:?}",
        l.warnings
    );
    let bomb = png_declaring(16384, 16384);
    assert!(bomb.len() < 200);
    s.write("model/bomb.png", &bomb);
    // Eight references to one file: refused once, from the header, before any decoding.
    let model = s.write("model/m.gltf", textured_gltf(&["bomb.png"; 8]));
    let t = Instant::now();
    let l = load(&model).unwrap();
    assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
    assert!(textures(&l).iter().all(Option::is_none));
    let refused: Vec<&String> = l
        .warnings
        .iter()
        .filter(|w| w.contains("texture 'bomb.png' refused: decoded, it would need more than the texture budget of 536870912 bytes (512 MiB)"))
        .collect();
    assert_eq!(refused.len(), 1, "{:?}", l.warnings);
    assert!(refused[0].contains("--max-texture-mb N"), "{}", refused[0]);
    assert!(
        !refused[0].contains("16384x"),
        "no size from the file: {}",
        refused[0]
    );
    // Eight distinct bomb files: each refused, none decoded.
    let names: Vec<String> = (0..8).map(|i| format!("bomb{i}.png")).collect();
    for n in &names {
        s.write(&format!("model/{n}"), &bomb);
    }
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let model = s.write("model/eight.gltf", textured_gltf(&refs));
    let l = load(&model).unwrap();
    assert!(textures(&l).iter().all(Option::is_none));
    assert_eq!(
        l.warnings
            .iter()
            .filter(|w| w.contains("refused: decoded"))
            .count(),
        8,
        "{:?}",
        l.warnings
    );
}

#[test]
fn the_texture_budget_is_shared_by_a_models_images() {
    let s = Scratch::new("budget");
    s.write("model/a.png", png_bytes(4, 4, &[7; 64]));
    s.write("model/b.png", png_bytes(4, 4, &[8; 64]));
    let model = s.write("model/m.gltf", textured_gltf(&["a.png", "b.png", "a.png"]));
    let mut opts = LoadOptions::default();
    opts.max_texture_bytes = 100;
    let l = load_with(&model, &opts).unwrap();
    let t = textures(&l);
    assert!(
        t[0].is_some() && t[1].is_none() && t[2].is_some(),
        "{:?}",
        l.warnings
    );
    assert!(
        l.warnings.iter().any(|w| w.contains(
            "texture 'b.png' refused: decoded, it would need more than the 36 bytes left of \
             the texture budget (100 bytes for all of a model's textures)"
        )),
        "{:?}",
        l.warnings
    );
}

#[test]
fn one_image_file_decodes_once_however_it_is_named() {
    let s = Scratch::new("once");
    s.write("model/a.png", png_bytes(2, 1, &[1, 2, 3, 4, 5, 6, 7, 8]));
    let model = s.write(
        "model/m.gltf",
        textured_gltf(&["./a.png", "././a.png", "a.png", "sub/../a.png"]),
    );
    let l = load(&model).unwrap();
    let t: Vec<&Texture> = textures(&l).into_iter().map(Option::unwrap).collect();
    assert_eq!(t.len(), 4);
    for other in &t[1..] {
        assert!(
            Arc::ptr_eq(&t[0].rgba8, &other.rgba8),
            "one shared allocation"
        );
    }
    assert_eq!(&t[0].rgba8[..], [1, 2, 3, 4, 5, 6, 7, 8]);
    // The same for OBJ materials.
    s.write(
        "model/m.mtl",
        "newmtl a\nmap_Kd ./a.png\nnewmtl b\nmap_Kd ././a.png\n",
    );
    let obj = s.write(
        "model/m.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 2\n",
    );
    let l = load(&obj).unwrap();
    let t: Vec<&Texture> = textures(&l).into_iter().map(Option::unwrap).collect();
    assert_eq!(t.len(), 2);
    assert!(Arc::ptr_eq(&t[0].rgba8, &t[1].rgba8));
}

/// Runs `f` on a thread and waits at most `secs` for its answer.
fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(Duration::from_secs(secs))
        .expect("the loader blocked")
}

#[cfg(unix)]
#[test]
fn a_fifo_as_the_model_or_a_buffer_errors_at_once() {
    let s = Scratch::new("fifo");
    let fifo = s.path("model/pipe.obj");
    let status = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(status.success());
    let f = fifo.clone();
    let e = within(10, move || load(&f)).unwrap_err();
    assert!(
        e.message
            .contains("not a regular file (a FIFO); give a model file"),
        "{e}"
    );
    // As a side file inside the folder.
    let model = s.write("model/m.gltf", gltf_with_buffer("pipe.obj", 36));
    let e = within(10, move || load(&model)).unwrap_err();
    assert!(
        e.message
            .contains("buffer file 'pipe.obj' is not a regular file"),
        "{e}"
    );
}

#[cfg(unix)]
#[test]
fn a_device_or_folder_as_the_model_errors() {
    if Path::new("/dev/zero").exists() {
        let e = within(10, || load(Path::new("/dev/zero"))).unwrap_err();
        assert!(
            e.message
                .contains("not a regular file (a character device); give a model file"),
            "{e}"
        );
    }
    let s = Scratch::new("folder");
    let dir = s.path("model.obj/x");
    let e = load(dir.parent().unwrap()).unwrap_err();
    assert!(e.message.contains("not a regular file (a folder)"), "{e}");
}

#[test]
fn a_model_over_the_file_limit_is_refused_before_reading() {
    let s = Scratch::new("big");
    let model = s.write("m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let mut opts = LoadOptions::default();
    opts.max_file_bytes = 10;
    let e = load_with(&model, &opts).unwrap_err();
    assert!(
        e.message
            .contains("the file is 32 bytes, more than the limit of 10 bytes"),
        "{e}"
    );
    assert!(
        e.message
            .ends_with("(LoadOptions::max_file_bytes); decimate or split the model"),
        "{e}"
    );
    assert_eq!(load(&model).unwrap().mesh.triangle_count(), 1);
}

#[test]
fn obj_ply_and_stl_hold_to_the_budgets() {
    let tiny = |tris: u64, verts: u64| {
        let mut o = LoadOptions::default();
        o.max_triangles = tris;
        o.max_vertices = verts;
        o
    };
    let path = |ext: &str| PathBuf::from(format!("mem.{ext}"));
    let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    let load_obj = |o: &LoadOptions| load_bytes_with(quad.as_bytes(), &path("obj"), Format::Obj, o);
    assert_eq!(load_obj(&tiny(2, 4)).unwrap().mesh.triangle_count(), 2);
    let e = load_obj(&tiny(1, 4)).unwrap_err();
    assert!(
        e.message.ends_with(
            "the faces up to this line make more than 1 triangles, the limit; if the model is \
             genuine and the machine has the memory, raise the limit with --max-triangles N"
        ),
        "{e}"
    );
    let e = load_obj(&tiny(2, 3)).unwrap_err();
    assert!(
        e.message.contains("more than 3 vertex positions")
            && e.message.contains("--max-vertices N"),
        "{e}"
    );
    // Distinct (v, vt) corners count as vertices too.
    let uv = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nf 1/1 2/1 3/1\nf 1/2 3/2 2/2\n";
    let e = load_bytes_with(uv.as_bytes(), &path("obj"), Format::Obj, &tiny(10, 4)).unwrap_err();
    assert!(
        e.message.contains("corners make more than 4 vertices"),
        "{e}"
    );

    let ply = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
                end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
    let load_ply = |o: &LoadOptions| load_bytes_with(ply, &path("ply"), Format::Ply, o);
    assert_eq!(load_ply(&tiny(2, 4)).unwrap().mesh.triangle_count(), 2);
    let e = load_ply(&tiny(1, 4)).unwrap_err();
    assert!(
        e.message.ends_with(
            "the faces up to element 'face' record 0 make more than 1 triangles, the limit; if \
             the model is genuine and the machine has the memory, raise the limit with \
             --max-triangles N"
        ),
        "{e}"
    );
    let e = load_ply(&tiny(2, 3)).unwrap_err();
    assert!(
        e.message
            .contains("element 'vertex' declares 4 vertices, more than the limit of 3"),
        "{e}"
    );
    // Binary, fixed-size records: the budget applies once the data is known to hold them...
    let mut bin = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
                    property float y\nproperty float z\nend_header\n"
        .to_vec();
    bin.extend(triangle_bytes(0.0));
    let e = load_bytes_with(&bin, &path("ply"), Format::Ply, &tiny(10, 2)).unwrap_err();
    assert!(
        e.message
            .contains("declares 3 vertices, more than the limit of 2"),
        "{e}"
    );
    // ...and a count the data cannot hold is still reported as a truncated file.
    let mut lying = b"ply\nformat binary_little_endian 1.0\nelement vertex 3000000000\n\
                      property float x\nproperty float y\nproperty float z\nend_header\n"
        .to_vec();
    lying.extend(triangle_bytes(0.0));
    let e = load_bytes_with(&lying, &path("ply"), Format::Ply, &tiny(10, 2)).unwrap_err();
    assert!(e.message.contains("truncated"), "{e}");

    let mut stl = vec![0u8; 80];
    stl.extend(2u32.to_le_bytes());
    stl.extend(vec![0u8; 100]);
    assert!(load_bytes_with(&stl, &path("stl"), Format::Stl, &tiny(2, 100)).is_ok());
    let e = load_bytes_with(&stl, &path("stl"), Format::Stl, &tiny(1, 100)).unwrap_err();
    assert!(
        e.message
            .contains("the binary STL holds 2 triangles, more than the limit of 1"),
        "{e}"
    );
}
