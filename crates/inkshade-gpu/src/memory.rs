//! How much memory a frame needs, and how much the process may use: the check that turns an
//! image too large for the machine (`--size 16384x16384` with little memory) into an error that
//! gives the limit, instead of an abort inside an allocation.
//!
//! The estimate counts, per pixel, what the renderer allocates at its largest setting (4x MSAA
//! with a stroke layer): the resolved colour (4 bytes), the multisampled colour and depth
//! (16 + 16), the stroke layer (`Rgba16Float`, 8), the readback buffer (4) and the image it is
//! copied into (4), plus as much again for the encoder and the caller's copies. On a software
//! rasterizer all of it is host memory; on a hardware GPU only the readback, the image and the
//! copies are, and the GPU's own memory is checked by wgpu (an out-of-memory error scope).
//!
//! The memory available is the smaller of the system's available memory (`MemAvailable` in
//! `/proc/meminfo`) and the address space left under the process's `RLIMIT_AS`
//! (`/proc/self/limits` less `VmSize` in `/proc/self/status`). Where neither can be read the
//! check is skipped, and allocations still fail with an error rather than an abort: the
//! readback's image is reserved fallibly.

/// Host bytes per pixel of a frame on a software rasterizer.
const SOFTWARE_BYTES_PER_PIXEL: u64 = 4 + 16 + 16 + 8 + 4 + 4 + 8;
/// Host bytes per pixel of a frame on a hardware GPU (readback, image, copies).
const HARDWARE_BYTES_PER_PIXEL: u64 = 4 + 4 + 8;

fn bytes_per_pixel(software: bool) -> u64 {
    if software {
        SOFTWARE_BYTES_PER_PIXEL
    } else {
        HARDWARE_BYTES_PER_PIXEL
    }
}

/// Host bytes a `width` x `height` frame needs (see the module docs).
pub(crate) fn frame_bytes(width: u32, height: u32, software: bool) -> u64 {
    u64::from(width) * u64::from(height) * bytes_per_pixel(software)
}

/// The most pixels whose frame fits in `available` bytes.
pub(crate) fn pixels_that_fit(available: u64, software: bool) -> u64 {
    available / bytes_per_pixel(software)
}

/// The side of the largest square frame that fits in `available` bytes.
pub(crate) fn square_side_that_fits(available: u64, software: bool) -> u32 {
    let px = pixels_that_fit(available, software);
    u32::try_from(px.isqrt()).unwrap_or(u32::MAX)
}

/// `bytes` as `1.5 GiB`, `300 MiB` or `12 KiB`.
pub(crate) fn human_bytes(bytes: u64) -> String {
    const KIB: f64 = 1024.0;
    let b = bytes as f64;
    if b >= KIB * KIB * KIB {
        format!("{:.1} GiB", b / (KIB * KIB * KIB))
    } else if b >= KIB * KIB {
        format!("{:.0} MiB", b / (KIB * KIB))
    } else {
        format!("{:.0} KiB", (b / KIB).ceil())
    }
}

/// The first number on the line of `text` that starts with `key`, times `unit`.
fn field(text: &str, key: &str, unit: u64) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with(key))?;
    let n: u64 = line[key.len()..].split_whitespace().next()?.parse().ok()?;
    n.checked_mul(unit)
}

/// Bytes this process may still allocate, or `None` where the system does not say.
pub(crate) fn available_bytes() -> Option<u64> {
    let read = |p: &str| std::fs::read_to_string(p).ok();
    let mem = read("/proc/meminfo").and_then(|t| field(&t, "MemAvailable:", 1024));
    let address_space = read("/proc/self/limits")
        .and_then(|t| field(&t, "Max address space", 1))
        .and_then(|limit| {
            let used = read("/proc/self/status").and_then(|t| field(&t, "VmSize:", 1024))?;
            Some(limit.saturating_sub(used))
        });
    match (mem, address_space) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_and_limits_agree() {
        assert_eq!(
            frame_bytes(1024, 1024, true),
            1024 * 1024 * SOFTWARE_BYTES_PER_PIXEL
        );
        let avail = frame_bytes(3000, 2000, true);
        assert_eq!(pixels_that_fit(avail, true), 6_000_000);
        let side = square_side_that_fits(avail, true);
        assert!(frame_bytes(side, side, true) <= avail);
        assert!(frame_bytes(side + 1, side + 1, true) > avail);
        assert_eq!(human_bytes(3 << 30), "3.0 GiB");
        assert_eq!(human_bytes(300 << 20), "300 MiB");
        assert_eq!(human_bytes(1), "1 KiB");
    }

    #[test]
    fn proc_fields_parse() {
        let limits = "Limit                     Soft Limit           Hard Limit           Units\n\
                      Max address space         2000000000           unlimited            bytes\n";
        assert_eq!(field(limits, "Max address space", 1), Some(2_000_000_000));
        let unlimited =
            "Max address space         unlimited            unlimited            bytes\n";
        assert_eq!(field(unlimited, "Max address space", 1), None);
        assert_eq!(
            field("MemAvailable:   1234 kB\n", "MemAvailable:", 1024),
            Some(1234 * 1024)
        );
        if cfg!(target_os = "linux") {
            assert!(available_bytes().is_some_and(|b| b > 0));
        }
    }
}
