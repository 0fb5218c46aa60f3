//! Animated glTF fixtures written by hand: a JSON document and one binary buffer in a GLB
//! container, with the geometry kept alongside so tests can build the expected shapes
//! directly.
//!
//! - [`skinned_cylinder`]: a closed cylinder along +Y with three joints (at heights 0, 1 and
//!   2) that bends 90° over one second: joint 1 turns 45° about Z with `LINEAR` keys, joint 2
//!   another 45° with `CUBICSPLINE` keys, and the root has a `STEP` scale channel that stays
//!   at 1. Vertices near joints 1 and 2 blend two joints; every other ring's weights are
//!   scaled by 1.5, so a loader must renormalise them.
//! - [`morph_sphere`]: a UV sphere of radius 1 with one morph target that turns it into the
//!   ellipsoid of semi-axes [`MORPH_AXES`] (position and normal deltas), and an animation of
//!   its weight from 0 to 1 over one second.
//!
//! [`Corruption`] breaks one thing in the cylinder's data, for the loaders' error tests.

use std::fmt::Write as _;

/// How to break the skinned cylinder (for error tests).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Corruption {
    /// Nothing.
    None,
    /// Channel 0 names this sampler index.
    SamplerIndex(u32),
    /// Key time `k` (0 or 1) of the first sampler's input is set to this value.
    KeyTime(usize, f32),
    /// Vertex `v`'s first joint is set to this joint index (the skin has 3).
    Joint(usize, u16),
    /// Vertex `v`'s first weight is set to this value.
    Weight(usize, f32),
}

/// A generated animated model and the data it was made from.
#[derive(Clone, Debug)]
pub struct Fixture {
    /// The GLB file.
    pub glb: Vec<u8>,
    /// Bind-pose positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangles, counter-clockwise from outside.
    pub indices: Vec<[u32; 3]>,
    /// Joints per vertex (skinned fixtures).
    pub joints: Vec<[u16; 4]>,
    /// Weights per vertex as written (not normalised).
    pub weights: Vec<[f32; 4]>,
}

/// The ellipsoid the morph sphere becomes at weight 1.
pub const MORPH_AXES: [f32; 3] = [1.6, 0.7, 1.0];

/// The cylinder's radius and height.
pub const CYLINDER: (f32, f32) = (0.25, 3.0);

/// Heights of the cylinder's joints 0, 1 and 2.
pub const JOINT_HEIGHTS: [f32; 3] = [0.0, 1.0, 2.0];

struct Bin {
    data: Vec<u8>,
    views: Vec<String>,
    accessors: Vec<String>,
}

