//! The mesh pipelines: the frame uniform, the shader switches (override constants), and the
//! cache of render pipelines by key.

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use inkshade_core::camera::Camera;
use inkshade_core::illum::{Evaluate, MAX_BANDS, ShadingModel, ShadingParams, SpecularModel};

use crate::cull::Cull;
use crate::gpu_mesh::{VERTEX_ATTRIBUTES, Vertex};
use crate::targets::DEPTH_FORMAT;

/// The frame uniform (`Frame` in mesh.wgsl), 416 bytes.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct FrameUniform {
    view_proj: [[f32; 4]; 4],
    view: [[f32; 4]; 4],
    light: [f32; 4],
    ambient_light: [f32; 4],
    diffuse_light: [f32; 4],
    specular: [f32; 4],
    ambient_mat: [f32; 4],
    diffuse_mat: [f32; 4],
    rim: [f32; 4],
    thresholds: [f32; 4],
    mode: [u32; 4],
    mode2: [u32; 4],
    bands: [[f32; 4]; MAX_BANDS],
}

impl FrameUniform {
    pub fn new(camera: &Camera, p: &ShadingParams) -> Self {
        let v3 = |v: glam::Vec3, w: f32| [v.x, v.y, v.z, w];
        let over = |o: Option<glam::Vec3>| match o {
            Some(c) => v3(c, 1.0),
            None => [0.0; 4],
        };
        let mut bands = [[0.0f32; 4]; MAX_BANDS];
        let effective = p.effective_bands();
        for (slot, b) in bands.iter_mut().zip(&effective) {
            *slot = v3(b.color, b.threshold);
        }
        let spec_mode = if !p.specular_enabled {
            0
        } else {
            match p.specular {
                SpecularModel::Paper => 1,
                SpecularModel::Phong => 2,
                SpecularModel::Blinn => 3,
            }
        };
        let (rim, rim_mode) = match &p.rim {
            Some(r) => (v3(r.color, r.threshold), if r.lit_only { 2 } else { 1 }),
            None => ([0.0; 4], 0),
        };
        FrameUniform {
            view_proj: camera.view_proj().to_cols_array_2d(),
            view: camera.view.to_cols_array_2d(),
            light: v3(camera.light_view(p), 0.0),
            ambient_light: v3(p.ambient_light, 0.0),
            diffuse_light: v3(p.diffuse_light, 0.0),
            specular: v3(p.specular_light * p.specular_material, p.shininess),
            ambient_mat: over(p.ambient_material),
            diffuse_mat: over(p.diffuse_material),
            rim,
            thresholds: [p.specular_threshold, 0.0, 0.0, 0.0],
            mode: [
                match p.shading {
                    ShadingModel::Phong => 0,
                    ShadingModel::Toon => 1,
                },
                spec_mode,
                u32::from(p.aa.analytic()),
                effective.len().min(MAX_BANDS) as u32,
            ],
            mode2: [u32::from(camera.ortho), rim_mode, 0, 0],
            bands,
        }
    }
}

/// The override constants of mesh.wgsl: the switches of the illumination model that select
/// code paths. Each combination is its own pipeline, so the shader carries no unused path.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct ShaderSpec {
    toon: bool,
    /// 0 off, 1 paper L.v, 2 Phong R.v, 3 Blinn n.H.
    specular: u32,
    analytic_aa: bool,
    bands: u32,
    /// 0 off, 1 everywhere, 2 lit side only.
    rim: u32,
    ortho: bool,
    textured: bool,
}

impl ShaderSpec {
    /// The switches of a frame's uniform (`mode`, `mode2`) for a draw with or without texture.
    pub fn new(uniform: &FrameUniform, textured: bool) -> Self {
        ShaderSpec {
            toon: uniform.mode[0] == 1,
            specular: uniform.mode[1],
            analytic_aa: uniform.mode[2] == 1,
            bands: uniform.mode[3],
            rim: uniform.mode2[1],
            ortho: uniform.mode2[0] == 1,
            textured,
        }
    }

    /// The values of mesh.wgsl's override constants.
    fn constants(&self) -> [(&'static str, f64); 7] {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        [
            ("TOON", flag(self.toon)),
            ("SPECULAR_MODE", f64::from(self.specular)),
            ("ANALYTIC_AA", flag(self.analytic_aa)),
            ("BAND_COUNT", f64::from(self.bands)),
            ("RIM_MODE", f64::from(self.rim)),
            ("ORTHO", flag(self.ortho)),
            ("TEXTURED", flag(self.textured)),
        ]
    }
}

