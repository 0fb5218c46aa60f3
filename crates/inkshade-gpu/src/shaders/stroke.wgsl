// Stroke layer: screen-space stroke triangles from inkshade_core::stroke (two per segment, a
// quad around its capsule), drawn into a coverage layer with MAX blending so overlaps (joins,
// crossings) never darken, then composited over the shaded image by composite.wgsl.
//
// Visibility: the stroke's centre line is tested against the scene's depth buffer (not each
// fragment), so a silhouette stroke keeps its full width on both sides of the outline while a
// line behind the surface stays hidden. The test takes the farthest depth in a 3x3 pixel
// neighbourhood of the centre point, so a line exactly on an outline (where the depth jumps
// within a pixel) is not lost.
//
// The depth buffer is bound as an unfilterable float texture (which WebGPU allows for depth32float)
// rather than as a depth texture: naga turns depth textures into GLSL shadow samplers, which
// cannot be read texel by texel, so this keeps the stroke pass working on the GL backend too.
// For MSAA frames the renderer swaps `texture_2d<f32>` for `texture_multisampled_2d<f32>`;
// textureLoad's third argument is then the sample index (0) instead of the mip level (0).

struct StrokeFrame {
    // Viewport size in pixels.
    viewport: vec2<f32>,
    // Depth tolerance added to the scene depth before comparing (NDC depth units).
    depth_eps: f32,
    // 1.0 to test visibility against the depth buffer, 2.0 to draw only what fails the test
    // (hidden lines: exactly the complement of 1.0), 0.0 to draw every stroke.
    depth_test: f32,
};

@group(0) @binding(0) var<uniform> frame: StrokeFrame;
@group(0) @binding(1) var scene_depth: texture_2d<f32>;

struct VertexIn {
    @location(0) pos: vec2<f32>,
    @location(1) depth: f32,
    @location(2) dist: f32,
    @location(3) half_width: f32,
    @location(4) color: vec4<f32>,
    @location(5) center: vec2<f32>,
    @location(6) along: f32,
    @location(7) len: f32,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) dist: f32,
    @location(1) half_width: f32,
    // The same at every vertex of a stroke (colour) or of a segment (length): not interpolated.
    @location(2) @interpolate(flat) color: vec4<f32>,
    @location(3) center: vec2<f32>,
    @location(4) depth: f32,
    @location(5) along: f32,
    @location(6) @interpolate(flat) len: f32,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    let ndc = vec2<f32>(v.pos.x / frame.viewport.x * 2.0 - 1.0, 1.0 - v.pos.y / frame.viewport.y * 2.0);
    out.clip = vec4<f32>(ndc, 0.0, 1.0);
    out.dist = v.dist;
    out.half_width = v.half_width;
    out.color = v.color;
    out.center = v.center;
    out.depth = v.depth;
    out.along = v.along;
    out.len = v.len;
    return out;
}

fn centre_visible(center: vec2<f32>, depth: f32) -> bool {
    let size = vec2<i32>(textureDimensions(scene_depth));
    let c = vec2<i32>(floor(center));
    var farthest = 0.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let p = clamp(c + vec2<i32>(dx, dy), vec2<i32>(0), size - vec2<i32>(1));
            farthest = max(farthest, textureLoad(scene_depth, p, 0).r);
        }
    }
    return depth <= farthest + frame.depth_eps;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    if frame.depth_test > 0.5 && centre_visible(in.center, in.depth) == (frame.depth_test > 1.5) {
        discard;
    }
    // Coverage from the distance to the segment (StrokeVertex::coverage): `dist` across it,
    // and past either end how far beyond; 50% exactly on the stroke's edge, a one-pixel ramp
    // across it. The quads' overlap at joins makes them round.
    let over = max(0.0, max(-in.along, in.along - in.len));
    let coverage = clamp(in.half_width + 0.5 - length(vec2<f32>(in.dist, over)), 0.0, 1.0);
    let a = in.color.a * coverage;
    return vec4<f32>(in.color.rgb * a, a);
}
