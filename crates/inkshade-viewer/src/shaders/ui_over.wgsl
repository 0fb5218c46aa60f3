// Composites a cached layer of egui's output (premultiplied alpha, the window's own format,
// drawn into a transparent texture) over the window frame, one texel per pixel: the pipeline
// blends with premultiplied "over", which is how egui would have blended it directly.
//
// Branch-free and one textureLoad per pixel, for the reason given in view_blit.wgsl. The
// draw is scissored to the layer's bounding rectangle.

@group(0) @binding(0) var layer: texture_2d<f32>;

// One triangle that covers the viewport (the whole window).
@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(xy * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) pixel: vec4<f32>) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(layer));
    let texel = clamp(vec2<i32>(pixel.xy), vec2<i32>(0), size - vec2<i32>(1));
    return textureLoad(layer, texel, 0);
}
