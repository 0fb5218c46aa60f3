//! The renderer's error type.

/// Everything that can go wrong in the renderer. Messages say what was wrong; how to install a
/// driver is for the application to say.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No usable wgpu adapter (no GPU driver and no software rasterizer).
    #[error("no usable GPU adapter for backends {backends} ({tried})")]
    NoAdapter {
        /// The backends that were searched, e.g. `"VULKAN | GL"`.
        backends: String,
        /// What was found and why it was not used.
        tried: String,
    },
    /// An `INKSHADE_RASTER_TUNING` value other than `software` or `hardware`.
    #[error("invalid raster tuning: {0}")]
    InvalidTuning(String),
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
    fn no_adapter_names_the_backends_and_what_was_tried() {
        let e = GpuError::NoAdapter {
            backends: "VULKAN".to_owned(),
            tried: "none found".to_owned(),
        };
        let msg = e.to_string();
        assert!(
            msg.contains("VULKAN") && msg.contains("none found"),
            "{msg}"
        );
        assert!(
            !msg.contains("apt-get") && !msg.contains("--backend"),
            "{msg}"
        );
    }
}
