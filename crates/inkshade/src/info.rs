//! `inkshade info MODEL`: what a model holds and what its topology looks like.

use anyhow::Result;
use clap::Args;
use inkshade_core::topology::{HoleCaps, PrepareOptions};
use serde::Serialize;

use crate::model::load_model;

/// Arguments of `inkshade info`.
#[derive(Args, Debug)]
pub struct InfoArgs {
    /// A model file (.obj, .ply, .stl, .gltf, .glb) or a built-in: sphere, torus, cube,
    /// cube-unwelded, knot, blob (add `:N` for the resolution, e.g. `sphere:128`).
    #[arg(value_name = "MODEL")]
    pub model: String,
    /// Print the same fields as JSON.
    #[arg(long)]
    pub json: bool,
    /// Weld tolerance for adjacency, relative to the bounding-box diagonal.
    #[arg(long, value_name = "REL", default_value_t = PrepareOptions::default().weld_tolerance)]
    pub weld_tolerance: f32,
}

#[derive(Serialize)]
struct Info {
    model: String,
    format: String,
    vertices: usize,
    triangles: usize,
    objects: usize,
    object_names: Vec<String>,
    materials: usize,
    textured_materials: usize,
    has_normals: bool,
    has_uvs: bool,
    has_colors: bool,
    bbox_min: [f64; 3],
    bbox_max: [f64; 3],
    welded_vertices: usize,
    edges: usize,
    components: usize,
    boundary_edges: usize,
    non_manifold_edges: usize,
    dropped_degenerate: usize,
    dropped_duplicate: usize,
    dropped_invalid: usize,
    unreferenced_vertices: usize,
    non_orientable_components: usize,
    split_vertices: usize,
    flipped_faces: usize,
    normals_generated: bool,
    render_vertices: usize,
    render_triangles: usize,
    /// Whether the renderer culls back faces: `always` (closed), `except behind holes` (open,
    /// with hole patches), or `never`.
    back_face_culling: String,
    /// Why an open mesh is never culled (empty otherwise).
    no_culling_because: String,
    holes: usize,
    /// The up axis `--up auto` picks (`y`, `z`, ...).
    up: String,
    /// Why.
    up_because: String,
    /// Whether `--creases auto` draws creases, and the measures it decides by.
    creases_auto: bool,
    sharp_edge_share: f32,
    flat_edge_share: f32,
    warnings: Vec<String>,
    load_ms: f64,
    topology_ms: f64,
    /// Time of the per-vertex curvature estimate (Rusinkiewicz 2004).
    curvature_ms: f64,
    /// Smallest principal curvature over the valid vertices, in 1 / file unit (null if none).
    curvature_min: Option<f64>,
    /// Largest principal curvature over the valid vertices, in 1 / file unit (null if none).
    curvature_max: Option<f64>,
}

