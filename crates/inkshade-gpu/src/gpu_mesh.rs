//! A mesh uploaded to the GPU: interleaved vertices, triangles grouped by material, and one bind
//! group (base colour, texture, sampler) per material.

use std::ops::Range;
use std::time::{Duration, Instant};

use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3, Vec4};
use inkshade_core::mesh::{Aabb, Mesh, Texture};
use inkshade_core::spatial_sort::{centroid_morton_keys, radix_sort};
use inkshade_core::topology::HoleCaps;
use rayon::prelude::*;
use wgpu::util::DeviceExt;

use crate::cull::bounds::Cluster;
use crate::error::GpuError;

/// One interleaved vertex as the shaders read it (48 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
    pub color: [f32; 4],
}

pub(crate) const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 4] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x4];

/// The material uniform of the shader (`Material` in mesh.wgsl).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
struct MaterialUniform {
    color: [f32; 4],
}

/// One draw call: a contiguous index range that uses one material.
#[derive(Debug)]
pub(crate) struct Draw {
    pub indices: Range<u32>,
    /// This draw's clusters in [`GpuMesh::clusters`].
    pub clusters: Range<usize>,
    pub bind_group: wgpu::BindGroup,
    /// The material has a texture (its pipeline samples it; others skip the sample).
    pub textured: bool,
}

/// A mesh on the GPU, made by [`crate::Renderer::upload`]. Only use it with the renderer that
/// made it.
#[derive(Debug)]
pub struct GpuMesh {
    pub(crate) vertices: wgpu::Buffer,
    pub(crate) indices: wgpu::Buffer,
    pub(crate) draws: Vec<Draw>,
    /// Every draw's clusters, in index order (see [`crate::cull::bounds`]).
    pub(crate) clusters: Vec<Cluster>,
    /// The index buffer's contents, from which each culled frame copies the triangles the
    /// GPU may draw.
    pub(crate) cpu_indices: Vec<u32>,
    /// Each triangle's plane (see [`crate::cull::bounds::planes`]), in index order.
    pub(crate) planes: Vec<glam::Vec4>,
    /// The vertex positions, for [`crate::cull::bounds::Coverage`].
    pub(crate) cpu_positions: Vec<Vec3>,
    bounds: Option<Aabb>,
    sphere: Option<(Vec3, f32)>,
    triangles: usize,
    vertex_count: usize,
    flat_normals: bool,
    closed: bool,
    caps: Option<HoleCaps>,
    vertex_colors: bool,
    upload_time: Duration,
}

impl GpuMesh {
    /// Declares whether the mesh is closed and consistently oriented with its faces turned
    /// outward: every edge has exactly two triangles, wound oppositely, and each component's
    /// signed volume is positive (what [`inkshade_core::topology::prepare`] makes of a
    /// watertight mesh; see [`inkshade_core::topology::PrepareReport::is_closed`]).
    ///
    /// The renderer then culls back faces whenever the whole mesh lies beyond the near plane:
    /// from outside, the first surface a ray meets on a closed outward shell always faces it,
    /// so culling changes no pixel and saves the rasterization of about half the triangles.
    /// Declaring an open or inward mesh closed makes holes appear. Default: not closed.
    pub fn set_closed(&mut self, closed: bool) {
        self.closed = closed;
    }

    /// Gives an open mesh its hole patches ([`HoleCaps::build`]): the renderer then also culls
    /// its back faces whenever the whole mesh lies beyond the near plane, and draws them again
    /// inside the rectangles where a patch faces the eye ([`HoleCaps::facing_rects`]), so the
    /// frame is unchanged. `None` (the default) removes them.
    pub fn set_hole_caps(&mut self, caps: Option<HoleCaps>) {
        self.caps = caps;
    }

    /// The holes given by [`GpuMesh::set_hole_caps`].
    pub fn hole_caps(&self) -> Option<&HoleCaps> {
        self.caps.as_ref()
    }

    /// Whether the mesh was declared closed ([`GpuMesh::set_closed`]).
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// The bounding box of the mesh's triangles (`None` for a mesh without triangles).
    pub fn bounds(&self) -> Option<Aabb> {
        self.bounds
    }

