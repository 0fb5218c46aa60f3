//! The renderer's error type.

/// Everything that can go wrong in the renderer. Messages say what to do.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No usable wgpu adapter (no GPU driver and no software rasterizer).
    #[error(
        "no usable GPU adapter for backends {backends} ({tried}). Install a driver or a software \
         rasterizer: `apt-get install mesa-vulkan-drivers libvulkan1` (Vulkan, lavapipe) or \
         `apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri` (OpenGL through EGL, llvmpipe); \
         or pick another backend with --backend / WGPU_BACKEND"
    )]
    NoAdapter {
        /// The backends that were searched, e.g. `"VULKAN | GL"`.
        backends: String,
        /// What was found and why it was not used.
        tried: String,
    },
    /// Style or camera values the renderer refuses (see `ShadingParams::validate`).
    #[error("invalid shading parameters: {0}")]
    InvalidParams(#[from] inkshade_core::ParamError),
    /// An image size of zero or above the device's limit.
    #[error("invalid image size {width}x{height}: {reason}")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// A mesh that breaks the `Mesh` invariants or is too large for the device.
    #[error("cannot upload the mesh: {0}")]
    InvalidMesh(String),
    /// A material texture that cannot be uploaded.
    #[error("cannot upload texture {source_name}: {reason}")]
    InvalidTexture {
        /// Where the texture came from.
        source_name: String,
        /// What is wrong.
        reason: String,
    },
    /// wgpu reported an error (validation, out of memory, device lost) while working.
    #[error("GPU error during {stage}: {message}")]
    Device {
        /// What the renderer was doing.
        stage: &'static str,
        /// wgpu's description.
        message: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_adapter_says_what_to_install() {
        let e = GpuError::NoAdapter {
            backends: "VULKAN".to_owned(),
            tried: "none found".to_owned(),
        };
        let msg = e.to_string();
        for want in [
            "mesa-vulkan-drivers",
            "libvulkan1",
            "libegl1",
            "libgl1-mesa-dri",
            "VULKAN",
        ] {
            assert!(msg.contains(want), "{msg}");
        }
    }
}
