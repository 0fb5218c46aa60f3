//! The device: which wgpu backend and adapter to use, whether an adapter is a software
//! rasterizer, and how wgpu's errors become [`GpuError`]s.

use serde::{Deserialize, Serialize};

use crate::error::GpuError;

/// Which wgpu backend to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BackendChoice {
    /// The best available: `WGPU_BACKEND` if set, else every backend, preferring a real GPU,
    /// then lavapipe (Vulkan), then llvmpipe (OpenGL). Default.
    #[default]
    Auto,
    /// Vulkan only (a GPU driver or lavapipe).
    Vulkan,
    /// OpenGL (ES) only, through EGL (a GPU driver or llvmpipe).
    Gl,
}

/// How to create a [`Renderer`](crate::Renderer).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct GpuOptions {
    /// The backend; `None` means [`BackendChoice::Auto`]. An explicit Vulkan or GL choice wins
    /// over the `WGPU_BACKEND` environment variable. Ignored by
    /// [`Renderer::from_device`](crate::Renderer::from_device). Default: `None`.
    pub backend: Option<BackendChoice>,
}

/// The wgpu backends a [`BackendChoice`] allows (`Auto`: `WGPU_BACKEND` if set, else all).
pub fn backends(choice: BackendChoice) -> wgpu::Backends {
    match choice {
        BackendChoice::Vulkan => wgpu::Backends::VULKAN,
        BackendChoice::Gl => wgpu::Backends::GL,
        BackendChoice::Auto => wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all()),
    }
}

/// Whether `info` is a software rasterizer: wgpu's [`wgpu::DeviceType::Cpu`] (lavapipe,
/// SwiftShader, WARP), or Mesa's llvmpipe, which on the GL backend may not say `Cpu`. The one
/// test of the renderer, the viewer and
/// [`RasterTuning::for_adapter`](crate::RasterTuning::for_adapter).
pub fn is_software(info: &wgpu::AdapterInfo) -> bool {
    info.device_type == wgpu::DeviceType::Cpu || info.name.to_lowercase().contains("llvmpipe")
}

/// Sort key of an adapter, lower first: real GPUs first, then software ([`is_software`]);
/// Vulkan before GL within a kind. The renderer and the viewer's window pick adapters in this
/// order.
pub fn adapter_rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    let kind = if is_software(info) { kind.max(3) } else { kind };
    let backend = match info.backend {
        wgpu::Backend::Vulkan => 0,
        wgpu::Backend::Metal | wgpu::Backend::Dx12 => 1,
        wgpu::Backend::Gl => 2,
        _ => 3,
    };
    (kind, backend)
}

/// One line about an adapter: name, backend, type and driver.
pub(crate) fn describe(info: &wgpu::AdapterInfo) -> String {
    format!(
        "{} ({:?}, {:?}, driver {} {})",
        info.name, info.backend, info.device_type, info.driver, info.driver_info
    )
}

/// A wgpu error met while doing `stage`, as a [`GpuError::Device`] with wgpu's description.
pub(crate) fn device_error(stage: &'static str, e: wgpu::Error) -> GpuError {
    // `Display` says only "Validation Error"; the description has the details.
    let message = match e {
        wgpu::Error::Validation { description, .. } => description,
        wgpu::Error::Internal { description, .. } => description,
        wgpu::Error::OutOfMemory { .. } => {
            "out of GPU memory; render a smaller image or a smaller mesh".to_owned()
        }
    };
    GpuError::Device { stage, message }
}

/// Creates the instance for `options.backend`, and opens a device on the first adapter in
/// [`adapter_rank`] order that gives one.
///
/// # Errors
/// [`GpuError::NoAdapter`] when no adapter exists or none opens a device.
pub(crate) fn open(
    options: &GpuOptions,
) -> Result<(wgpu::Adapter, wgpu::Device, wgpu::Queue), GpuError> {
    let backends = backends(options.backend.unwrap_or_default());
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
    adapters.sort_by_key(|a| adapter_rank(&a.get_info()));
    let mut tried = Vec::new();
    for adapter in adapters {
        let info = adapter.get_info();
        let opened = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("inkshade"),
            required_features: wgpu::Features::empty(),
            required_limits: adapter.limits(),
            memory_hints: wgpu::MemoryHints::Performance,
            ..Default::default()
        }));
        match opened {
            Ok((device, queue)) => return Ok((adapter, device, queue)),
            Err(e) => tried.push(format!("{}: {e}", describe(&info))),
        }
    }
    Err(GpuError::NoAdapter {
        backends: format!("{backends:?}"),
        tried: if tried.is_empty() {
            "none found".to_owned()
        } else {
            tried.join("; ")
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(
        name: &str,
        device_type: wgpu::DeviceType,
        backend: wgpu::Backend,
    ) -> wgpu::AdapterInfo {
        wgpu::AdapterInfo {
            name: name.to_owned(),
            ..wgpu::AdapterInfo::new(device_type, backend)
        }
    }

    #[test]
    fn software_is_cpu_or_llvmpipe_and_ranks_after_gpus() {
        use wgpu::{Backend, DeviceType};
        let lavapipe = info(
            "llvmpipe (LLVM 15.0.6, 256 bits)",
            DeviceType::Cpu,
            Backend::Vulkan,
        );
        let gl = info(
            "llvmpipe (LLVM 15.0.6, 256 bits)",
            DeviceType::Other,
            Backend::Gl,
        );
        let gpu = info("Some GPU", DeviceType::DiscreteGpu, Backend::Vulkan);
        assert!(is_software(&lavapipe) && is_software(&gl) && !is_software(&gpu));
        assert_eq!(adapter_rank(&gl).0, 4);
        assert_eq!(adapter_rank(&lavapipe), (3, 0));
        assert_eq!(adapter_rank(&gpu), (0, 0));
    }
}
