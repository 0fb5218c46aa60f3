//! The stroke layer: draws the CPU-tessellated strokes of `inkshade_core::stroke` over the
//! shaded image.
//!
//! Two passes after the mesh pass:
//! 1. strokes into an offscreen `Rgba16Float` layer of zeros, with **max** blending, so
//!    where stroke pieces overlap (round joins, crossings) coverage counts once and a
//!    transparent line colour never darkens at joins; visibility is tested per fragment at the
//!    stroke's centre line against the scene depth (see `stroke.wgsl`);
//!    (hidden line sets invert the test, see [`StrokeDepth::hidden`]);
//! 2. the layer composited over the resolved colour image with premultiplied "over" blending,
//!    drawn as quads over the 16x16-pixel tiles that stroke triangles touch (not a full-screen
//!    triangle, and not the stroke triangles again): each pixel of those tiles once, with few
//!    triangles. A software rasterizer pays per triangle on one thread, and the bunny's strokes
//!    are about 7,400 triangles (two per segment) but under 1,000 tile runs.
//!
//! The layer is not cleared whole each frame: the stroke pass first writes zeros over the
//! previous frame's tile quads, which hold every pixel that frame drew, so the layer is all
//! zeros again where it matters (a full clear of a 960x720 `Rgba16Float` layer is 5.5 MB of
//! stores, about 3% of the bunny's frame in the viewer). A new layer, or one whose last frame
//! is unknown, is cleared whole.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use inkshade_core::stroke::{StrokeMesh, StrokeVertex};
use inkshade_core::style::SetVisibility;

use crate::targets::COLOR_FORMAT;

const STROKE_WGSL: &str = include_str!("shaders/stroke.wgsl");
const COMPOSITE_WGSL: &str = include_str!("shaders/composite.wgsl");
const LAYER_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The stroke uniform at binding 1 for the vertex stage (composite.wgsl's `vs_main`), in the
/// composite's layout and the layer clear's.
const UNIFORM_AT_1: wgpu::BindGroupLayoutEntry = wgpu::BindGroupLayoutEntry {
    binding: 1,
    visibility: wgpu::ShaderStages::VERTEX,
    ty: wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: false,
        min_binding_size: None,
    },
    count: None,
};
/// Side of the composite's tiles, in pixels.
const TILE: u32 = 16;

/// How strokes are tested against the surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrokeDepth {
    /// Test each stroke's centre line against the scene depth (hidden lines stay hidden).
    /// `false` draws every stroke, e.g. for lines-only output without a surface.
    pub test: bool,
    /// Tolerance in NDC depth added to the scene depth before comparing. The caller also moves
    /// stroke points toward the eye before projecting them; this only absorbs rounding.
    pub epsilon: f32,
    /// With `test`, draw the fragments that fail it instead (hidden lines: those behind the
    /// surface), exactly the complement of the visible ones. Default: `false`.
    pub hidden: bool,
}

impl Default for StrokeDepth {
    fn default() -> Self {
        Self {
            test: true,
            epsilon: 1e-5,
            hidden: false,
        }
    }
}