    /// A sphere around every vertex the triangles use (see
    /// [`inkshade_core::mesh::Mesh::bounding_sphere`]); `None` for a mesh without triangles.
    pub fn bounding_sphere(&self) -> Option<(Vec3, f32)> {
        self.sphere
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles
    }

    /// Number of GPU vertices (more than the mesh's when face normals had to be made).
    pub fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// Whether the mesh had no normals, so each triangle got its face normal (flat shading).
    pub fn flat_normals(&self) -> bool {
        self.flat_normals
    }

    /// How long the upload took (building the vertex data and creating the buffers).
    pub fn upload_time(&self) -> Duration {
        self.upload_time
    }

    /// Whether the mesh has per-vertex colours (otherwise the shader skips them).
    pub fn has_vertex_colors(&self) -> bool {
        self.vertex_colors
    }

    /// Number of draw calls per frame (one per material that has triangles).
    pub fn draw_count(&self) -> usize {
        self.draws.len()
    }
}

/// The CPU side of an upload. The interleaved vertices are not stored: [`Geometry::vertex`]
/// makes each one from the mesh, and the upload writes them straight into the GPU buffer's
/// mapped memory (one copy of the largest array of an upload, instead of three).
struct Geometry {
    /// For indexed vertices, the mesh vertex of each GPU vertex; for flat normals, the
    /// triangle of each group of three GPU vertices.
    source: Vec<u32>,
    /// Triangle indices, grouped by material.
    indices: Vec<u32>,
    /// Per material with triangles: its id and its range in `indices`.
    ranges: Vec<(u32, Range<u32>)>,
    /// Whether face normals replaced missing vertex normals.
    flat: bool,
}

impl Geometry {
    /// Number of GPU vertices.
    fn vertex_count(&self) -> usize {
        if self.flat {
            3 * self.source.len()
        } else {
            self.source.len()
        }
    }

    /// GPU vertex `k`.
    fn vertex(&self, mesh: &Mesh, k: usize) -> Vertex {
        if self.flat {
            let t = self.source[k / 3] as usize;
            let i = mesh.indices[t][k % 3] as usize;
            make_vertex(mesh, i, mesh.face_normal(t))
        } else {
            let i = self.source[k] as usize;
            let n = mesh
                .normals
                .as_ref()
                .and_then(|n| n.get(i).copied())
                .unwrap_or(Vec3::Z);
            make_vertex(mesh, i, n)
        }
    }

    /// Every GPU vertex, in order (what the upload writes into the buffer).
    #[cfg(test)]
    fn vertices(&self, mesh: &Mesh) -> Vec<Vertex> {
        (0..self.vertex_count())
            .map(|k| self.vertex(mesh, k))
            .collect()
    }

    /// Writes every GPU vertex into `out` (`vertex_count` vertices' bytes): chunks made in
    /// parallel into one reused buffer, each copied into the mapped memory (which is written
    /// from one thread: a mapped range cannot be shared between threads).
    fn write_vertices(&self, mesh: &Mesh, out: wgpu::WriteOnly<'_, [u8]>) {
        const CHUNK: usize = 1 << 16;
        let size = std::mem::size_of::<Vertex>();
        let total = self.vertex_count();
        let mut buf: Vec<Vertex> = Vec::with_capacity(CHUNK.min(total));
        let mut rest = out;
        let mut first = 0;
        while first < total {
            let n = CHUNK.min(total - first);
            buf.clear();
            buf.par_extend(
                (first..first + n)
                    .into_par_iter()
                    .map(|k| self.vertex(mesh, k)),
            );
            let (mut part, tail) = rest.split_at(n * size);
            part.copy_from_slice(bytemuck::cast_slice(&buf));
            rest = tail;
            first += n;
        }
    }
}

/// The GPU vertex of mesh vertex `i` with normal `n` (defaults for missing attributes).
fn make_vertex(mesh: &Mesh, i: usize, n: Vec3) -> Vertex {
    Vertex {
        position: mesh.positions.get(i).copied().unwrap_or(Vec3::ZERO).into(),
        normal: n.into(),
        uv: mesh
            .uvs
            .as_ref()
            .and_then(|u| u.get(i).copied())
            .unwrap_or(Vec2::ZERO)
            .into(),
        color: mesh
            .colors
            .as_ref()
            .and_then(|c| c.get(i).copied())
            .unwrap_or(Vec4::ONE)
            .into(),
    }
}

