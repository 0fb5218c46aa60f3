//! The raster policy: every optimisation for a software rasterizer, chosen in one place from
//! the adapter.
//!
//! A software rasterizer (lavapipe, llvmpipe) sets up triangles and composes the window on the
//! CPU, so work the CPU can skip before the GPU sees it pays there: culling clusters and
//! triangles on the CPU, leaving out triangles that cover no pixel centre, culling open meshes
//! with a redraw behind their holes, a second render worker, and presenting through a CPU
//! compositor. A real GPU does none of that better than its own hardware: there the index
//! buffer goes as it is, back faces are culled by the GPU where that is exact (closed meshes),
//! and frames are presented through the wgpu surface. Both give the same images.

use crate::device::is_software;
use crate::error::GpuError;

/// The environment variable that forces a tuning: `software` or `hardware`.
pub const TUNING_ENV: &str = "INKSHADE_RASTER_TUNING";

/// How a host presents the frames it shows in a window.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Present {
    /// Through the wgpu surface, with no CPU round trip.
    Surface,
    /// Composed on the CPU and sent to the window system (softbuffer): cheaper where the GPU
    /// is itself the CPU.
    Software,
}

/// The raster policy of a [`Renderer`](crate::Renderer) and its hosts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RasterTuning {
    /// Culls clusters and triangles that face away on the CPU, and sends a copy of the indices
    /// that remain; off, the mesh's index buffer is sent as it is and only the GPU culls.
    pub cpu_cull: bool,
    /// With `cpu_cull`, single-sampled frames also leave out the triangles that cover no pixel
    /// centre (they make no fragment, so no pixel changes).
    pub coverage_cull: bool,
    /// Open meshes with hole patches
    /// ([`GpuMesh::set_hole_caps`](crate::GpuMesh::set_hole_caps)) are culled too, with their
    /// back faces drawn again inside the rectangles where a hole may show them; off, such
    /// meshes are drawn without culling.
    pub hole_redraw: bool,
    /// How many renderers a host (the viewer) should run in turn: 2 lets a software
    /// rasterizer draw one frame while the next is prepared.
    pub render_workers: u32,
    /// How a host should present its window.
    pub present: Present,
}

impl RasterTuning {
    /// The tuning for a software rasterizer: every CPU-side saving on, two render workers, the
    /// CPU compositor.
    pub const fn software() -> Self {
        RasterTuning {
            cpu_cull: true,
            coverage_cull: true,
            hole_redraw: true,
            render_workers: 2,
            present: Present::Software,
        }
    }

    /// The tuning for a GPU: the index buffer as it is (the GPU culls back faces of closed
    /// meshes), no coverage culling, no redraw behind holes, one render worker, the wgpu
    /// surface.
    pub const fn hardware() -> Self {
        RasterTuning {
            cpu_cull: false,
            coverage_cull: false,
            hole_redraw: false,
            render_workers: 1,
            present: Present::Surface,
        }
    }

    /// The tuning for `info`: [`TUNING_ENV`] when set, else [`RasterTuning::software`] for a
    /// software rasterizer ([`is_software`]) and [`RasterTuning::hardware`] for a GPU.
    ///
    /// # Errors
    /// [`GpuError::InvalidTuning`] when [`TUNING_ENV`] holds something other than `software`
    /// or `hardware`.
    pub fn for_adapter(info: &wgpu::AdapterInfo) -> Result<Self, GpuError> {
        match std::env::var_os(TUNING_ENV) {
            Some(v) => Self::parse(&v.to_string_lossy()),
            None if is_software(info) => Ok(Self::software()),
            None => Ok(Self::hardware()),
        }
    }

    /// A tuning by name: `software` or `hardware` (case and surrounding spaces ignored).
    ///
    /// # Errors
    /// [`GpuError::InvalidTuning`] for any other name.
    pub fn parse(name: &str) -> Result<Self, GpuError> {
        match name.trim().to_ascii_lowercase().as_str() {
            "software" => Ok(Self::software()),
            "hardware" => Ok(Self::hardware()),
            _ => Err(GpuError::InvalidTuning(format!(
                "{TUNING_ENV}={name:?}: use `software` or `hardware`, or leave it unset"
            ))),
        }
    }

    /// A short name: `software` or `hardware` for the presets, else the fields.
    pub fn name(&self) -> String {
        if *self == Self::software() {
            "software".to_owned()
        } else if *self == Self::hardware() {
            "hardware".to_owned()
        } else {
            format!("{self:?}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_others_are_refused() {
        assert_eq!(
            RasterTuning::parse("software").ok(),
            Some(RasterTuning::software())
        );
        assert_eq!(
            RasterTuning::parse(" Hardware ").ok(),
            Some(RasterTuning::hardware())
        );
        let e = RasterTuning::parse("fast").expect_err("refused");
        assert!(e.to_string().contains(TUNING_ENV), "{e}");
        assert_eq!(RasterTuning::software().name(), "software");
        assert_eq!(RasterTuning::hardware().name(), "hardware");
    }

    #[test]
    fn the_adapter_picks_the_preset() {
        if std::env::var_os(TUNING_ENV).is_some() {
            return;
        }
        let cpu = wgpu::AdapterInfo::new(wgpu::DeviceType::Cpu, wgpu::Backend::Vulkan);
        let gpu = wgpu::AdapterInfo::new(wgpu::DeviceType::DiscreteGpu, wgpu::Backend::Vulkan);
        assert_eq!(
            RasterTuning::for_adapter(&cpu).ok(),
            Some(RasterTuning::software())
        );
        assert_eq!(
            RasterTuning::for_adapter(&gpu).ok(),
            Some(RasterTuning::hardware())
        );
    }
}
