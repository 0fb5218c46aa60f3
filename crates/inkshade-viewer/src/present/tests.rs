//! Both ways to present against each other and against egui drawing everything itself, on
//! whatever adapter there is (the tests pass with a message where there is none).

use egui::epaint::Primitive;
use egui::{Color32, Pos2, Rect, vec2};
use inkshade_gpu::Image;

use super::cpu_compose::CpuCompositor;
use super::gpu_compose::GpuCompositor;
use super::rect::PixelRect;
use super::textures::read_layer;
use super::ui::{UiRenderer, clear_color};
use super::view_blit::ViewCallback;

fn screen(w: f32, h: f32) -> Rect {
    Rect::from_min_size(Pos2::ZERO, vec2(w, h))
}

/// A device on any adapter, or `None` (with a message) where there is none.
fn device() -> Option<(wgpu::Device, wgpu::Queue)> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
        backends: inkshade_gpu::backends(inkshade_gpu::BackendChoice::Auto),
        ..wgpu::InstanceDescriptor::new_without_display_handle()
    });
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        force_fallback_adapter: false,
        ..Default::default()
    }));
    let Ok(adapter) = adapter else {
        eprintln!("SKIPPED: no wgpu adapter (install mesa-vulkan-drivers for lavapipe)");
        return None;
    };
    pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).ok()
}

const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Bgra8Unorm;
const W: u32 = 320;
const H: u32 = 200;

/// One egui frame: a panel with a slider at `value`, the view's callback, and an overlay
/// of text on a translucent box.
fn ui_frame(
    ctx: &egui::Context,
    value: f32,
) -> (Vec<egui::ClippedPrimitive>, egui::TexturesDelta, f32) {
    let raw = egui::RawInput {
        screen_rect: Some(screen(W as f32, H as f32)),
        ..Default::default()
    };
    let mut v = value;
    let out = ctx.run_ui(raw, |ui| {
        egui::Panel::left("panel")
            .frame(egui::Frame::side_top_panel(ui.style()).fill(Color32::TRANSPARENT))
            .default_size(120.0)
            .show(ui, |ui| {
                ui.heading("panel");
                ui.add(egui::Slider::new(&mut v, 0.0..=1.0).text("t_h"));
                ui.label("some text");
            });
        egui::CentralPanel::no_frame().show(ui, |ui| {
            let rect = ui.available_rect_before_wrap();
            let painter = ui.painter_at(rect);
            painter.add(egui_wgpu::Callback::new_paint_callback(rect, ViewCallback));
            let pos = rect.min + vec2(6.0, 6.0);
            let galley = painter.layout_no_wrap(
                "25.0 fps".to_owned(),
                egui::FontId::monospace(12.0),
                Color32::WHITE,
            );
            painter.rect_filled(
                Rect::from_min_size(pos, galley.size()).expand(4.0),
                3.0,
                Color32::from_black_alpha(150),
            );
            painter.galley(pos, galley, Color32::WHITE);
        });
    });
    let ppp = out.pixels_per_point;
    (ctx.tessellate(out.shapes, ppp), out.textures_delta, ppp)
}

/// The view's size in pixels in `jobs`.
fn view_size(jobs: &[egui::ClippedPrimitive], ppp: f32) -> (u32, u32) {
    let cb = jobs
        .iter()
        .find_map(|j| match &j.primitive {
            Primitive::Callback(c) => Some(c.rect),
            Primitive::Mesh(_) => None,
        })
        .expect("the frame has the view's callback");
    let v = egui::PaintCallbackInfo {
        viewport: cb,
        clip_rect: cb,
        pixels_per_point: ppp,
        screen_size_px: [W, H],
    }
    .viewport_in_pixels();
    (v.width_px as u32, v.height_px as u32)
}

/// A view image with a pattern that shows any shift or swap of channels.
fn pattern(w: u32, h: u32, seed: u8) -> Image {
    let mut rgba8 = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        for x in 0..w {
            rgba8.extend_from_slice(&[
                (x as u8).wrapping_mul(3).wrapping_add(seed),
                (y as u8).wrapping_mul(5),
                seed.wrapping_sub(x as u8 ^ y as u8),
                255,
            ]);
        }
    }
    Image {
        width: w,
        height: h,
        rgba8,
    }
}