/// Renumbers vertices in the order `indices` first uses them (and rewrites `indices` to
/// match); vertices no triangle uses go last. Returns, for each new vertex, its old number.
/// With the triangles in Morton order, consecutive triangles then read vertices that lie
/// together in memory: the GPU's vertex fetch and the per-frame coverage test
/// (`cull::bounds::Coverage`) stop missing the cache on every corner, as they did in a scanned
/// model's file order. The caller builds the vertices in the new order directly, so no second
/// copy of the interleaved vertices is made.
fn first_use_order(vertex_count: usize, indices: &mut [u32]) -> Vec<u32> {
    const UNSEEN: u32 = u32::MAX;
    let mut new_of = vec![UNSEEN; vertex_count];
    let mut next = 0u32;
    for i in indices.iter_mut() {
        // Indices were validated against the vertex count; one that is not stays as it is.
        if let Some(slot) = new_of.get_mut(*i as usize) {
            if *slot == UNSEEN {
                *slot = next;
                next += 1;
            }
            *i = *slot;
        }
    }
    for slot in new_of.iter_mut().filter(|s| **s == UNSEEN) {
        *slot = next;
        next += 1;
    }
    let mut old_of = vec![0u32; vertex_count];
    for (old, &new) in new_of.iter().enumerate() {
        old_of[new as usize] = old as u32;
    }
    old_of
}

/// Builds interleaved vertices and material-sorted indices on the CPU.
fn build_geometry(mesh: &Mesh) -> Geometry {
    // Triangles grouped by material with a counting sort, so each material is one draw.
    let material_count = mesh.materials.len().max(1);
    let mut counts = vec![0u32; material_count];
    for &m in &mesh.material_ids {
        if let Some(c) = counts.get_mut(m as usize) {
            *c += 1;
        }
    }
    let mut starts = vec![0u32; material_count];
    let mut acc = 0u32;
    for (s, &c) in starts.iter_mut().zip(&counts) {
        *s = acc;
        acc += c;
    }
    let mut order = vec![0u32; acc as usize];
    let mut next = starts.clone();
    for (t, &m) in mesh.material_ids.iter().enumerate() {
        if let (Some(slot), true) = (next.get_mut(m as usize), t < mesh.indices.len()) {
            order[*slot as usize] = t as u32;
            *slot += 1;
        }
    }
    // Within each material, triangles in Morton order of their centroids: neighbouring
    // triangles share vertices, so a software rasterizer's small vertex cache hits far more
    // often (bunny's file order needs 2.05 vertex-shader runs per triangle in a simulated
    // 256-entry direct-mapped cache, Morton order 0.65). Keys are unique, so the order is
    // deterministic.
    let keys = centroid_morton_keys(mesh);
    let mut rest = order.as_mut_slice();
    let (mut packed, mut scratch): (Vec<u64>, Vec<u64>) = (Vec::new(), Vec::new());
    for &c in &counts {
        let (group, tail) = rest.split_at_mut((c as usize).min(rest.len()));
        // (key, triangle) packed in one integer, sorted by key with a stable radix sort (the
        // group is in triangle order, so ties stay in triangle order).
        packed.clear();
        packed.par_extend(group.par_iter().map(|&t| {
            u64::from(keys.get(t as usize).copied().unwrap_or(u32::MAX)) << 32 | u64::from(t)
        }));
        radix_sort(&mut packed, &mut scratch, |&p| p, 32..64);
        group
            .par_iter_mut()
            .zip(packed.par_iter())
            .for_each(|(t, &p)| *t = p as u32);
        rest = tail;
    }
    let ranges: Vec<(u32, Range<u32>)> = starts
        .iter()
        .zip(&counts)
        .enumerate()
        .filter(|(_, (_, c))| **c > 0)
        .map(|(m, (&s, &c))| (m as u32, s * 3..(s + c) * 3))
        .collect();

    if mesh.normals.is_some() {
        let mut indices: Vec<u32> = order
            .par_iter()
            .flat_map_iter(|&t| mesh.indices[t as usize])
            .collect();
        drop(order);
        let source = first_use_order(mesh.positions.len(), &mut indices);
        Geometry {
            source,
            indices,
            ranges,
            flat: false,
        }
    } else {
        // No normals: each triangle gets its own three vertices with the face normal.
        let indices: Vec<u32> = (0..3 * order.len() as u32).collect();
        Geometry {
            source: order,
            indices,
            ranges,
            flat: true,
        }
    }
}

