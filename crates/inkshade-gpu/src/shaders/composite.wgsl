// Composites the stroke layer (premultiplied linear RGBA) over the shaded image with
// premultiplied "over" blending (the pipeline's blend state does the mixing).
//
// The composite draws quads over the 16x16-pixel tiles that stroke triangles touch, not a
// full-screen triangle, so only pixels near strokes are read and blended (a few percent of the
// image, where a full-screen pass costs as much as a whole shaded frame on a software
// rasterizer), and with far fewer triangles than the strokes themselves. The quads do not
// overlap, so each pixel is composited once; where the layer is empty, "over" leaves it as is.

// The stroke pass's uniform (only the viewport is used here).
struct StrokeFrame {
    viewport: vec2<f32>,
    depth_eps: f32,
    depth_test: f32,
};

@group(0) @binding(0) var layer: texture_2d<f32>;
@group(0) @binding(1) var<uniform> frame: StrokeFrame;

@vertex
fn vs_main(@location(0) pos: vec2<f32>) -> @builtin(position) vec4<f32> {
    // Pixel coordinates to NDC, as in stroke.wgsl.
    let ndc = vec2<f32>(pos.x / frame.viewport.x * 2.0 - 1.0, 1.0 - pos.y / frame.viewport.y * 2.0);
    return vec4<f32>(ndc, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    return textureLoad(layer, vec2<i32>(floor(pos.xy)), 0);
}

// Clears the layer where the previous frame's quads drew (no blending, see strokes.rs): the
// rest of the layer is still zero, so a full clear is not needed.
@fragment
fn fs_zero() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}