impl StrokeDepth {
    /// The depth test of a line set: visible sets pass the test, hidden sets draw exactly the
    /// fragments that fail it ([`StrokeDepth::hidden`]), `all` skips it.
    pub fn for_set(visibility: SetVisibility) -> Self {
        let mut d = StrokeDepth::default();
        match visibility {
            SetVisibility::Visible => {}
            SetVisibility::Hidden => d.hidden = true,
            SetVisibility::All => d.test = false,
        }
        d
    }
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct StrokeUniform {
    viewport: [f32; 2],
    depth_eps: f32,
    depth_test: f32,
}

/// The stroke shader for a depth buffer with `samples` samples per pixel.
pub(crate) fn stroke_shader_source(samples: u32) -> String {
    if samples > 1 {
        STROKE_WGSL.replace("texture_2d<f32>", "texture_multisampled_2d<f32>")
    } else {
        STROKE_WGSL.to_owned()
    }
}

struct StrokePipeline {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::RenderPipeline,
}

/// GPU resources of the stroke layer, reused between frames.
pub(crate) struct StrokeLayer {
    pipelines: HashMap<u32, StrokePipeline>,
    composite_layout: wgpu::BindGroupLayout,
    /// composite.wgsl, for the composite pipelines made per target format.
    composite_module: wgpu::ShaderModule,
    /// The composite pipeline per colour format: the renderer's own ([`COLOR_FORMAT`]) and any
    /// format of a caller's view.
    composite: Vec<(wgpu::TextureFormat, wgpu::RenderPipeline)>,
    uniform: wgpu::Buffer,
    vertices: Option<(wgpu::Buffer, u64)>,
    indices: Option<(wgpu::Buffer, u64)>,
    /// The composite's quads: two triangles per run of touched tiles, pixel coordinates.
    tiles: Option<(wgpu::Buffer, u64)>,
    /// The previous frame's quads (the buffers swap each frame).
    prev_tiles: Option<(wgpu::Buffer, u64)>,
    /// Vertices in `prev_tiles` when the layer holds exactly that frame's strokes (zero
    /// elsewhere); `None` when the layer must be cleared whole.
    prev_count: Option<u32>,
    /// Writes zeros over quads (`fs_zero` in composite.wgsl), and its layout (the uniform).
    zero: wgpu::RenderPipeline,
    zero_layout: wgpu::BindGroupLayout,
    /// The coverage layer, at one size.
    layer: Option<(u32, u32, wgpu::TextureView)>,
}

/// The quads (two triangles each, pixel coordinates) that cover every 16x16 tile of a
/// `width` x `height` image that a triangle of `strokes` may cover, one quad per run of
/// touched tiles in a row.
pub(crate) fn tile_quads(strokes: &StrokeMesh, width: u32, height: u32) -> Vec<[f32; 2]> {
    let (tw, th) = (
        width.div_ceil(TILE) as usize,
        height.div_ceil(TILE) as usize,
    );
    let mut touched = vec![false; tw * th];
    let pos = |i: u32| strokes.vertices.get(i as usize).map(|v| v.pos);
    for t in strokes.indices.chunks_exact(3) {
        let (Some(a), Some(b), Some(c)) = (pos(t[0]), pos(t[1]), pos(t[2])) else {
            continue;
        };
        let lo = [a[0].min(b[0]).min(c[0]), a[1].min(b[1]).min(c[1])];
        let hi = [a[0].max(b[0]).max(c[0]), a[1].max(b[1]).max(c[1])];
        if !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite()) {
            continue;
        }
        // A pixel is drawn when its centre is inside: one pixel of margin is plenty.
        let tile = |v: f32, n: usize| ((v / TILE as f32).floor().max(0.0) as usize).min(n);
        let (x0, x1) = (tile(lo[0] - 1.0, tw), tile(hi[0] + 1.0, tw - 1));
        let (y0, y1) = (tile(lo[1] - 1.0, th), tile(hi[1] + 1.0, th - 1));
        for y in y0..=y1.min(th - 1) {
            for x in x0..=x1.min(tw - 1) {
                touched[y * tw + x] = true;
            }
        }
    }
    let mut quads = Vec::new();
    for y in 0..th {
        let row = &touched[y * tw..(y + 1) * tw];
        let mut x = 0;
        while x < tw {
            if !row[x] {
                x += 1;
                continue;
            }
            let start = x;
            while x < tw && row[x] {
                x += 1;
            }
            let x0 = (start as u32 * TILE) as f32;
            let x1 = ((x as u32 * TILE).min(width)) as f32;
            let y0 = (y as u32 * TILE) as f32;
            let y1 = (((y as u32 + 1) * TILE).min(height)) as f32;
            quads.extend([[x0, y0], [x1, y0], [x1, y1], [x0, y0], [x1, y1], [x0, y1]]);
        }
    }
    quads
}

/// A pipeline that draws tile quads with composite.wgsl's `vs_main` (pixel-coordinate
/// `Float32x2` vertices) and the fragment entry point `entry` into a `format` target, blended
/// by `blend` (`None` replaces). `label` names it and its layout, whose one group is `group`.
fn quad_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    (label, group): (&str, &wgpu::BindGroupLayout),
    (entry, format, blend): (&str, wgpu::TextureFormat, Option<wgpu::BlendState>),
) -> wgpu::RenderPipeline {
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &[Some(group)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<[f32; 2]>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x2],
            })],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The composite pipeline into a `format` target. The tile quads do not overlap, so each pixel
