// Toon illumination model of the paper (Eq. 1-5) and its Phong baseline, exactly as
// inkshade_core::illum::shade computes it on the CPU. All colour maths is linear; the target is
// sRGB, so the hardware encodes on write and clamps to [0, 1].
//
// Lighting is done in view space: +X right, +Y up, +Z toward the viewer.
//
// The model's switches (shading model, specular term, anti-aliasing, band count, rim, camera
// kind, texture) are pipeline-overridable constants, not uniforms: each combination compiles
// to its own pipeline with the unused paths removed. On a software rasterizer (lavapipe,
// llvmpipe) every branch on a uniform is paid for in every 4x4 pixel block, and the generic
// shader cost about 40% more per frame than the specialised one.

const MAX_BANDS: u32 = 8u;

// Toon (Eq. 3 + 5) when true, the Phong baseline (Eq. 1 + 4) when false.
override TOON: bool = true;
// 0: no highlight, 1: the paper's L.v, 2: Phong R.v, 3: Blinn n.H.
override SPECULAR_MODE: u32 = 2u;
// Analytic band-edge anti-aliasing (a smoothstep about one pixel wide).
override ANALYTIC_AA: bool = true;
// Number of tone-ramp bands in use (1..MAX_BANDS).
override BAND_COUNT: u32 = 1u;
// 0: no rim light, 1: everywhere, 2: on the lit side only.
override RIM_MODE: u32 = 0u;
// Orthographic camera: the view direction is +Z everywhere.
override ORTHO: bool = false;
// The material has a texture (false: the texture is not sampled at all).
override TEXTURED: bool = true;

struct Frame {
    view_proj: mat4x4<f32>,
    // World to view (rigid: its upper 3x3 rotates normals).
    view: mat4x4<f32>,
    // xyz: unit direction toward the light, view space.
    light: vec4<f32>,
    // a_l
    ambient_light: vec4<f32>,
    // d_l
    diffuse_light: vec4<f32>,
    // rgb: S_l * S_m; w: shininess n (Phong baseline only).
    specular: vec4<f32>,
    // rgb: a_m override; w: 1 when the override is used, 0 for the model's colour.
    ambient_mat: vec4<f32>,
    // rgb: d_m override; w as above.
    diffuse_mat: vec4<f32>,
    // rgb: rim colour; w: rim threshold on 1 - n.v.
    rim: vec4<f32>,
    // x: t_s.
    thresholds: vec4<f32>,
    // The override constants above, repeated for overlays and debugging; this shader reads
    // the constants. x: shading (0 Phong, 1 toon); y: SPECULAR_MODE; z: ANALYTIC_AA (0/1);
    // w: BAND_COUNT.
    mode: vec4<u32>,
    // x: ORTHO (0/1); y: RIM_MODE.
    mode2: vec4<u32>,
    // The tone ramp: rgb multiplier of d_l * d_m, w threshold on L.n (increasing).
    bands: array<vec4<f32>, 8>,
};

struct Material {
    // Linear base colour, multiplied with the texture and the vertex colour.
    color: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(1) @binding(0) var<uniform> material: Material;
@group(1) @binding(1) var base_texture: texture_2d<f32>;
@group(1) @binding(2) var base_sampler: sampler;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec4<f32>,
};

struct PixelVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal_view: vec3<f32>,
    @location(1) pos_view: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec4<f32>,
};

struct VertexVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) k0: vec3<f32>,
    @location(1) k1: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) color: vec4<f32>,
    // The same colour terms for the flipped normal, for back faces (open meshes).
    @location(4) k0_back: vec3<f32>,
    @location(5) k1_back: vec3<f32>,
};