/// Runs `inkshade info`.
pub fn run(args: &InfoArgs) -> Result<()> {
    if !(args.weld_tolerance.is_finite() && (0.0..0.1).contains(&args.weld_tolerance)) {
        anyhow::bail!(
            "--weld-tolerance {} must be a number in [0, 0.1) (a fraction of the bounding-box \
             diagonal; the default is {})",
            args.weld_tolerance,
            PrepareOptions::default().weld_tolerance
        );
    }
    let opts = {
        let mut o = PrepareOptions::default();
        o.weld_tolerance = args.weld_tolerance;
        o
    };
    let m = load_model(&args.model, None, &opts)?;
    let mesh = &m.prepared.mesh;
    let r = &m.prepared.report;
    let bounds = mesh.bounds();
    let caps = &m.caps;
    let t = std::time::Instant::now();
    let curvature = inkshade_core::curvature::Curvature::compute(mesh, &m.prepared.topology);
    let curvature_ms = t.elapsed().as_secs_f64() * 1e3;
    // Curvature scales as 1 / length: convert from render units to the file's.
    let unit = m
        .rescale
        .to_file(glam::Vec3::X)
        .distance(m.rescale.to_file(glam::Vec3::ZERO));
    let per_file_unit = |k: f32| {
        if unit > 0.0 && unit.is_finite() {
            f64::from(k) / unit
        } else {
            f64::from(k)
        }
    };
    let range = curvature.range();
    let info = Info {
        model: m.spec.clone(),
        format: m.format.clone(),
        vertices: m.file_vertices,
        triangles: m.file_triangles,
        objects: mesh.objects.len(),
        object_names: mesh
            .objects
            .iter()
            .map(|n| inkshade_core::io::display_name(n).into_owned())
            .collect(),
        materials: mesh.materials.len(),
        textured_materials: mesh
            .materials
            .iter()
            .filter(|m| m.texture.is_some())
            .count(),
        has_normals: mesh.normals.is_some() && !r.normals_generated,
        has_uvs: mesh.uvs.is_some(),
        has_colors: mesh.colors.is_some(),
        // In the file's units, also for a model rendered rescaled.
        bbox_min: bounds.map_or([0.0; 3], |b| m.rescale.to_file(b.min).to_array()),
        bbox_max: bounds.map_or([0.0; 3], |b| m.rescale.to_file(b.max).to_array()),
        welded_vertices: r.welded_vertices,
        edges: r.edges,
        components: r.components,
        boundary_edges: r.boundary_edges,
        non_manifold_edges: r.non_manifold_edges,
        dropped_degenerate: r.dropped_degenerate,
        dropped_duplicate: r.dropped_duplicate,
        dropped_invalid: r.dropped_invalid,
        unreferenced_vertices: r.unreferenced_vertices,
        non_orientable_components: r.non_orientable_components,
        split_vertices: r.split_vertices,
        flipped_faces: r.flipped_faces,
        normals_generated: r.normals_generated,
        render_vertices: mesh.vertex_count(),
        render_triangles: mesh.triangle_count(),
        back_face_culling: match &caps {
            None => "always",
            Some(Ok(_)) => "except behind holes",
            Some(Err(_)) => "never",
        }
        .to_owned(),
        no_culling_because: match &caps {
            Some(Err(why)) => why.to_string(),
            _ => String::new(),
        },
        holes: caps
            .as_ref()
            .and_then(|c| c.as_ref().ok())
            .map_or(0, HoleCaps::hole_count),
        up: m.auto_up.axis.name().to_owned(),
        up_because: m.auto_up.reason.clone(),
        creases_auto: m.shape.cad_like,
        sharp_edge_share: m.shape.sharp_share,
        flat_edge_share: m.shape.flat_share,
        warnings: m.warnings.clone(),
        load_ms: m.load_time.as_secs_f64() * 1e3,
        topology_ms: m.topology_time.as_secs_f64() * 1e3,
        curvature_ms,
        curvature_min: range.map(|(lo, _)| per_file_unit(lo)),
        curvature_max: range.map(|(_, hi)| per_file_unit(hi)),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    for w in &info.warnings {
        eprintln!("warning: {}: {w}", info.model);
    }
    let yes_no = |b: bool| if b { "yes" } else { "no" };
    let [x0, y0, z0] = info.bbox_min;
    let [x1, y1, z1] = info.bbox_max;
    println!("model:              {}", info.model);
    println!("format:             {}", info.format);
    println!("vertices:           {}", info.vertices);
    println!("triangles:          {}", info.triangles);
    println!("objects:            {}", info.objects);
    println!(
        "materials:          {} ({} textured)",
        info.materials, info.textured_materials
    );
    println!(
        "attributes:         normals {}, uvs {}, colours {}",
        yes_no(info.has_normals),
        yes_no(info.has_uvs),
        yes_no(info.has_colors)
    );
    let c = coordinate_format(info.bbox_min.iter().chain(&info.bbox_max).copied());
    println!(
        "bounding box:       [{}, {}, {}] .. [{}, {}, {}]",
        c(x0),
        c(y0),
        c(z0),
        c(x1),
        c(y1),
        c(z1)
    );
    println!("up axis (auto):     {} ({})", info.up, info.up_because);
    println!("creases (auto):     {}", m.shape.describe());
    println!("welded vertices:    {}", info.welded_vertices);
    println!("edges:              {}", info.edges);
    println!("components:         {}", info.components);
    println!("boundary edges:     {}", info.boundary_edges);
    println!("non-manifold edges: {}", info.non_manifold_edges);
    println!("dropped degenerate: {}", info.dropped_degenerate);
    if info.dropped_duplicate > 0 {
        println!("dropped duplicates: {}", info.dropped_duplicate);
    }
    if info.dropped_invalid > 0 {
        println!("dropped invalid:    {}", info.dropped_invalid);
    }
    println!("flipped faces:      {}", info.flipped_faces);
    if info.non_orientable_components > 0 {
        println!(
            "non-orientable:     {} components",
            info.non_orientable_components
        );
    }
    if info.unreferenced_vertices > 0 {
        println!("unreferenced verts: {}", info.unreferenced_vertices);
    }
    println!(
        "normals:            {}",
        if info.normals_generated {
            "generated (angle-weighted, crease-split)"
        } else if info.has_normals {
            "from the file"
        } else {
            "none"
        }
    );
    println!(
        "back-face culling:  {}",
        match info.back_face_culling.as_str() {
            "always" => "always (closed and outward)".to_owned(),
            "never" => format!("never ({})", info.no_culling_because),
            _ => format!(
                "yes, with the back faces behind its {} holes drawn again where a hole faces \
                 the eye",
                info.holes
            ),
        }
    );
    println!("load time:          {:.1} ms", info.load_ms);
    println!("topology time:      {:.1} ms", info.topology_ms);
    match (info.curvature_min, info.curvature_max) {
        (Some(lo), Some(hi)) => println!(
            "curvature:          κ from {lo:.4e} to {hi:.4e} per unit, {:.1} ms",
            info.curvature_ms
        ),
        _ => println!(
            "curvature:          none (no vertex with a usable neighbourhood), {:.1} ms",
            info.curvature_ms
        ),
    }
    Ok(())
}

/// How to print coordinates like `values`: four decimals for ordinary sizes, scientific
/// notation for very large or very small models (where `0.0000` would hide the model).
fn coordinate_format(values: impl Iterator<Item = f64>) -> impl Fn(f64) -> String {
    let big = values.fold(0.0f64, |m, v| m.max(v.abs()));
    let scientific = big >= 1e9 || (big > 0.0 && big < 1e-3);
    move |v| {
        if scientific {
            format!("{v:.4e}")
        } else {
            format!("{v:.4}")
        }
    }
}