fn upload_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    tex: &Texture,
) -> Result<wgpu::Texture, GpuError> {
    let max = device.limits().max_texture_dimension_2d;
    let err = |reason: String| GpuError::InvalidTexture {
        source_name: tex.source.clone(),
        reason,
    };
    if tex.width == 0 || tex.height == 0 {
        return Err(err(format!(
            "it is {}x{} texels; both sides must be at least 1",
            tex.width, tex.height
        )));
    }
    if tex.width > max || tex.height > max {
        return Err(err(format!(
            "it is {}x{} texels but this GPU allows at most {max} per side; scale it down",
            tex.width, tex.height
        )));
    }
    let want = tex.width as usize * tex.height as usize * 4;
    if tex.rgba8.len() != want {
        return Err(err(format!(
            "it has {} bytes of pixels but {}x{} RGBA8 needs {want}",
            tex.rgba8.len(),
            tex.width,
            tex.height
        )));
    }
    let (levels, data) = mip_chain(tex.width, tex.height, &tex.rgba8);
    Ok(device.create_texture_with_data(
        queue,
        &wgpu::TextureDescriptor {
            label: Some("inkshade material texture"),
            size: wgpu::Extent3d {
                width: tex.width,
                height: tex.height,
                depth_or_array_layers: 1,
            },
            mip_level_count: levels,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            // The files store sRGB; sampling decodes to linear for the shader's maths.
            format: wgpu::TextureFormat::Rgba8UnormSrgb,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        &data,
    ))
}

/// The full mip chain of an sRGB RGBA8 image, level after level down to 1x1, each level a 2x2
/// box filter of the one above (clamped at odd edges), averaged in linear light so that
/// minified textures keep their brightness. Alpha is averaged as is. Returns the level count
/// and the concatenated pixels.
pub(crate) fn mip_chain(width: u32, height: u32, rgba8: &[u8]) -> (u32, Vec<u8>) {
    let levels = 32 - width.max(height).max(1).leading_zeros();
    let decode: Vec<f32> = (0..=255u8)
        .map(|v| inkshade_core::color::srgb_to_linear(f32::from(v) / 255.0))
        .collect();
    // Encoding through a table: a powf per channel and texel would dominate the upload of a
    // 2048^2 texture. 4096 steps of linear light are finer than one sRGB step everywhere.
    const STEPS: usize = 4096;
    let table: Vec<u8> = (0..=STEPS)
        .map(|i| {
            (inkshade_core::color::linear_to_srgb(i as f32 / STEPS as f32) * 255.0).round() as u8
        })
        .collect();
    let encode = |x: f32| {
        let i = (x.clamp(0.0, 1.0) * STEPS as f32).round() as usize;
        table.get(i).copied().unwrap_or(255)
    };
    let mut out = Vec::with_capacity(rgba8.len() * 4 / 3 + 16);
    out.extend_from_slice(rgba8);
    let (mut w, mut h) = (width as usize, height as usize);
    let mut start = 0usize;
    for _ in 1..levels {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let mut level = Vec::with_capacity(nw * nh * 4);
        for y in 0..nh {
            for x in 0..nw {
                let (x0, y0) = ((2 * x).min(w - 1), (2 * y).min(h - 1));
                let (x1, y1) = ((2 * x + 1).min(w - 1), (2 * y + 1).min(h - 1));
                let texel = |tx: usize, ty: usize, c: usize| {
                    out.get(start + (ty * w + tx) * 4 + c).copied().unwrap_or(0)
                };
                for c in 0..4 {
                    let corners = [(x0, y0), (x1, y0), (x0, y1), (x1, y1)];
                    if c == 3 {
                        let sum: u32 = corners
                            .iter()
                            .map(|&(a, b)| u32::from(texel(a, b, c)))
                            .sum();
                        level.push(((sum + 2) / 4) as u8);
                    } else {
                        let sum: f32 = corners
                            .iter()
                            .map(|&(a, b)| decode[usize::from(texel(a, b, c))])
                            .sum();
                        level.push(encode(0.25 * sum));
                    }
                }
            }
        }
        start = out.len();
        out.extend_from_slice(&level);
        (w, h) = (nw, nh);
    }
    (levels, out)
}

/// Everything the upload needs from the renderer.
pub(crate) struct UploadContext<'a> {
    pub device: &'a wgpu::Device,
    pub queue: &'a wgpu::Queue,
    pub material_layout: &'a wgpu::BindGroupLayout,
    pub sampler: &'a wgpu::Sampler,
    pub white: &'a wgpu::TextureView,
}