// The three dot products the model needs: x = L.n, y = the specular dot, z = n.v.
fn dots(n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {
    let l = frame.light.xyz;
    var spec = 0.0;
    switch SPECULAR_MODE {
        case 1u: { spec = dot(l, v); }
        case 2u: { spec = dot(reflect(-l, n), v); }
        case 3u: { spec = dot(n, normalize(l + v)); }
        default: { spec = 0.0; }
    }
    return vec3<f32>(dot(l, n), spec, dot(n, v));
}

// Eq. 2 with the paper's flat ends (t >= 1 never, t <= -1 always). With `aa` and a positive
// width `w` (half a pixel's change of x) the step becomes a smoothstep over about one pixel.
fn step_at(x: f32, t: f32, aa: bool, w: f32) -> f32 {
    if t >= 1.0 {
        return 0.0;
    }
    if t <= -1.0 {
        return 1.0;
    }
    if aa && w > 0.0 {
        return smoothstep(t - w, t + w, x);
    }
    return select(0.0, 1.0, x >= t);
}

// Colour = k0 + k1 * base, where base is the model's colour (material x texture x vertex colour):
// the terms that use an override or no material at all go to k0, the rest to k1.
struct Light {
    k0: vec3<f32>,
    k1: vec3<f32>,
};

// `d` from `dots`, `w` the half-widths of their transitions (zero without analytic AA).
fn lighting(d: vec3<f32>, aa: bool, w: vec3<f32>) -> Light {
    let ln = d.x;
    let spec = d.y;
    var out: Light;
    out.k0 = vec3<f32>(0.0);
    out.k1 = vec3<f32>(0.0);

    // Ambient: a_l * a_m. The override flag w is 0 or 1, so this needs no branch.
    let ambient = frame.ambient_light.rgb;
    out.k0 += ambient * frame.ambient_mat.rgb * frame.ambient_mat.w;
    out.k1 += ambient * (1.0 - frame.ambient_mat.w);

    // Diffuse factor: max(L.n, 0) (Eq. 1) or the thresholded ramp (Eq. 3 / bands).
    var fd = vec3<f32>(0.0);
    var lit = 0.0;
    let toon = TOON;
    if toon {
        let count = min(BAND_COUNT, MAX_BANDS);
        for (var i = 0u; i < count; i++) {
            let band = frame.bands[i];
            let s = step_at(ln, band.w, aa, w.x);
            if i == 0u {
                lit = s;
            }
            if aa {
                fd = mix(fd, band.rgb, s);
            } else if s > 0.5 {
                fd = band.rgb;
            }
        }
    } else {
        fd = vec3<f32>(max(ln, 0.0));
    }
    let diffuse = fd * frame.diffuse_light.rgb;
    out.k0 += diffuse * frame.diffuse_mat.rgb * frame.diffuse_mat.w;
    out.k1 += diffuse * (1.0 - frame.diffuse_mat.w);

    // Highlight (Eq. 4 / Eq. 5): not where L.n <= 0, except for the paper's L.v term.
    let spec_mode = SPECULAR_MODE;
    if spec_mode != 0u && (spec_mode == 1u || ln > 0.0) {
        if toon {
            out.k0 += step_at(spec, frame.thresholds.x, aa, w.y) * frame.specular.rgb;
        } else {
            out.k0 += pow(max(spec, 0.0), frame.specular.w) * frame.specular.rgb;
        }
    }

    // Rim light (toon only).
    if toon && RIM_MODE != 0u {
        var r = step_at(1.0 - d.z, frame.rim.w, aa, w.z);
        if RIM_MODE == 2u {
            r *= lit;
        }
        out.k0 += r * frame.rim.rgb;
    }
    return out;
}

// Branch-free helpers: the fragment shader calls them before fwidth, which needs uniform
// control flow.
fn view_dir(pos_view: vec3<f32>) -> vec3<f32> {
    let len = length(pos_view);
    let toward_eye = -pos_view / max(len, 1e-30);
    return select(toward_eye, vec3<f32>(0.0, 0.0, 1.0), ORTHO || len <= 0.0);
}

fn normal_to_view(n: vec3<f32>) -> vec3<f32> {
    let m = mat3x3<f32>(frame.view[0].xyz, frame.view[1].xyz, frame.view[2].xyz);
    return m * n;
}

fn safe_normalize(n: vec3<f32>) -> vec3<f32> {
    let len = length(n);
    return select(vec3<f32>(0.0, 0.0, 1.0), n / max(len, 1e-30), len > 0.0);
}

@vertex
fn vs_pixel(in: VertexIn) -> PixelVaryings {
    var out: PixelVaryings;
    out.clip = frame.view_proj * vec4<f32>(in.position, 1.0);
    out.normal_view = normal_to_view(in.normal);
    out.pos_view = (frame.view * vec4<f32>(in.position, 1.0)).xyz;
    out.uv = in.uv;
    out.color = in.color;
    return out;
}

// The per-pixel model at one fragment: `base` is the model's colour there. Called from the
// fragment entry points in uniform control flow (it takes derivatives).
fn shade_pixel(normal_view: vec3<f32>, pos_view: vec3<f32>, front: bool, base: vec3<f32>) -> vec4<f32> {
    var n = safe_normalize(normal_view);
    // Seen from behind (open meshes), light the side that faces the viewer.
    n = select(-n, n, front);
    let v = view_dir(pos_view);
    let d = dots(n, v);
    let aa = ANALYTIC_AA;
    // Half the change per pixel: the smoothstep then spans about one pixel.
    var w = vec3<f32>(0.0);
    if aa {
        w = 0.5 * fwidth(d);
    }
    let lt = lighting(d, aa, w);
    return vec4<f32>(lt.k0 + lt.k1 * base, 1.0);
}

@fragment
fn fs_pixel(in: PixelVaryings, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Texture sampling and derivatives first, in uniform control flow (the constants are
    // uniform).
    var tex = vec4<f32>(1.0);
    if TEXTURED {
        tex = textureSample(base_texture, base_sampler, in.uv);
    }
    let base = material.color.rgb * tex.rgb * in.color.rgb;
    return shade_pixel(in.normal_view, in.pos_view, front, base);
}

// The same model for draws without a texture or vertex colours: only the normal and the
// position are interpolated. A software rasterizer sets up and interpolates every varying of
// every triangle, so six floats instead of twelve make small-triangle meshes markedly cheaper.
struct PlainVaryings {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal_view: vec3<f32>,
    @location(1) pos_view: vec3<f32>,
};

@vertex
fn vs_pixel_plain(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>) -> PlainVaryings {
    var out: PlainVaryings;
    out.clip = frame.view_proj * vec4<f32>(position, 1.0);
    out.normal_view = normal_to_view(normal);
    out.pos_view = (frame.view * vec4<f32>(position, 1.0)).xyz;
    return out;
}

@fragment
fn fs_pixel_plain(in: PlainVaryings, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return shade_pixel(in.normal_view, in.pos_view, front, material.color.rgb);
}

@vertex
fn vs_vertex(in: VertexIn) -> VertexVaryings {
    var out: VertexVaryings;
    out.clip = frame.view_proj * vec4<f32>(in.position, 1.0);
    let n = safe_normalize(normal_to_view(in.normal));
    let pos_view = (frame.view * vec4<f32>(in.position, 1.0)).xyz;
    let v = view_dir(pos_view);
    // The paper's per-vertex colour C_i with hard thresholds, interpolated by the rasterizer.
    // A vertex does not know which way its triangle faces, so it also lights the flipped
    // normal, and the fragment shader picks by facing (as fs_pixel flips the normal).
    let lt = lighting(dots(n, v), false, vec3<f32>(0.0));
    out.k0 = lt.k0;
    out.k1 = lt.k1;
    let back = lighting(dots(-n, v), false, vec3<f32>(0.0));
    out.k0_back = back.k0;
    out.k1_back = back.k1;
    out.uv = in.uv;
    out.color = in.color;
    return out;
}

@fragment
fn fs_vertex(in: VertexVaryings, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var tex = vec4<f32>(1.0);
    if TEXTURED {
        tex = textureSample(base_texture, base_sampler, in.uv);
    }
    let base = material.color.rgb * tex.rgb * in.color.rgb;
    let k0 = select(in.k0_back, in.k0, front);
    let k1 = select(in.k1_back, in.k1, front);
    return vec4<f32>(k0 + k1 * base, 1.0);
}
