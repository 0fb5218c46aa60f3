//! Render targets and readback: the formats, MSAA, the depth and multisampled targets of a
//! frame, and the copy of the colour image out to the CPU (padded rows, un-premultiplied).

use std::sync::mpsc;

use crate::error::GpuError;
use inkshade_core::color::{linear_to_srgb, srgb_to_linear};

/// Format of the colour target: sRGB, so the shaders' linear output is encoded on write.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// Format of the depth buffer (depth 0 near, 1 far; compare `Less`).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Samples per pixel when MSAA is on and the adapter supports it.
pub(crate) const MSAA_SAMPLES: u32 = 4;

/// A rendered image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes, rows from the top, sRGB-encoded RGBA8 with straight alpha.
    pub rgba8: Vec<u8>,
}

impl Image {
    /// The RGBA of pixel `(x, y)` (`x` right, `y` down), or `None` outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 4;
        let p = self.rgba8.get(i..i + 4)?;
        Some([p[0], p[1], p[2], p[3]])
    }
}

/// Whether colour target `format` and [`DEPTH_FORMAT`] allow [`MSAA_SAMPLES`] samples with a
/// resolve. `adapter`: its own format features; without it, those wgpu guarantees on a device
/// with `features`.
pub(crate) fn msaa_supported(
    adapter: Option<&wgpu::Adapter>,
    features: wgpu::Features,
    format: wgpu::TextureFormat,
) -> bool {
    let flags = |f: wgpu::TextureFormat| match adapter {
        Some(a) => a.get_texture_format_features(f).flags,
        None => f.guaranteed_format_features(features).flags,
    };
    flags(format).sample_count_supported(MSAA_SAMPLES)
        && flags(DEPTH_FORMAT).sample_count_supported(MSAA_SAMPLES)
        && flags(format).contains(wgpu::TextureFormatFeatureFlags::MULTISAMPLE_RESOLVE)
}

/// The depth and multisampled colour targets for one size, sample count and colour format,
/// reused across frames. The single-sample colour image they resolve into is the
/// [`Readback`]'s, or the caller's view.
pub(crate) struct Targets {
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    pub format: wgpu::TextureFormat,
    /// The multisampled colour target (`None` when single-sampled).
    pub msaa_view: Option<wgpu::TextureView>,
    pub depth_view: wgpu::TextureView,
}

