//! The indexed triangle mesh every loader produces and every later stage consumes.

use crate::par::prelude::*;
use glam::{Vec2, Vec3, Vec4};

/// Meshes with at least this many triangles take their bounds in parallel, in chunks of this
/// many triangles.
const PAR_TRIANGLES: usize = 1 << 16;

/// An RGBA8 texture image, decoded from a model's texture file.
///
/// Texels are stored row by row from the top, 4 bytes each, in sRGB encoding (as the files store
/// them); the renderer decodes them to linear.
///
/// The texels are shared: cloning a texture (every material that uses one image holds a clone)
/// copies a pointer, not the pixels. Build one from a `Vec<u8>` with `.into()`.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels (at least 1).
    pub width: u32,
    /// Height in texels (at least 1).
    pub height: u32,
    /// `width * height * 4` bytes of sRGB-encoded RGBA, shared by every clone.
    pub rgba8: std::sync::Arc<[u8]>,
    /// Where the texture came from (a path or `"embedded"`), for messages.
    pub source: String,
}

/// A surface material: what the toon model uses as `a_m` and `d_m` unless a style overrides them.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The material's name in the file, or `"default"`.
    pub name: String,
    /// Linear RGBA base colour (OBJ `Kd`, glTF `baseColorFactor`). Default: light grey.
    pub base_color: Vec4,
    /// Optional base-colour texture, multiplied with `base_color` (OBJ `map_Kd`, glTF
    /// `baseColorTexture`).
    pub texture: Option<Texture>,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            name: "default".to_owned(),
            base_color: Vec4::new(0.8, 0.8, 0.8, 1.0),
            texture: None,
        }
    }
}

/// One indexed triangle mesh: what every loader returns.
///
/// Invariants, kept by loaders and checked by [`Mesh::validate`]:
/// - every index in `indices` is `< positions.len()`;
/// - `normals`, `uvs` and `colors`, when present, have `positions.len()` entries;
/// - `material_ids` has one entry per triangle, each `< materials.len()`;
/// - `materials` is never empty (loaders add [`Material::default`] when a file has none);
/// - all coordinates are finite.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions in model units.
    pub positions: Vec<Vec3>,
    /// Optional unit vertex normals.
    pub normals: Option<Vec<Vec3>>,
    /// Optional texture coordinates, with (0,0) at the image's top-left texel (glTF convention;
    /// OBJ/PLY loaders flip V).
    pub uvs: Option<Vec<Vec2>>,
    /// Optional linear RGBA vertex colours.
    pub colors: Option<Vec<Vec4>>,
    /// Triangles as three vertex indices, counter-clockwise when seen from outside.
    pub indices: Vec<[u32; 3]>,
    /// Per-triangle index into `materials`.
    pub material_ids: Vec<u32>,
    /// Materials referenced by `material_ids`.
    pub materials: Vec<Material>,
    /// Names of the objects or groups the file holds (OBJ `o`/`g`, glTF nodes with meshes).
    pub objects: Vec<String>,
}

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Aabb {
    /// The box's centre.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// The length of the box's diagonal.
    pub fn diagonal(&self) -> f32 {
        (self.max - self.min).length()
    }
}

impl Mesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Bounding box of the positions that triangles reference, or `None` for a mesh without
    /// triangles.
    pub fn bounds(&self) -> Option<Aabb> {
        let first = self.positions[*self.indices.first()?.first()? as usize];
        // In parallel over chunks of triangles for big meshes (minima and maxima do not
        // depend on the order they are taken in).
        let chunk = |tris: &[[u32; 3]]| {
            tris.iter().flatten().fold((first, first), |(lo, hi), &i| {
                let p = self.positions[i as usize];
                (lo.min(p), hi.max(p))
            })
        };
        let (min, max) = if self.indices.len() < PAR_TRIANGLES {
            chunk(&self.indices)
        } else {
            self.indices
                .par_chunks(PAR_TRIANGLES)
                .map(chunk)
                .reduce(|| (first, first), |a, b| (a.0.min(b.0), a.1.max(b.1)))
        };
        Some(Aabb { min, max })
    }

    /// The centre of the bounding box and the largest distance from it to a vertex that a
    /// triangle uses: a bounding sphere that hugs round models (the box's own sphere is up to
    /// √3 times larger for a sphere). `None` for a mesh without triangles.
    pub fn bounding_sphere(&self) -> Option<(Vec3, f32)> {
        let c = self.bounds()?.center();
        let chunk = |tris: &[[u32; 3]]| {
            tris.iter()
                .flatten()
                .map(|&i| self.positions[i as usize].distance_squared(c))
                .fold(0.0f32, f32::max)
        };
        let r2 = if self.indices.len() < PAR_TRIANGLES {
            chunk(&self.indices)
        } else {
            self.indices
                .par_chunks(PAR_TRIANGLES)
                .map(chunk)
                .reduce(|| 0.0, f32::max)
        };
        Some((c, r2.sqrt()))
    }

    /// Checks the invariants listed on [`Mesh`] and returns a description of the first broken one.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(format!("vertex {i} has a non-finite coordinate"));
        }
        for (name, len) in [
            ("normals", self.normals.as_ref().map(Vec::len)),
            ("uvs", self.uvs.as_ref().map(Vec::len)),
            ("colors", self.colors.as_ref().map(Vec::len)),
        ] {
            if let Some(len) = len
                && len != n
            {
                return Err(format!("{name} has {len} entries for {n} vertices"));
            }
        }
        if let Some((t, _)) = self
            .indices
            .iter()
            .enumerate()
            .find(|(_, tri)| tri.iter().any(|&i| i as usize >= n))
        {
            return Err(format!(
                "triangle {t} has an index out of range (vertices: {n})"
            ));
        }
        if self.material_ids.len() != self.indices.len() {
            return Err(format!(
                "{} material ids for {} triangles",
                self.material_ids.len(),
                self.indices.len()
            ));
        }
        if self.materials.is_empty() {
            return Err("no materials".to_owned());
        }
        if let Some(t) = self
            .material_ids
            .iter()
            .position(|&m| m as usize >= self.materials.len())
        {
            return Err(format!("triangle {t} has a material id out of range"));
        }
        Ok(())
    }

    /// The unit normal of triangle `t` (zero for a degenerate triangle), from its winding.
    pub fn face_normal(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.indices[t].map(|i| self.positions[i as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    }
}
