// Draws the 3D view (a read-back frame in an Rgba8Unorm texture, sRGB-encoded bytes) into the
// window's egui pass, one texel per pixel.
//
// egui's own shader would do this too, but it branches on uniforms (dithering, software texture
// filtering) and a software rasterizer (lavapipe, llvmpipe) runs every side of such a branch
// for every 4x4 pixel block: on a 1280x720 window it cost about 40 ms a frame on 2 cores. This
// shader has no branches: one textureLoad per pixel.

// The surface's format is sRGB: the bytes are decoded to linear so that the hardware encodes
// them back unchanged. Otherwise they are written as they are.
override DECODE_SRGB: bool = false;

@group(0) @binding(0) var view_texture: texture_2d<f32>;

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    // 0..1 across the viewport (the view's rectangle), y down.
    @location(0) uv: vec2<f32>,
};

// One triangle that covers the viewport.
@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> Varyings {
    let xy = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: Varyings;
    out.clip = vec4<f32>(xy * 2.0 - 1.0, 0.0, 1.0);
    out.uv = vec2<f32>(xy.x, 1.0 - xy.y);
    return out;
}

fn linear_from_srgb(c: vec3<f32>) -> vec3<f32> {
    let low = c / 12.92;
    let high = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(high, low, c <= vec3<f32>(0.04045));
}

@fragment
fn fs_main(in: Varyings) -> @location(0) vec4<f32> {
    let size = vec2<i32>(textureDimensions(view_texture));
    let texel = clamp(vec2<i32>(in.uv * vec2<f32>(size)), vec2<i32>(0), size - vec2<i32>(1));
    let c = textureLoad(view_texture, texel, 0);
    let rgb = select(c.rgb, linear_from_srgb(c.rgb), DECODE_SRGB);
    return vec4<f32>(rgb, 1.0);
}