/// is composited once, with premultiplied "over" (one and one minus source alpha, for colour
/// and alpha).
fn composite_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    quad_pipeline(
        device,
        module,
        ("inkshade composite", layout),
        (
            "fs_main",
            format,
            Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
        ),
    )
}

impl StrokeLayer {
    /// The composite pipeline for a `format` target, made on first use.
    fn composite_for(&mut self, device: &wgpu::Device, format: wgpu::TextureFormat) -> usize {
        if let Some(i) = self.composite.iter().position(|(f, _)| *f == format) {
            return i;
        }
        let pipeline = composite_pipeline(
            device,
            &self.composite_module,
            &self.composite_layout,
            format,
        );
        self.composite.push((format, pipeline));
        self.composite.len() - 1
    }

    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let composite_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inkshade composite layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                UNIFORM_AT_1,
            ],
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("composite.wgsl"),
            source: wgpu::ShaderSource::Wgsl(COMPOSITE_WGSL.into()),
        });
        let composite = vec![(
            COLOR_FORMAT,
            composite_pipeline(device, &module, &composite_layout, COLOR_FORMAT),
        )];
        let zero_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inkshade layer clear layout"),
            entries: &[UNIFORM_AT_1],
        });
        let zero = quad_pipeline(
            device,
            &module,
            ("inkshade layer clear", &zero_layout),
            ("fs_zero", LAYER_FORMAT, None),
        );
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("inkshade stroke uniform"),
            size: std::mem::size_of::<StrokeUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Self {
            pipelines: HashMap::new(),
            composite_module: module,
            composite_layout,
            composite,
            uniform,
            vertices: None,
            indices: None,
            tiles: None,
            prev_tiles: None,
            prev_count: None,
            zero,
            zero_layout,
            layer: None,
        }
    }

    fn pipeline(&mut self, device: &wgpu::Device, samples: u32) -> &StrokePipeline {
        self.pipelines.entry(samples).or_insert_with(|| {
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("inkshade stroke layout"),
                entries: &[
                    wgpu::BindGroupLayoutEntry {
                        binding: 0,
                        visibility: wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::VERTEX,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Uniform,
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        count: None,
                    },
                    wgpu::BindGroupLayoutEntry {
                        binding: 1,
                        visibility: wgpu::ShaderStages::FRAGMENT,
                        // Depth read as unfilterable float: see stroke.wgsl.
                        ty: wgpu::BindingType::Texture {
                            sample_type: wgpu::TextureSampleType::Float { filterable: false },
                            view_dimension: wgpu::TextureViewDimension::D2,
                            multisampled: samples > 1,
                        },
                        count: None,
                    },
                ],
            });
            let source = stroke_shader_source(samples);
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("stroke.wgsl"),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
            let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("inkshade stroke"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            const ATTRS: [wgpu::VertexAttribute; 8] = wgpu::vertex_attr_array![
                0 => Float32x2, // pos
                1 => Float32,   // depth
                2 => Float32,   // dist
                3 => Float32,   // half_width
                4 => Float32x4, // color
                5 => Float32x2, // center (after stroke_id, see below)
                6 => Float32,   // along
                7 => Float32,   // len
            ];
            // StrokeVertex: pos 0, depth 8, dist 12, half_width 16, color 20, stroke_id 36,
            // center 40, along 48, len 52; 56 bytes.
            let mut attrs = ATTRS;
            attrs[5].offset = std::mem::offset_of!(StrokeVertex, center) as u64;
            attrs[6].offset = std::mem::offset_of!(StrokeVertex, along) as u64;
            attrs[7].offset = std::mem::offset_of!(StrokeVertex, len) as u64;
            let max = wgpu::BlendComponent {
                src_factor: wgpu::BlendFactor::One,
                dst_factor: wgpu::BlendFactor::One,
                operation: wgpu::BlendOperation::Max,
            };
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("inkshade strokes"),
                layout: Some(&pl),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<StrokeVertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attrs,
                    })],
                },
                // The tessellator does not keep a consistent winding.
                primitive: wgpu::PrimitiveState {
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: LAYER_FORMAT,
                        blend: Some(wgpu::BlendState {
                            color: max,
                            alpha: max,
                        }),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
            StrokePipeline { layout, pipeline }
        })
    }

    fn upload<T: Pod>(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        slot: &mut Option<(wgpu::Buffer, u64)>,
        data: &[T],
        usage: wgpu::BufferUsages,
    ) {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let size = bytes.len() as u64;
        match slot {
            Some((buf, cap)) if *cap >= size => queue.write_buffer(buf, 0, bytes),
            _ => {
                // Grow geometrically so a turntable or viewer stops reallocating.
                let cap = size.next_power_of_two().max(4096);
                let buf = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("inkshade stroke geometry"),
                    size: cap,
                    usage: usage | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                queue.write_buffer(&buf, 0, bytes);
                *slot = Some((buf, cap));
            }
        }
    }

    /// Records the stroke and composite passes into `encoder`.
    #[allow(
        clippy::too_many_arguments,
        reason = "one call site, in the renderer's frame"
    )]
    pub(crate) fn encode(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        strokes: &StrokeMesh,
        depth: StrokeDepth,
        scene_depth: &wgpu::TextureView,
        samples: u32,
        (color_view, color_format): (&wgpu::TextureView, wgpu::TextureFormat),
        (width, height): (u32, u32),
    ) {
        if strokes.indices.is_empty() {
            return;
        }
        let composite = self.composite_for(device, color_format);
        queue.write_buffer(
            &self.uniform,
            0,
            bytemuck::bytes_of(&StrokeUniform {
                viewport: [width as f32, height as f32],
                depth_eps: depth.epsilon,
                depth_test: match (depth.test, depth.hidden) {
                    (false, _) => 0.0,
                    (true, false) => 1.0,
                    (true, true) => 2.0,
                },
            }),
        );
        Self::upload(
            device,
            queue,
            &mut self.vertices,
            &strokes.vertices,
            wgpu::BufferUsages::VERTEX,
        );
        Self::upload(
            device,
            queue,
            &mut self.indices,
            &strokes.indices,
            wgpu::BufferUsages::INDEX,
        );
        let quads = tile_quads(strokes, width, height);
        // Last frame's quads move to `prev_tiles`; until this frame's pass is recorded the
        // layer's contents count as unknown.
        std::mem::swap(&mut self.tiles, &mut self.prev_tiles);
        let prev_count = self.prev_count.take();
        Self::upload(
            device,
            queue,
            &mut self.tiles,
            &quads,
            wgpu::BufferUsages::VERTEX,
        );
        let new_layer = !matches!(&self.layer, Some((w, h, ..)) if *w == width && *h == height);
        if new_layer {
            let texture = |label, format, usage| {
                device
                    .create_texture(&wgpu::TextureDescriptor {
                        label: Some(label),
                        size: wgpu::Extent3d {
                            width,
                            height,
                            depth_or_array_layers: 1,
                        },
                        mip_level_count: 1,
                        sample_count: 1,
                        dimension: wgpu::TextureDimension::D2,
                        format,
                        usage,
                        view_formats: &[],
                    })
                    .create_view(&Default::default())
            };
            let layer = texture(
                "inkshade stroke layer",
                LAYER_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            );
            self.layer = Some((width, height, layer));
        }

        // The pipeline first: it borrows `self` mutably (a cached entry may be created).
        self.pipeline(device, samples);
        let uniform = self.uniform.as_entire_binding();
        let Some(sp) = self.pipelines.get(&samples) else {
            return;
        };
        let stroke_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("inkshade stroke bind group"),
            layout: &sp.layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform,
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(scene_depth),
                },
            ],
        });
        let pipeline = sp.pipeline.clone();
        let (Some((_, _, layer)), Some((vb, _)), Some((ib, _)), Some((tiles, _))) =
            (&self.layer, &self.vertices, &self.indices, &self.tiles)
        else {
            return;
        };
        // Zeros over the previous frame's quads where the layer holds exactly those, else a
        // full clear.
        let dirty = match (new_layer, prev_count, &self.prev_tiles) {
            (false, Some(n), Some((buf, _))) => Some((buf, n)),
            _ => None,
        };
        let zero_bg = dirty.map(|_| {
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("inkshade layer clear bind group"),
                layout: &self.zero_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.uniform.as_entire_binding(),
                }],
            })
        });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("inkshade stroke pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: layer,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: match dirty {
                            Some(_) => wgpu::LoadOp::Load,
                            None => wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        },
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            if let (Some((buf, n)), Some(bg)) = (dirty, &zero_bg)
                && n > 0
            {
                pass.set_pipeline(&self.zero);
                pass.set_bind_group(0, bg, &[]);
                pass.set_vertex_buffer(0, buf.slice(..));
                pass.draw(0..n, 0..1);
            }
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &stroke_bg, &[]);
            pass.set_vertex_buffer(0, vb.slice(..));
            pass.set_index_buffer(ib.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..strokes.indices.len() as u32, 0, 0..1);
        }
        let composite_bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("inkshade composite bind group"),
            layout: &self.composite_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(layer),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.uniform.as_entire_binding(),
                },
            ],
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("inkshade composite pass"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.composite[composite].1);
        pass.set_bind_group(0, &composite_bg, &[]);
        pass.set_vertex_buffer(0, tiles.slice(..));
        pass.draw(0..quads.len() as u32, 0..1);
        drop(pass);
        // The layer now holds this frame's strokes, all inside its quads.
        self.prev_count = Some(quads.len() as u32);
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec2;
    use inkshade_core::stroke::{StrokeMesh, StrokeVertex};

    fn mesh(tris: &[[Vec2; 3]]) -> StrokeMesh {
        let mut m = StrokeMesh::default();
        for t in tris {
            for &p in t {
                m.indices.push(m.vertices.len() as u32);
                m.vertices.push(StrokeVertex {
                    pos: p,
                    ..bytemuck::Zeroable::zeroed()
                });
            }
        }
        m
    }

    #[test]
    fn tile_quads_cover_each_stroke_pixel_once() {
        let (w, h) = (100, 70);
        let tris = [
            // Within one tile, across a tile border, partly off the image, and off it.
            [
                Vec2::new(3.0, 3.0),
                Vec2::new(9.0, 4.0),
                Vec2::new(5.0, 10.0),
            ],
            [
                Vec2::new(20.0, 40.0),
                Vec2::new(70.0, 41.0),
                Vec2::new(69.0, 45.0),
            ],
            [
                Vec2::new(-30.0, 60.0),
                Vec2::new(10.0, 66.0),
                Vec2::new(95.0, 90.0),
            ],
            [
                Vec2::new(-50.0, -50.0),
                Vec2::new(-40.0, -50.0),
                Vec2::new(-45.0, -40.0),
            ],
        ];
        let quads = super::tile_quads(&mesh(&tris), w, h);
        assert_eq!(quads.len() % 6, 0);
        // How many quads cover each pixel centre.
        let mut cover = vec![0u32; (w * h) as usize];
        for q in quads.chunks_exact(6) {
            let (x0, y0, x1, y1) = (q[0][0], q[0][1], q[4][0], q[4][1]);
            assert!(
                x0 < x1 && y0 < y1 && x1 <= w as f32 && y1 <= h as f32,
                "{q:?}"
            );
            for y in y0 as u32..y1 as u32 {
                for x in x0 as u32..x1 as u32 {
                    cover[(y * w + x) as usize] += 1;
                }
            }
        }
        assert!(cover.iter().all(|&c| c <= 1), "quads overlap");
        let inside = |t: &[Vec2; 3], p: Vec2| {
            let e = |a: Vec2, b: Vec2| (b - a).perp_dot(p - a);
            let (d0, d1, d2) = (e(t[0], t[1]), e(t[1], t[2]), e(t[2], t[0]));
            (d0 >= 0.0 && d1 >= 0.0 && d2 >= 0.0) || (d0 <= 0.0 && d1 <= 0.0 && d2 <= 0.0)
        };
        let mut covered = 0;
        for y in 0..h {
            for x in 0..w {
                let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                if tris.iter().any(|t| inside(t, c)) {
                    assert_eq!(cover[(y * w + x) as usize], 1, "pixel {x},{y}");
                    covered += 1;
                }
            }
        }
        assert!(covered > 100);
        // Far fewer pixels than the image: the composite stays local.
        let total: u32 = cover.iter().sum();
        assert!(total < w * h / 2, "{total}");
    }

    #[test]
    fn both_stroke_shader_variants_validate() {
        for samples in [1, 4] {
            let src = super::stroke_shader_source(samples);
            let module = naga::front::wgsl::parse_str(&src)
                .unwrap_or_else(|e| panic!("{samples}x: {}", e.emit_to_string(&src)));
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::all(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("{samples}x: {e:?}"));
            assert_eq!(
                src.contains("var scene_depth: texture_multisampled_2d<f32>"),
                samples > 1,
                "{samples}x"
            );
        }
    }
}