pub(crate) fn upload(ctx: &UploadContext<'_>, mesh: &Mesh) -> Result<GpuMesh, GpuError> {
    let start = Instant::now();
    mesh.validate()
        .map_err(|e| GpuError::InvalidMesh(format!("{e} (the loader should have refused it)")))?;
    let geometry = build_geometry(mesh);
    let vertex_count = geometry.vertex_count();
    let limits = ctx.device.limits();
    let vbytes = (vertex_count * std::mem::size_of::<Vertex>()) as u64;
    let ibytes = std::mem::size_of_val(geometry.indices.as_slice()) as u64;
    for (what, bytes) in [("vertex", vbytes), ("index", ibytes)] {
        if bytes > limits.max_buffer_size {
            return Err(GpuError::InvalidMesh(format!(
                "its {what} data is {bytes} bytes but this GPU allows buffers of at most {} \
                 bytes; decimate the mesh",
                limits.max_buffer_size
            )));
        }
    }
    // Empty meshes still get valid (non-empty) buffers so binding them is legal.
    let vbuf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("inkshade vertices"),
        size: vbytes.max(std::mem::size_of::<Vertex>() as u64),
        usage: wgpu::BufferUsages::VERTEX,
        mapped_at_creation: true,
    });
    if vertex_count > 0 {
        match vbuf.get_mapped_range_mut(..vbytes) {
            Ok(mut view) => geometry.write_vertices(mesh, view.slice(..)),
            Err(e) => {
                return Err(GpuError::InvalidMesh(format!(
                    "its vertex buffer could not be mapped ({e})"
                )));
            }
        }
    }
    vbuf.unmap();
    let idata: &[u8] = if geometry.indices.is_empty() {
        &[0u8; 4]
    } else {
        bytemuck::cast_slice(&geometry.indices)
    };
    let ibuf = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("inkshade indices"),
            contents: idata,
            usage: wgpu::BufferUsages::INDEX,
        });
    let Geometry {
        source,
        indices,
        ranges,
        flat: flat_normals,
    } = geometry;
    // Only the vertices' positions stay on the CPU (for the coverage test).
    let positions: Vec<Vec3> = if flat_normals {
        source
            .par_iter()
            .flat_map_iter(|&t| {
                mesh.indices[t as usize].map(|i| {
                    mesh.positions
                        .get(i as usize)
                        .copied()
                        .unwrap_or(Vec3::ZERO)
                })
            })
            .collect()
    } else {
        source
            .par_iter()
            .map(|&i| {
                mesh.positions
                    .get(i as usize)
                    .copied()
                    .unwrap_or(Vec3::ZERO)
            })
            .collect()
    };
    drop(source);
    let mut draws = Vec::with_capacity(ranges.len());
    let mut clusters = Vec::new();
    for (m, range) in ranges {
        let Some(material) = mesh.materials.get(m as usize) else {
            continue;
        };
        let uniform = MaterialUniform {
            color: material.base_color.into(),
        };
        let ubuf = ctx
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("inkshade material"),
                contents: bytemuck::bytes_of(&uniform),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let texture_view = match &material.texture {
            Some(t) => Some(
                upload_texture(ctx.device, ctx.queue, t)?
                    .create_view(&wgpu::TextureViewDescriptor::default()),
            ),
            None => None,
        };
        let view = texture_view.as_ref().unwrap_or(ctx.white);
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("inkshade material bind group"),
            layout: ctx.material_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: ubuf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(view),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: wgpu::BindingResource::Sampler(ctx.sampler),
                },
            ],
        });
        let first = clusters.len();
        clusters.extend(crate::cull::bounds::build(
            &positions,
            &indices,
            range.clone(),
        ));
        draws.push(Draw {
            clusters: first..clusters.len(),
            indices: range,
            bind_group,
            textured: texture_view.is_some(),
        });
    }
    let planes = crate::cull::bounds::planes(&positions, &indices);
    Ok(GpuMesh {
        vertices: vbuf,
        indices: ibuf,
        draws,
        clusters,
        cpu_indices: indices,
        planes,
        cpu_positions: positions,
        bounds: mesh.bounds(),
        sphere: mesh.bounding_sphere(),
        triangles: mesh.triangle_count(),
        vertex_count,
        flat_normals,
        closed: false,
        caps: None,
        vertex_colors: mesh.colors.is_some(),
        upload_time: start.elapsed(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vertices_are_renumbered_in_first_use_order() {
        let vertex = |k: u32| Vertex {
            position: [k as f32, 0.0, 0.0],
            normal: [0.0, 0.0, 1.0],
            uv: [0.0; 2],
            color: [1.0; 4],
        };
        // Vertex 2 is never used.
        let old: Vec<Vertex> = (0..6).map(vertex).collect();
        let old_indices = [5, 3, 0, 0, 3, 4, 1, 5, 4];
        let mut indices = old_indices;
        let old_of = first_use_order(old.len(), &mut indices);
        let new: Vec<Vertex> = old_of.iter().map(|&o| old[o as usize]).collect();
        assert_eq!(indices, [0, 1, 2, 2, 1, 3, 4, 0, 3]);
        // Every corner still reads the same vertex.
        for (&o, &n) in old_indices.iter().zip(&indices) {
            assert_eq!(new[n as usize].position, old[o as usize].position);
        }
        // The unused vertex goes last; nothing is lost.
        assert_eq!(new[5].position, [2.0, 0.0, 0.0]);
        let mut xs: Vec<f32> = new.iter().map(|v| v.position[0]).collect();
        xs.sort_by(f32::total_cmp);
        assert_eq!(xs, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
    }

    #[test]
    fn mip_chain_sizes_and_linear_light_average() {
        // 5x3: levels 5x3, 2x1, 1x1.
        let base: Vec<u8> = (0..5 * 3).flat_map(|_| [255, 0, 128, 255]).collect();
        let (levels, data) = mip_chain(5, 3, &base);
        assert_eq!(levels, 3);
        assert_eq!(data.len(), (15 + 2 + 1) * 4);
        // A uniform image stays uniform at every level.
        assert!(data.chunks_exact(4).all(|p| p == [255, 0, 128, 255]));
        // Black and white texels average to linear 0.5 (sRGB 188), not sRGB 128.
        let checker = [
            0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 255,
        ];
        let (levels, data) = mip_chain(2, 2, &checker);
        assert_eq!(levels, 2);
        assert_eq!(&data[16..20], &[188, 188, 188, 255]);
        // A single texel has one level.
        assert_eq!(mip_chain(1, 1, &[1, 2, 3, 4]), (1, vec![1, 2, 3, 4]));
        // 1 x 8: 4 levels, the short side stays 1.
        let (levels, data) = mip_chain(1, 8, &[7; 32]);
        assert_eq!((levels, data.len()), (4, (8 + 4 + 2 + 1) * 4));
    }
    use inkshade_core::mesh::Material;

    fn two_material_quad(normals: bool) -> Mesh {
        Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
            normals: normals.then(|| vec![Vec3::Z; 4]),
            indices: vec![[0, 1, 2], [0, 2, 3], [0, 1, 3]],
            material_ids: vec![1, 0, 1],
            materials: vec![Material::default(), Material::default()],
            ..Default::default()
        }
    }

    #[test]
    fn triangles_grouped_by_material() {
        let m = two_material_quad(true);
        let g = build_geometry(&m);
        let v = g.vertices(&m);
        let Geometry {
            indices: i,
            ranges,
            flat,
            ..
        } = g;
        assert!(!flat);
        assert_eq!(v.len(), 4);
        assert_eq!(ranges, vec![(0, 0..3), (1, 3..9)]);
        // Vertices are renumbered in first-use order: compare the mesh's own indices.
        let i: Vec<u32> = i
            .iter()
            .map(|&k| {
                let p = Vec3::from(v[k as usize].position);
                m.positions
                    .iter()
                    .position(|q| *q == p)
                    .expect("a mesh vertex") as u32
            })
            .collect();
        assert_eq!(&i[0..3], &[0, 2, 3]);
        // Material 1's two triangles, in Morton order of their centroids.
        let mut group: Vec<&[u32]> = i[3..9].chunks(3).collect();
        group.sort();
        assert_eq!(group, vec![&[0, 1, 2][..], &[0, 1, 3][..]]);
        assert_eq!(v[2].color, [1.0; 4]);
    }

    /// Vertex-cache misses per triangle of an index list, for a FIFO cache of 32 entries.
    fn misses_per_triangle(indices: &[u32]) -> f64 {
        let mut fifo = std::collections::VecDeque::new();
        let mut misses = 0;
        for &v in indices {
            if !fifo.contains(&v) {
                misses += 1;
                fifo.push_back(v);
                if fifo.len() > 32 {
                    fifo.pop_front();
                }
            }
        }
        misses as f64 / (indices.len() / 3) as f64
    }

    #[test]
    fn triangles_are_reordered_for_vertex_reuse() {
        // A 64 x 64 grid whose triangles come in a scrambled order.
        let n = 64u32;
        let positions = (0..=n)
            .flat_map(|y| (0..=n).map(move |x| Vec3::new(x as f32, y as f32, 0.0)))
            .collect();
        let mut indices = Vec::new();
        for y in 0..n {
            for x in 0..n {
                let i = y * (n + 1) + x;
                indices.push([i, i + 1, i + n + 2]);
                indices.push([i, i + n + 2, i + n + 1]);
            }
        }
        let count = indices.len();
        // A fixed permutation (multiplying by an odd number modulo a power of two).
        let scrambled: Vec<[u32; 3]> = (0..count)
            .map(|k| indices[(k * 2_654_435_761) % count])
            .collect();
        let mesh = Mesh {
            positions,
            normals: Some(vec![Vec3::Z; ((n + 1) * (n + 1)) as usize]),
            material_ids: vec![0; count],
            materials: vec![Material::default()],
            indices: scrambled.clone(),
            ..Default::default()
        };
        let before = misses_per_triangle(scrambled.as_flattened());
        let geometry = build_geometry(&mesh);
        let vertices = geometry.vertices(&mesh);
        let after = misses_per_triangle(&geometry.indices);
        assert!(
            before > 2.5,
            "the scrambled order misses {before} per triangle"
        );
        assert!(
            after < 1.0,
            "Morton order misses {after} per triangle (was {before})"
        );
        // The same triangles, each once (in the mesh's vertex numbering: the grid point).
        let mesh_index = |k: u32| {
            let p = vertices[k as usize].position;
            p[1] as u32 * (n + 1) + p[0] as u32
        };
        let mut a: Vec<[u32; 3]> = geometry
            .indices
            .chunks(3)
            .map(|c| [mesh_index(c[0]), mesh_index(c[1]), mesh_index(c[2])])
            .collect();
        let mut b = scrambled;
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }

    #[test]
    fn missing_normals_give_face_normals() {
        let m = two_material_quad(false);
        let g = build_geometry(&m);
        let v = g.vertices(&m);
        let Geometry {
            indices: i,
            ranges,
            flat,
            ..
        } = g;
        assert!(flat);
        assert_eq!(v.len(), 9);
        assert_eq!(i, (0..9).collect::<Vec<u32>>());
        assert_eq!(ranges.len(), 2);
        for vert in &v {
            assert_eq!(vert.normal, [0.0, 0.0, 1.0]);
        }
    }
}