/// A 2D texture of the given size.
fn texture(
    device: &wgpu::Device,
    (label, format, usage): (&str, wgpu::TextureFormat, wgpu::TextureUsages),
    (width, height, sample_count): (u32, u32, u32),
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

fn view(t: &wgpu::Texture) -> wgpu::TextureView {
    t.create_view(&wgpu::TextureViewDescriptor::default())
}

impl Targets {
    /// Whether these targets serve a frame of this size, sample count and format.
    pub fn fits(&self, width: u32, height: u32, samples: u32, format: wgpu::TextureFormat) -> bool {
        (self.width, self.height, self.samples, self.format) == (width, height, samples, format)
    }

    /// New targets. `gl`: the GL backend, where a multisampled depth target that is also
    /// bindable as a texture leaves the resolved image black (wgpu 30 on llvmpipe, Mesa 22.3),
    /// so it is not made sampleable there.
    pub fn new(
        device: &wgpu::Device,
        (width, height, samples): (u32, u32, u32),
        format: wgpu::TextureFormat,
        gl: bool,
    ) -> Self {
        let msaa_view = (samples > 1).then(|| {
            view(&texture(
                device,
                (
                    "inkshade colour msaa",
                    format,
                    wgpu::TextureUsages::RENDER_ATTACHMENT,
                ),
                (width, height, samples),
            ))
        });
        // Sampled by overlays (the stroke layer's visibility test), except where a sampleable
        // multisampled depth breaks rendering.
        let depth_usage = if samples > 1 && gl {
            wgpu::TextureUsages::RENDER_ATTACHMENT
        } else {
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING
        };
        let depth_view = view(&texture(
            device,
            ("inkshade depth", DEPTH_FORMAT, depth_usage),
            (width, height, samples),
        ));
        Targets {
            width,
            height,
            samples,
            format,
            msaa_view,
            depth_view,
        }
    }
}

/// The single-sample [`COLOR_FORMAT`] image of a frame that is read back, and the buffer it
/// is copied into, for one size.
pub(crate) struct Readback {
    pub width: u32,
    pub height: u32,
    /// The colour image (the MSAA resolve target).
    color: wgpu::Texture,
    pub color_view: wgpu::TextureView,
    buffer: wgpu::Buffer,
    padded_row: u32,
}

impl Readback {
    /// A colour image and readback buffer for `width` x `height`.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let color = texture(
            device,
            (
                "inkshade colour",
                COLOR_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            ),
            (width, height, 1),
        );
        let padded = padded_row(width);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("inkshade readback"),
            size: padded as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Readback {
            width,
            height,
            color_view: view(&color),
            color,
            buffer,
            padded_row: padded,
        }
    }

    /// Copies the colour image into the readback buffer (rows padded to wgpu's alignment).
    pub fn encode_copy_out(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.color,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Maps the buffer behind the submitted copy; the map's result arrives on the receiver
    /// once the device is polled.
    pub fn map(&self) -> mpsc::Receiver<Result<(), wgpu::BufferAsyncError>> {
        let (tx, rx) = mpsc::channel();
        self.buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            // The receiver lives until after the caller's poll; a failed send only means it
            // is gone, and then nobody needs the result.
            let _ = tx.send(r);
        });
        rx
    }

    /// The image in the buffer once its map (reported on `mapped`) has completed: rows
    /// un-padded, colour un-premultiplied (when `premultiplied`: a translucent background).
    /// The buffer is unmapped again.
    pub fn read(
        &self,
        mapped: mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
        premultiplied: bool,
    ) -> Result<Image, GpuError> {
        let (width, height) = (self.width, self.height);
        let map_err = |message: String| GpuError::Device {
            stage: "readback",
            message,
        };
        match mapped.try_recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(map_err(e.to_string())),
            Err(e) => return Err(map_err(format!("the map did not complete: {e}"))),
        }
        let row = width as usize * 4;
        let bytes = row * height as usize;
        let mut rgba8 = Vec::new();
        rgba8
            .try_reserve_exact(bytes)
            .map_err(|_| GpuError::InvalidSize {
                width,
                height,
                reason: format!(
                    "the image needs {} of memory for its pixels, which cannot be allocated; ask \
                     for a smaller --size",
                    crate::memory::human_bytes(bytes as u64)
                ),
            })?;
        {
            let data = self
                .buffer
                .get_mapped_range(..)
                .map_err(|e| map_err(e.to_string()))?;
            for chunk in data.chunks(self.padded_row as usize).take(height as usize) {
                rgba8.extend_from_slice(chunk.get(..row).unwrap_or(chunk));
            }
        }
        self.buffer.unmap();
        if premultiplied {
            unpremultiply(&mut rgba8);
        }
        Ok(Image {
            width,
            height,
            rgba8,
        })
    }
}

/// Bytes per row of the readback buffer: `width * 4` rounded up to wgpu's copy alignment.
pub(crate) fn padded_row(width: u32) -> u32 {
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    (width * 4).div_ceil(align) * align
}

/// The target holds premultiplied colour (the clear colour is premultiplied and MSAA resolves
/// average coverage); images are straight alpha. Only partly transparent pixels change.
fn unpremultiply(rgba8: &mut [u8]) {
    for px in rgba8.chunks_exact_mut(4) {
        let a = px[3];
        if a == 0 || a == 255 {
            continue;
        }
        let af = a as f32 / 255.0;
        for c in &mut px[..3] {
            let lin = srgb_to_linear(*c as f32 / 255.0) / af;
            *c = (linear_to_srgb(lin) * 255.0).round() as u8;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_padded_to_256_bytes() {
        assert_eq!(padded_row(1), 256);
        assert_eq!(padded_row(64), 256);
        assert_eq!(padded_row(65), 512);
        assert_eq!(padded_row(1024), 4096);
    }

    #[test]
    fn unpremultiply_restores_straight_colour() {
        // Linear 0.5 red at alpha 0.5, premultiplied: linear 0.25 -> sRGB 137.
        let mut px = vec![137, 0, 0, 128, 10, 20, 30, 255, 0, 0, 0, 0];
        unpremultiply(&mut px);
        let want =
            (linear_to_srgb(srgb_to_linear(137.0 / 255.0) / (128.0 / 255.0)) * 255.0).round() as u8;
        assert_eq!(px[0], want);
        assert!((px[0] as i32 - 188).abs() <= 2, "{}", px[0]);
        assert_eq!(&px[4..], &[10, 20, 30, 255, 0, 0, 0, 0]);
    }
}