/// Cache key of a render pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct PipelineKey {
    /// The colour target's format ([`COLOR_FORMAT`](crate::COLOR_FORMAT), or the format of a
    /// caller's view).
    pub format: wgpu::TextureFormat,
    pub samples: u32,
    pub evaluate: Evaluate,
    /// Colour writes on (false: depth only).
    pub surface: bool,
    /// Which faces are culled (see [`GpuMesh::set_closed`](crate::GpuMesh::set_closed) and
    /// [`GpuMesh::set_hole_caps`](crate::GpuMesh::set_hole_caps)).
    pub cull: Cull,
    /// Per-pixel shading of a draw without texture or vertex colours: the entry points that
    /// interpolate only the normal and position (`vs_pixel_plain`, `fs_pixel_plain`).
    pub plain: bool,
    pub spec: ShaderSpec,
}

/// mesh.wgsl, its bind group layouts, the frame uniform's buffer, and the pipelines made so
/// far.
pub(crate) struct Pipelines {
    shader: wgpu::ShaderModule,
    /// Layout of group 0: the frame uniform.
    pub frame_layout: wgpu::BindGroupLayout,
    /// Layout of group 1: a material's uniform, texture and sampler.
    pub material_layout: wgpu::BindGroupLayout,
    layout: wgpu::PipelineLayout,
    frame_buffer: wgpu::Buffer,
    /// The frame uniform bound as group 0.
    pub frame_bind_group: wgpu::BindGroup,
    cache: HashMap<PipelineKey, wgpu::RenderPipeline>,
}

impl Pipelines {
    /// Compiles mesh.wgsl and makes its layouts and the frame uniform buffer.
    pub fn new(device: &wgpu::Device) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("mesh.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shaders/mesh.wgsl").into()),
        });
        let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inkshade frame layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<FrameUniform>() as u64
                    ),
                },
                count: None,
            }],
        });
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("inkshade material layout"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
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
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 2,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("inkshade mesh pipeline layout"),
            bind_group_layouts: &[Some(&frame_layout), Some(&material_layout)],
            immediate_size: 0,
        });
        let frame_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("inkshade frame uniform"),
            size: std::mem::size_of::<FrameUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let frame_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("inkshade frame bind group"),
            layout: &frame_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: frame_buffer.as_entire_binding(),
            }],
        });
        Pipelines {
            shader,
            frame_layout,
            material_layout,
            layout,
            frame_buffer,
            frame_bind_group,
            cache: HashMap::new(),
        }
    }

    /// Writes the frame uniform.
    pub fn write_frame(&self, queue: &wgpu::Queue, uniform: &FrameUniform) {
        queue.write_buffer(&self.frame_buffer, 0, bytemuck::bytes_of(uniform));
    }

    /// The pipeline for `key`, if [`Pipelines::prepare`] made it.
    pub fn get(&self, key: &PipelineKey) -> Option<&wgpu::RenderPipeline> {
        self.cache.get(key)
    }

    /// Makes the pipeline for `key` unless it exists.
    pub fn prepare(&mut self, device: &wgpu::Device, key: PipelineKey) {
        let Pipelines {
            cache,
            shader,
            layout,
            ..
        } = self;
        cache.entry(key).or_insert_with(|| {
            let (vs, fs) = match key.evaluate {
                Evaluate::Pixel if key.plain => ("vs_pixel_plain", "fs_pixel_plain"),
                Evaluate::Pixel => ("vs_pixel", "fs_pixel"),
                Evaluate::Vertex => ("vs_vertex", "fs_vertex"),
            };
            let attributes: &[wgpu::VertexAttribute] = if key.plain {
                &VERTEX_ATTRIBUTES[..2]
            } else {
                &VERTEX_ATTRIBUTES
            };
            let constants = key.spec.constants();
            let compilation_options = wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            };
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("inkshade mesh pipeline"),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module: shader,
                    entry_point: Some(vs),
                    compilation_options: compilation_options.clone(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    // Open meshes show their back; the fragment shader flips the normal there.
                    cull_mode: match key.cull {
                        Cull::Off => None,
                        Cull::Back => Some(wgpu::Face::Back),
                        Cull::Front => Some(wgpu::Face::Front),
                    },
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: key.samples,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: shader,
                    entry_point: Some(fs),
                    compilation_options,
                    targets: &[Some(wgpu::ColorTargetState {
                        format: key.format,
                        blend: None,
                        write_mask: if key.surface {
                            wgpu::ColorWrites::ALL
                        } else {
                            wgpu::ColorWrites::empty()
                        },
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_uniform_matches_the_wgsl_layout() {
        // mesh.wgsl: 2 mat4 + 8 vec4<f32> + 2 vec4<u32> + 8 bands.
        assert_eq!(
            std::mem::size_of::<FrameUniform>(),
            2 * 64 + 8 * 16 + 2 * 16 + 8 * 16
        );
    }
}