impl Bin {
    fn new() -> Self {
        Self {
            data: Vec::new(),
            views: Vec::new(),
            accessors: Vec::new(),
        }
    }

    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let off = self.data.len();
        self.data.extend_from_slice(bytes);
        self.views.push(format!(
            r#"{{"buffer":0,"byteOffset":{off},"byteLength":{}}}"#,
            bytes.len()
        ));
        self.views.len() - 1
    }

    fn floats(&mut self, v: &[f32], ty: &str, width: usize, minmax: bool) -> usize {
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let count = v.len() / width;
        let mut extra = String::new();
        if minmax {
            let mut lo = vec![f32::INFINITY; width];
            let mut hi = vec![f32::NEG_INFINITY; width];
            for c in v.chunks_exact(width) {
                for ((l, h), &x) in lo.iter_mut().zip(hi.iter_mut()).zip(c) {
                    if x.is_finite() {
                        *l = l.min(x);
                        *h = h.max(x);
                    }
                }
            }
            // JSON has no NaN or infinity (a corrupted fixture may hold them).
            for x in lo.iter_mut().chain(hi.iter_mut()) {
                if !x.is_finite() {
                    *x = 0.0;
                }
            }
            let _ = write!(extra, r#","min":{lo:?},"max":{hi:?}"#);
        }
        self.accessors.push(format!(
            r#"{{"bufferView":{view},"componentType":5126,"count":{count},"type":"{ty}"{extra}}}"#
        ));
        self.accessors.len() - 1
    }

    fn u16s(&mut self, v: &[u16], ty: &str, width: usize) -> usize {
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.accessors.push(format!(
            r#"{{"bufferView":{view},"componentType":5123,"count":{},"type":"{ty}"}}"#,
            v.len() / width
        ));
        self.accessors.len() - 1
    }

    fn u32s(&mut self, v: &[u32]) -> usize {
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.accessors.push(format!(
            r#"{{"bufferView":{view},"componentType":5125,"count":{},"type":"SCALAR"}}"#,
            v.len()
        ));
        self.accessors.len() - 1
    }

    /// The GLB of `body` (the JSON members after `asset`, `buffers`, `bufferViews` and
    /// `accessors`).
    fn glb(mut self, body: &str) -> Vec<u8> {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let mut json = format!(
            r#"{{"asset":{{"version":"2.0","generator":"inkshade-testkit"}},"buffers":[{{"byteLength":{}}}],"bufferViews":[{}],"accessors":[{}],{body}}}"#,
            self.data.len(),
            self.views.join(","),
            self.accessors.join(",")
        );
        while json.len() % 4 != 0 {
            json.push(' ');
        }
        let total = 12 + 8 + json.len() + 8 + self.data.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(json.as_bytes());
        out.extend_from_slice(&(self.data.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&self.data);
        out
    }
}

/// Rings of a closed tube or sphere: `rings` rings of `segments` vertices plus two poles
/// (the last two vertices: bottom, top); triangles counter-clockwise from outside.
fn tube_indices(rings: usize, segments: usize) -> Vec<[u32; 3]> {
    let s = segments as u32;
    let at = |r: usize, k: u32| r as u32 * s + k % s;
    let bottom = (rings * segments) as u32;
    let top = bottom + 1;
    let mut out = Vec::new();
    for r in 0..rings - 1 {
        for k in 0..s {
            let (a, b, c, d) = (at(r, k), at(r, k + 1), at(r + 1, k + 1), at(r + 1, k));
            out.push([a, c, b]);
            out.push([a, d, c]);
        }
    }
    for k in 0..s {
        out.push([bottom, at(0, k), at(0, k + 1)]);
        out.push([top, at(rings - 1, k + 1), at(rings - 1, k)]);
    }
    // Rings run upward (+Y) and k runs counter-clockwise seen from +Y: flip so that the
    // winding is counter-clockwise from outside.
    for t in &mut out {
        t.swap(1, 2);
    }
    out
}

/// The skinned cylinder (see the module docs), with `corruption` applied.
pub fn skinned_cylinder(corruption: Corruption) -> Fixture {
    let (radius, height) = CYLINDER;
    let (rings, segments) = (25usize, 24usize);
    let mut positions = Vec::new();
    for r in 0..rings {
        let y = height * r as f32 / (rings - 1) as f32;
        for k in 0..segments {
            let a = std::f32::consts::TAU * k as f32 / segments as f32;
            positions.push([radius * a.cos(), y, -radius * a.sin()]);
        }
    }
    positions.push([0.0, 0.0, 0.0]);
    positions.push([0.0, height, 0.0]);
    let indices = tube_indices(rings, segments);
    // Weights: blend zones of half-width 0.25 around joints 1 and 2.
    let half = 0.25;
    let mut joints = Vec::new();
    let mut weights = Vec::new();
    for (i, p) in positions.iter().enumerate() {
        let y = p[1];
        let (j, w) = if y < 1.0 - half {
            ([0, 0, 0, 0], [1.0, 0.0, 0.0, 0.0])
        } else if y <= 1.0 + half {
            let t = (y - (1.0 - half)) / (2.0 * half);
            ([0, 1, 0, 0], [1.0 - t, t, 0.0, 0.0])
        } else if y < 2.0 - half {
            ([1, 0, 0, 0], [1.0, 0.0, 0.0, 0.0])
        } else if y <= 2.0 + half {
            let t = (y - (2.0 - half)) / (2.0 * half);
            ([1, 2, 0, 0], [1.0 - t, t, 0.0, 0.0])
        } else {
            ([2, 0, 0, 0], [1.0, 0.0, 0.0, 0.0])
        };
        let ring = i / segments;
        let scale = if ring % 2 == 1 { 1.5 } else { 1.0 };
        joints.push(j);
        weights.push(w.map(|x: f32| x * scale));
    }
    let mut wj = joints.clone();
    let mut ww = weights.clone();
    match corruption {
        Corruption::Joint(v, j) => {
            let v = v % wj.len();
            wj[v][0] = j;
        }
        Corruption::Weight(v, w) => {
            let v = v % ww.len();
            ww[v][0] = w;
        }
        _ => {}
    }
    let mut bin = Bin::new();
    let flat: Vec<f32> = positions.iter().flatten().copied().collect();
    let pos = bin.floats(&flat, "VEC3", 3, true);
    let idx: Vec<u32> = indices.iter().flatten().copied().collect();
    let ind = bin.u32s(&idx);
    let jflat: Vec<u16> = wj.iter().flatten().copied().collect();
    let jacc = bin.u16s(&jflat, "VEC4", 4);
    let wflat: Vec<f32> = ww.iter().flatten().copied().collect();
    let wacc = bin.floats(&wflat, "VEC4", 4, false);
    let mut ibm = Vec::new();
    for y in JOINT_HEIGHTS {
        // Column-major translation by -y.
        ibm.extend_from_slice(&[
            1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, -y, 0.0, 1.0,
        ]);
    }
    let ibm = bin.floats(&ibm, "MAT4", 16, false);
    // Joint 1: LINEAR rotation 0 -> 45° about Z over [0, 1].
    let mut times = vec![0.0f32, 1.0];
    if let Corruption::KeyTime(k, t) = corruption {
        times[k % 2] = t;
    }
    let t_lin = bin.floats(&times, "SCALAR", 1, true);
    let (s45, c45) = (
        std::f32::consts::FRAC_PI_8.sin(),
        std::f32::consts::FRAC_PI_8.cos(),
    );
    let r_lin = bin.floats(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, s45, c45], "VEC4", 4, false);
    // Joint 2: CUBICSPLINE with zero tangents, the same rotation.
    let t_cub = bin.floats(&[0.0, 1.0], "SCALAR", 1, true);
    let zero = [0.0f32; 4];
    let mut cub = Vec::new();
    for v in [[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, s45, c45]] {
        cub.extend_from_slice(&zero);
        cub.extend_from_slice(&v);
        cub.extend_from_slice(&zero);
    }
    let r_cub = bin.floats(&cub, "VEC4", 4, false);
    // Root: STEP scale that stays at 1.
    let s_step = bin.floats(&[1.0, 1.0, 1.0, 1.0, 1.0, 1.0], "VEC3", 3, false);
    let sampler0 = match corruption {
        Corruption::SamplerIndex(s) => s,
        _ => 0,
    };
    let body = format!(
        r#""scene":0,"scenes":[{{"nodes":[0,3]}}],
        "nodes":[{{"name":"root","children":[1]}},{{"name":"elbow","translation":[0,1,0],"children":[2]}},{{"name":"wrist","translation":[0,1,0]}},{{"name":"cylinder","mesh":0,"skin":0}}],
        "skins":[{{"joints":[0,1,2],"inverseBindMatrices":{ibm}}}],
        "meshes":[{{"name":"cylinder","primitives":[{{"attributes":{{"POSITION":{pos},"JOINTS_0":{jacc},"WEIGHTS_0":{wacc}}},"indices":{ind}}}]}}],
        "animations":[{{"name":"bend","channels":[{{"sampler":{sampler0},"target":{{"node":1,"path":"rotation"}}}},{{"sampler":1,"target":{{"node":2,"path":"rotation"}}}},{{"sampler":2,"target":{{"node":0,"path":"scale"}}}}],
          "samplers":[{{"input":{t_lin},"output":{r_lin},"interpolation":"LINEAR"}},{{"input":{t_cub},"output":{r_cub},"interpolation":"CUBICSPLINE"}},{{"input":{t_cub},"output":{s_step},"interpolation":"STEP"}}]}}]"#
    );
    Fixture {
        glb: bin.glb(&body),
        positions,
        indices,
        joints,
        weights,
    }
}

