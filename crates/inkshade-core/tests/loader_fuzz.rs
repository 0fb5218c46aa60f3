//! Bad input never panics: random bytes, truncated and corrupted real models, and random
//! statement soups go through every loader, which must return `Ok` (with a valid mesh) or `Err`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use inkshade_core::io::{Format, load_bytes};
use proptest::prelude::*;

const FORMATS: [Format; 5] = [
    Format::Obj,
    Format::Ply,
    Format::Stl,
    Format::Gltf,
    Format::Glb,
];

/// Small real models (fast enough to load many times in a debug build).
const SMALL: [&str; 6] = [
    "sphere.obj",
    "suzanne.obj",
    "octagonal_pocket.ply",
    "featuretype.STL",
    "BoxAnimated.glb",
    "Duck.glb",
];

fn small_models() -> &'static [(PathBuf, Format, Vec<u8>)] {
    static MODELS: OnceLock<Vec<(PathBuf, Format, Vec<u8>)>> = OnceLock::new();
    MODELS.get_or_init(|| {
        let mut out = Vec::new();
        for name in SMALL {
            let Some(path) = inkshade_testkit::model(name) else {
                continue;
            };
            let data = std::fs::read(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
            let format = Format::from_path(&path).expect("known extension");
            out.push((path, format, data));
        }
        out
    })
}

/// Loads and, on success, checks the mesh invariants the loaders promise.
fn check(data: &[u8], path: &Path, format: Format) {
    if let Ok(l) = load_bytes(data, path, format) {
        assert!(l.mesh.validate().is_ok(), "{:?}", l.mesh.validate());
        assert!(l.mesh.triangle_count() > 0);
        assert!(!l.mesh.materials.is_empty());
    }
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("INKSHADE_FUZZ_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(64),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

const PREFIXES: [&[u8]; 6] = [
    b"",
    b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
    b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n",
    b"glTF\x02\x00\x00\x00",
    b"solid x\nfacet normal 0 0 1\nouter loop\n",
    b"{\"asset\":{\"version\":\"2.0\"},",
];

proptest! {
    #![proptest_config(config())]

    #[test]
    fn random_bytes_never_panic(
        prefix in 0..PREFIXES.len(),
        bytes in proptest::collection::vec(any::<u8>(), 0..1024),
    ) {
        let mut data = PREFIXES[prefix].to_vec();
        data.extend_from_slice(&bytes);
        for format in FORMATS {
            check(&data, Path::new("fuzz.bin"), format);
        }
    }

    #[test]
    fn obj_statement_soup_never_panics(
        lines in proptest::collection::vec(
            (0..9usize, proptest::collection::vec(-6i64..10, 0..6)), 0..40),
    ) {
        let keys = ["v", "vt", "vn", "f", "f", "o", "usemtl", "l", "mtllib"];
        let mut text = String::new();
        for (k, nums) in &lines {
            text.push_str(keys[*k]);
            for (i, n) in nums.iter().enumerate() {
                if keys[*k] == "f" && i % 2 == 1 {
                    text.push_str(&format!(" {n}/{}/{n}", n + 1));
                } else {
                    text.push_str(&format!(" {n}"));
                }
            }
            text.push_str(if nums.len() % 3 == 0 { "\r\n" } else { "\n" });
        }
        check(text.as_bytes(), Path::new("fuzz.obj"), Format::Obj);
    }

    #[test]
    fn truncated_models_never_panic(which in 0..SMALL.len(), cut in 0.0f64..1.0) {
        let models = small_models();
        if let Some((path, format, data)) = models.get(which % models.len().max(1)) {
            let end = (data.len() as f64 * cut) as usize;
            check(&data[..end], path, *format);
        }
    }

    #[test]
    fn corrupted_models_never_panic(
        which in 0..SMALL.len(),
        flips in proptest::collection::vec((0.0f64..1.0, any::<u8>()), 1..16),
    ) {
        let models = small_models();
        if let Some((path, format, data)) = models.get(which % models.len().max(1)) {
            let mut data = data.clone();
            // Half the flips land in the first 2 KB, where the headers and JSON live.
            for (i, (at, byte)) in flips.iter().enumerate() {
                let span = if i % 2 == 0 { data.len().min(2048) } else { data.len() };
                let idx = ((span as f64) * at) as usize;
                if let Some(b) = data.get_mut(idx) {
                    *b = *byte;
                }
            }
            check(&data, path, *format);
        }
    }
}

/// A small glTF with an embedded buffer: indexed triangles, a sparse accessor, a strip, normals
/// and colours, so digit mutations reach accessor, view and node code rather than the JSON
/// parser.
fn gltf_fixture() -> String {
    use base64::Engine as _;
    let mut b = Vec::new();
    for c in [
        0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0,
    ] {
        b.extend_from_slice(&c.to_le_bytes());
    }
    for i in [0u16, 1, 2, 2, 1, 3] {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b.extend_from_slice(&[3, 0, 0, 0]);
    for c in [5.0f32, 5.0, 0.0] {
        b.extend_from_slice(&c.to_le_bytes());
    }
    let b64 = base64::engine::general_purpose::STANDARD.encode(&b);
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0,2]}}],
"nodes":[{{"scale":[2,2,2],"children":[1]}},{{"translation":[1,0,0],"mesh":0}},{{"mesh":1,"matrix":[1,0,0,0,0,1,0,0,0,0,-1,0,0,0,0,1]}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"NORMAL":2,"COLOR_0":3}},"indices":1,"material":0}}]}},
{{"primitives":[{{"attributes":{{"POSITION":2,"TEXCOORD_0":4}},"mode":5}},{{"attributes":{{"POSITION":2}},"mode":6}}]}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[1,0.5,0,1]}}}}],
"accessors":[
{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0],
 "sparse":{{"count":1,"indices":{{"bufferView":2,"componentType":5123}},"values":{{"bufferView":3}}}}}},
{{"bufferView":1,"componentType":5123,"count":6,"type":"SCALAR"}},
{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
{{"bufferView":0,"byteOffset":0,"componentType":5121,"normalized":true,"count":4,"type":"VEC4"}},
{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC2"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":12}},
{{"buffer":0,"byteOffset":60,"byteLength":2}},{{"buffer":0,"byteOffset":64,"byteLength":12}}],
"buffers":[{{"byteLength":76,"uri":"data:application/octet-stream;base64,{b64}"}}]}}"#
    )
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn gltf_digit_mutations_never_panic(
        edits in proptest::collection::vec((0.0f64..1.0, 0u8..10), 1..6),
    ) {
        let json = gltf_fixture();
        // The unmutated fixture must load, or the mutations test nothing.
        prop_assert!(load_bytes(json.as_bytes(), Path::new("f.gltf"), Format::Gltf).is_ok());
        let end = json.find("\"buffers\"").unwrap_or(json.len());
        let digits: Vec<usize> = json[..end]
            .bytes()
            .enumerate()
            .filter(|(_, b)| b.is_ascii_digit())
            .map(|(i, _)| i)
            .collect();
        let mut bytes = json.into_bytes();
        for (at, d) in edits {
            let i = digits[((digits.len() as f64) * at) as usize % digits.len()];
            bytes[i] = b'0' + d;
        }
        check(&bytes, Path::new("f.gltf"), Format::Gltf);
    }
}