fn target(device: &wgpu::Device) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some("test frame"),
        size: wgpu::Extent3d {
            width: W,
            height: H,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_DST
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// The texture's bytes, row after row (through the software path's [`read_layer`]).
fn read(device: &wgpu::Device, queue: &wgpu::Queue, texture: &wgpu::Texture) -> Vec<u8> {
    read_layer(device, queue, texture)
        .expect("the frame reads back")
        .iter()
        .flat_map(|p| p.to_le_bytes())
        .collect()
}

/// Runs `f` with a copy of `textures` applied to `comp` (and whether any changed), then
/// frees what the delta frees, as one window frame does.
fn with_textures<C: AsMut<UiRenderer>, R>(
    comp: &mut C,
    textures: &egui::TexturesDelta,
    f: impl FnOnce(&mut C, bool) -> R,
) -> R {
    let mut t = textures.clone();
    let changed = comp.as_mut().update_textures(&mut t);
    let r = f(comp, changed);
    comp.as_mut().free_textures(&mut t);
    r
}

/// Draws `jobs` with `comp` into a fresh target and reads it back.
fn draw(
    comp: &mut GpuCompositor,
    jobs: &[egui::ClippedPrimitive],
    textures: &egui::TexturesDelta,
    ppp: f32,
) -> Vec<u8> {
    with_textures(comp, textures, |comp, changed| {
        let frame = target(comp.device());
        let fill = clear_color(Color32::from_gray(27), false);
        comp.draw(&frame, jobs, ppp, fill, changed);
        read(comp.device(), comp.queue(), &frame)
    })
}

/// The largest difference of any byte, and how many pixels differ at all.
fn compare(a: &[u8], b: &[u8]) -> (u8, usize) {
    let max = a
        .iter()
        .zip(b)
        .map(|(x, y)| x.abs_diff(*y))
        .max()
        .unwrap_or(0);
    let pixels = a.chunks(4).zip(b.chunks(4)).filter(|(p, q)| p != q).count();
    (max, pixels)
}

/// The software path's `0x00RRGGBB` pixels as the BGRA bytes [`read`] gives.
fn soft_bytes(pixels: &[u32]) -> Vec<u8> {
    pixels
        .iter()
        .flat_map(|p| {
            let [b, g, r, _] = p.to_le_bytes();
            [b, g, r, 255]
        })
        .collect()
}

/// One frame of the software path into `window`; `kept`: the buffer still holds the
/// last frame. Returns the rectangles to present.
fn soft_draw(
    comp: &mut CpuCompositor,
    jobs: &[egui::ClippedPrimitive],
    textures: &egui::TexturesDelta,
    ppp: f32,
    window: &mut [u32],
    kept: bool,
) -> Vec<PixelRect> {
    with_textures(comp, textures, |comp, changed| {
        let fill = clear_color(Color32::from_gray(27), false);
        comp.compose(jobs, ppp, fill, changed, [W, H], || Ok((window, kept)))
            .expect("the software path composes")
            .1
    })
}

#[test]
fn the_software_path_shows_what_the_fast_path_shows() {
    let Some((device, queue)) = device() else {
        return;
    };
    let mut fast = GpuCompositor::new(device.clone(), queue.clone(), FORMAT, true);
    let mut soft = CpuCompositor::new(device, queue);
    let ctx = egui::Context::default();
    let (_, mut atlas, _) = ui_frame(&ctx, 0.3);
    with_textures(&mut fast, &atlas, |_, _| ());
    with_textures(&mut soft, &atlas, |_, _| ());
    atlas.clear();
    let (jobs, mut textures, ppp) = ui_frame(&ctx, 0.3);
    let (vw, vh) = view_size(&jobs, ppp);
    let mut window = vec![0u32; (W * H) as usize];
    let whole = vec![PixelRect::of_size([W, H])];
    let same = |fast: &mut GpuCompositor,
                window: &[u32],
                jobs: &[egui::ClippedPrimitive],
                textures: &egui::TexturesDelta,
                what: &str| {
        let want = draw(fast, jobs, textures, ppp);
        let (max, pixels) = compare(&soft_bytes(window), &want);
        // The GPU's blender may round the overlay's blend one step differently.
        assert!(
            max <= 2,
            "{what}: bytes differ by up to {max} ({pixels} pixels)"
        );
    };

    fast.upload_view(pattern(vw, vh, 0));
    soft.upload_view(pattern(vw, vh, 0));
    let damage = soft_draw(&mut soft, &jobs, &textures, ppp, &mut window, false);
    assert_eq!(damage, whole, "the first frame is drawn whole");
    same(&mut fast, &window, &jobs, &textures, "first frame");
    textures.clear();

    // Nothing changed: nothing is composed, and it is all presented again.
    let none = egui::TexturesDelta::default();
    let first = window.clone();
    window[0] = 0x00ab_cdef;
    let damage = soft_draw(&mut soft, &jobs, &none, ppp, &mut window, true);
    assert_eq!((damage, window[0]), (whole.clone(), 0x00ab_cdef));
    window[0] = first[0];

    // A new view redraws the view's rectangle only (the overlay lies inside it).
    fast.upload_view(pattern(vw, vh, 90));
    soft.upload_view(pattern(vw, vh, 90));
    let damage = soft_draw(&mut soft, &jobs, &none, ppp, &mut window, true);
    let area: u32 = damage.iter().map(|r| r.width() * r.height()).sum();
    assert!(
        damage.iter().all(|r| r.x0() >= W - vw) && area <= vw * vh,
        "damage {damage:?} for a {vw}x{vh} view"
    );
    same(&mut fast, &window, &jobs, &none, "new view");

    // A buffer that lost its contents is drawn whole again.
    window.fill(0);
    let damage = soft_draw(&mut soft, &jobs, &none, ppp, &mut window, false);
    assert_eq!(damage, whole);
    same(&mut fast, &window, &jobs, &none, "lost buffer");

    // A changed panel redraws everything.
    let (jobs, mut textures, _) = ui_frame(&ctx, 0.9);
    let damage = soft_draw(&mut soft, &jobs, &textures, ppp, &mut window, true);
    assert_eq!(damage, whole);
    same(&mut fast, &window, &jobs, &textures, "moved slider");
    textures.clear();

    // A view of another size (a resize in flight) is scaled as the callback scales it.
    fast.upload_view(pattern(vw / 2, vh / 2, 7));
    soft.upload_view(pattern(vw / 2, vh / 2, 7));
    soft_draw(&mut soft, &jobs, &none, ppp, &mut window, true);
    same(&mut fast, &window, &jobs, &none, "small view");
}

#[test]
fn the_fast_path_shows_what_egui_would_draw() {
    let Some((device, queue)) = device() else {
        return;
    };
    let mut fast = GpuCompositor::new(device.clone(), queue.clone(), FORMAT, true);
    let mut full = GpuCompositor::new(device, queue, FORMAT, false);
    assert!(fast.fast() && !full.fast());
    let ctx = egui::Context::default();
    // The first frame lays the panel out and brings the font atlas; both take it.
    let (_, mut atlas, _) = ui_frame(&ctx, 0.3);
    for comp in [&mut fast, &mut full] {
        with_textures(comp, &atlas, |_, _| ());
    }
    // Both took copies; egui asserts (in debug builds) that no delta is dropped unapplied.
    atlas.clear();
    let (jobs, mut textures, ppp) = ui_frame(&ctx, 0.3);
    let (vw, vh) = view_size(&jobs, ppp);
    assert!(vw > 100 && vh == H, "view {vw}x{vh}");
    let check = |fast: &mut GpuCompositor,
                 full: &mut GpuCompositor,
                 jobs: &[egui::ClippedPrimitive],
                 textures: &egui::TexturesDelta,
                 what: &str| {
        let a = draw(fast, jobs, textures, ppp);
        let b = draw(full, jobs, textures, ppp);
        let (max, pixels) = compare(&a, &b);
        // Blending egui's overlay into a transparent layer first rounds differently.
        assert!(
            max <= 2,
            "{what}: bytes differ by up to {max} ({pixels} pixels)"
        );
        a
    };
    for comp in [&mut fast, &mut full] {
        comp.upload_view(pattern(vw, vh, 0));
    }
    let first = check(&mut fast, &mut full, &jobs, &textures, "first frame");
    textures.clear();
    // The cached layers are reused, and a new view shows through them.
    for comp in [&mut fast, &mut full] {
        comp.upload_view(pattern(vw, vh, 90));
    }
    let second = check(
        &mut fast,
        &mut full,
        &jobs,
        &egui::TexturesDelta::default(),
        "new view",
    );
    assert!(compare(&first, &second).1 > 1000, "the view did not change");
    // A changed panel refreshes the layer beneath the view.
    let (jobs, mut textures, _) = ui_frame(&ctx, 0.9);
    let third = check(&mut fast, &mut full, &jobs, &textures, "moved slider");
    textures.clear();
    assert!(compare(&second, &third).1 > 10, "the slider did not move");
    // A view of another size (a resize in flight) is drawn by the callback instead.
    for comp in [&mut fast, &mut full] {
        comp.upload_view(pattern(vw / 2, vh / 2, 7));
    }
    check(
        &mut fast,
        &mut full,
        &jobs,
        &egui::TexturesDelta::default(),
        "small view",
    );
}