/// The morph sphere (see the module docs): `rings` latitude rings of `segments` vertices.
pub fn morph_sphere(rings: usize, segments: usize) -> Fixture {
    let mut positions = Vec::new();
    for r in 0..rings {
        let lat = -std::f32::consts::FRAC_PI_2
            + std::f32::consts::PI * (r + 1) as f32 / (rings + 1) as f32;
        for k in 0..segments {
            let a = std::f32::consts::TAU * k as f32 / segments as f32;
            positions.push([lat.cos() * a.cos(), lat.sin(), -lat.cos() * a.sin()]);
        }
    }
    positions.push([0.0, -1.0, 0.0]);
    positions.push([0.0, 1.0, 0.0]);
    let indices = tube_indices(rings, segments);
    let [ax, ay, az] = MORPH_AXES;
    let mut dp = Vec::new();
    let mut dn = Vec::new();
    let mut normals = Vec::new();
    for p in &positions {
        dp.extend_from_slice(&[p[0] * (ax - 1.0), p[1] * (ay - 1.0), p[2] * (az - 1.0)]);
        // The ellipsoid's normal at the image of p is ∝ (x/a, y/b, z/c).
        let e = [p[0] / ax, p[1] / ay, p[2] / az];
        let l = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
        dn.extend_from_slice(&[e[0] / l - p[0], e[1] / l - p[1], e[2] / l - p[2]]);
        normals.extend_from_slice(p);
    }
    let mut bin = Bin::new();
    let flat: Vec<f32> = positions.iter().flatten().copied().collect();
    let pos = bin.floats(&flat, "VEC3", 3, true);
    let nrm = bin.floats(&normals, "VEC3", 3, false);
    let idx: Vec<u32> = indices.iter().flatten().copied().collect();
    let ind = bin.u32s(&idx);
    let tp = bin.floats(&dp, "VEC3", 3, true);
    let tn = bin.floats(&dn, "VEC3", 3, false);
    let times = bin.floats(&[0.0, 1.0], "SCALAR", 1, true);
    let values = bin.floats(&[0.0, 1.0], "SCALAR", 1, false);
    let body = format!(
        r#""scene":0,"scenes":[{{"nodes":[0]}}],
        "nodes":[{{"name":"ball","mesh":0}}],
        "meshes":[{{"name":"ball","weights":[0],"primitives":[{{"attributes":{{"POSITION":{pos},"NORMAL":{nrm}}},"indices":{ind},"targets":[{{"POSITION":{tp},"NORMAL":{tn}}}]}}]}}],
        "animations":[{{"name":"squash","channels":[{{"sampler":0,"target":{{"node":0,"path":"weights"}}}}],
          "samplers":[{{"input":{times},"output":{values},"interpolation":"LINEAR"}}]}}]"#
    );
    Fixture {
        glb: bin.glb(&body),
        positions,
        indices,
        joints: Vec::new(),
        weights: Vec::new(),
    }
}

/// Writes `fixture`'s GLB to `name` in a temporary folder of this process and returns the path.
pub fn write_temp(fixture: &Fixture, name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("inkshade-fixtures-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(name);
    if let Err(e) = std::fs::write(&path, &fixture.glb) {
        panic!("cannot write {}: {e}", path.display());
    }
    path
}
