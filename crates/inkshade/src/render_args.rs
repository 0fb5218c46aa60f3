//! The flags shared by every command that renders: camera, shading, lines and output.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use glam::{Vec2, Vec3, Vec4};
use inkshade_core::camera::CameraParams;
use inkshade_core::framing::MAX_FIT_MARGIN;
use inkshade_core::illum::{AaMode, Band, Evaluate, LightSpace, Rim, ShadingModel, SpecularModel};
use inkshade_core::lines::LineKinds;
use inkshade_core::style::{LineDarkness, Style, WidthUnits};
use inkshade_core::up_axis::UpChoice;

use crate::args;
use crate::scene::View;

/// `--shading`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ShadingArg {
    /// The smooth Phong baseline (Eq. 1 + Eq. 4).
    Phong,
    /// The paper's toon model (Eq. 3 + Eq. 5).
    Toon,
    /// No shading: lines only, on the background.
    None,
}

/// `--specular`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SpecularArg {
    /// L·v, as the paper prints it. It does not depend on the normal, so the highlight covers
    /// all of the surface or none of it.
    Paper,
    /// R·v, the Phong reflection term (default): a highlight that moves with the surface.
    Phong,
    /// N·H, the Blinn half-vector term.
    Blinn,
}

/// `--evaluate`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EvaluateArg {
    /// Per pixel (default).
    Pixel,
    /// Per vertex with Gouraud interpolation: the paper's per-vertex C_i.
    Vertex,
}

/// `--aa`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AaArg {
    /// Hard thresholds, no MSAA: the paper's aliased look, exactly.
    None,
    /// Band edges smoothed over about one pixel (screen-space derivatives).
    Analytic,
    /// 4x multisampling.
    Msaa,
    /// Analytic band edges plus 4x MSAA (default).
    All,
}

/// `--light-space`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LightSpaceArg {
    /// The light turns with the camera: 0,0,1 is head-on, 1,0,0 lights from the image's right.
    View,
    /// The light is fixed to the model's world axes.
    World,
}

/// `--line-darkness`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DarknessArg {
    /// The toon band: thick in the shadow tone, thin in the lit tone.
    Band,
    /// Continuous: 1 - max(L·n, 0).
    Smooth,
}

/// `--creases`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CreasesArg {
    /// On CAD-like models (default).
    Auto,
    /// Always.
    On,
    /// Never (unless the style or --line-types asks for them).
    Off,
}

/// `--line-units`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UnitsArg {
    /// Pixels at an image height of 1024: a 2048-high image draws lines twice as wide, so
    /// every size looks the same (default).
    Reference,
    /// Absolute pixels at every image size.
    Px,
}

/// `--backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// A real GPU first, then lavapipe (Vulkan), then llvmpipe (GL); WGPU_BACKEND overrides.
    Auto,
    /// Vulkan only.
    Vulkan,
    /// OpenGL (EGL) only.
    Gl,
}

/// `--view`: a named direction, as yaw and pitch about the model's up axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ViewArg {
    /// From the model's front (yaw 0, pitch 0).
    Front,
    /// From behind (yaw 180).
    Back,
    /// From the model's left side (yaw -90).
    Left,
    /// From the model's right side (yaw 90).
    Right,
    /// Straight down (pitch 90).
    Top,
    /// Straight up (pitch -90).
    Bottom,
    /// The isometric direction: yaw 45, pitch 35.26 (each axis foreshortened alike).
    Iso,
    /// Front, right and above: yaw 45, pitch 26, as Blender's default camera (default).
    ThreeQuarter,
}

impl ViewArg {
    /// `(yaw, pitch)` in degrees.
    pub fn angles(self) -> (f32, f32) {
        match self {
            ViewArg::Front => (0.0, 0.0),
            ViewArg::Back => (180.0, 0.0),
            ViewArg::Left => (-90.0, 0.0),
            ViewArg::Right => (90.0, 0.0),
            ViewArg::Top => (0.0, 90.0),
            ViewArg::Bottom => (0.0, -90.0),
            // atan(1/sqrt(2)): the cube's diagonal points at the eye.
            ViewArg::Iso => (45.0, 35.264_39),
            ViewArg::ThreeQuarter => (45.0, 26.0),
        }
    }
}

/// The camera flags every command that renders shares (`render`, `compare`, `turntable`,
/// `view`, and batches), with the same defaults: a three-quarter view about the model's own
/// up axis, framed on its projected outline.
#[derive(Args, Debug, Clone)]
#[command(next_help_heading = "Camera")]
pub struct CameraArgs {
    /// The model's up axis: auto, y, z, -y, -z, x or -x. `auto` follows the file's convention:
    /// glTF is +Y up; STL (CAD, 3D printing) is +Z up; OBJ and PLY are +Y up unless the part
    /// lies on a flat base facing -Z (`inkshade info` prints the choice and why). Also the
    /// style key `up`. Yaw turns about this axis.
    #[arg(long, value_name = "AXIS", value_parser = UpChoice::parse, allow_hyphen_values = true)]
    pub up: Option<UpChoice>,
    /// A named view direction; --yaw and --pitch replace its angles.
    #[arg(long, value_enum, default_value_t = ViewArg::ThreeQuarter)]
    pub view: ViewArg,
    /// Orbit angle about the up axis, in degrees, from the front toward the model's right
    /// (default: from --view).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub yaw: Option<f32>,
    /// Elevation above the model, in degrees, -90 to 90 (default: from --view).
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub pitch: Option<f32>,
    /// Orthographic projection.
    #[arg(long)]
    pub ortho: bool,
    /// Camera distance from the point looked at, in model units (default: the distance that
    /// fits the model).
    #[arg(long, value_name = "UNITS")]
    pub distance: Option<f32>,
    /// Vertical field of view in degrees, perspective only [default: 35].
    #[arg(long, value_name = "DEG")]
    pub fov: Option<f32>,
    /// Free space around the model's projected outline, as a fraction of the image's smaller
    /// side, on each side (0 to 0.45) [default: 0.05].
    #[arg(long, value_name = "FRACTION")]
    pub margin: Option<f32>,
    /// The point to look at, X,Y,Z in the model's units (default: the model's centre).
    #[arg(long, value_name = "X,Y,Z", value_parser = args::vec3, allow_hyphen_values = true)]
    pub target: Option<Vec3>,
    /// What the camera fits into the picture: `outline`, the model's projected outline
    /// (the default of stills), or `spin`, its bounding cylinder about the up axis, which
    /// gives every yaw the same distance (the default of `turntable`).
    #[arg(long, value_enum, value_name = "HOW")]
    pub fit: Option<FitArg>,
    /// Shift the picture by X image widths to the right and Y image heights up, after
    /// framing (e.g. 0.1,0).
    #[arg(long, value_name = "X,Y", value_parser = args::pan, allow_hyphen_values = true)]
    pub pan: Option<Vec2>,
}

/// `--fit`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FitArg {
    /// The projected outline of the model's vertices.
    Outline,
    /// The bounding cylinder about the up axis (the same at every yaw).
    Spin,
}

/// `--margin`'s default: 5% of the smaller side on each side.
pub const DEFAULT_MARGIN: f32 = 0.05;

impl CameraArgs {
    /// The camera parameters these flags ask for. The up axis is left at `+Y`: it depends on
    /// the model (see [`CameraArgs::up_choice`]).
    ///
    /// # Errors
    /// A value out of range, naming the flag.
    pub fn params(&self) -> anyhow::Result<CameraParams> {
        let (yaw, pitch) = self.view.angles();
        let margin = self.margin.unwrap_or(DEFAULT_MARGIN);
        if !(margin.is_finite() && (0.0..=MAX_FIT_MARGIN).contains(&margin)) {
            anyhow::bail!(
                "--margin {margin}: give a fraction of the image's smaller side from 0 to \
                 {MAX_FIT_MARGIN}, e.g. 0.05"
            );
        }
        if let Some(p) = self.pitch
            && !(-90.0..=90.0).contains(&p)
        {
            anyhow::bail!("--pitch {p}: give an elevation in degrees from -90 to 90");
        }
        let params = {
            let mut o = CameraParams::default();
            o.yaw_deg = self.yaw.unwrap_or(yaw);
            o.pitch_deg = self.pitch.unwrap_or(pitch);
            o.distance = self.distance;
            o.fov_deg = self.fov.unwrap_or(o.fov_deg);
            o.ortho = self.ortho;
            o.margin = margin;
            o.target = self.target;
            o.pan = self.pan.unwrap_or(Vec2::ZERO);
            o
        };
        params
            .validate()
            .map_err(|e| anyhow::anyhow!("camera: {e}"))?;
        Ok(params)
    }

    /// Camera flags that change nothing here, each as a sentence for a warning.
    pub fn unused(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.ortho && self.fov.is_some() {
            out.push(
                "--fov has no effect with --ortho (an orthographic view has no field of view)"
                    .into(),
            );
        }
        if self.ortho && self.distance.is_some() {
            out.push(
                "--distance has no effect on an orthographic picture's size; the model is \
                 framed by --margin"
                    .into(),
            );
        }
        if self.margin.is_some() && self.target.is_some() && self.distance.is_some() && !self.ortho
        {
            out.push("--margin has no effect with both --target and --distance".into());
        }
        out
    }

    /// `--up`, or the style's `up` key when the flag is absent.
    pub fn up_choice(&self, style: &Style) -> UpChoice {
        self.up.unwrap_or(style.up)
    }
}

/// Camera, shading, line and output flags. Flags win over `--style`.
#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// A style: a preset name (default, paper, ...) or a TOML file. Flags override it.
    #[arg(long, value_name = "PRESET|FILE.toml", help_heading = "Style")]
    pub style: Option<String>,

    /// Output size in pixels: `WxH`, or one number for a square.
    #[arg(long, value_name = "WxH", default_value = "1024x1024", value_parser = args::size, help_heading = "Output")]
    pub size: (u32, u32),
    /// Background colour: `R,G,B[,A]` (linear, 0-1), #RRGGBB, or `transparent`.
    #[arg(long, value_name = "COLOUR", default_value = "1,1,1", value_parser = args::background, help_heading = "Output")]
    pub background: Vec4,
    /// Which wgpu backend to use.
    #[arg(long, value_enum, default_value_t = BackendArg::Auto, help_heading = "Output")]
    pub backend: BackendArg,

    #[command(flatten)]
    pub camera: CameraArgs,

    /// Shading model.
    #[arg(long, value_enum, help_heading = "Shading")]
    pub shading: Option<ShadingArg>,
    /// L, the direction toward the light, as X,Y,Z (see --light-space).
    #[arg(long, value_name = "X,Y,Z", value_parser = args::direction, allow_hyphen_values = true, help_heading = "Shading")]
    pub light: Option<Vec3>,
    /// The space --light is given in.
    #[arg(long, value_enum, help_heading = "Shading")]
    pub light_space: Option<LightSpaceArg>,
    /// t_h, the diffuse threshold of Eq. 3, in [-1, 1]. -1 or 1 give one flat colour.
    #[arg(long, value_name = "T_H", value_parser = |s: &str| args::threshold(s, true), allow_hyphen_values = true, help_heading = "Shading")]
    pub diffuse_threshold: Option<f32>,
    /// t_s, the highlight threshold of Eq. 5, in [-1, 1).
    #[arg(long, value_name = "T_S", value_parser = |s: &str| args::threshold(s, false), allow_hyphen_values = true, help_heading = "Shading")]
    pub specular_threshold: Option<f32>,
    /// Turn the highlight off.
    #[arg(long, help_heading = "Shading")]
    pub no_specular: bool,
    /// The highlight's dot product. The paper prints L·v, which ignores the surface normal (the
    /// highlight would cover all of the model or none of it); the default is Phong's R·v.
    #[arg(long, value_enum, help_heading = "Shading")]
    pub specular: Option<SpecularArg>,
    /// Smooth the shading normals over RADIUS (a fraction of the bounding-box diagonal),
    /// after Rusinkiewicz et al. 2006: bumpy scans then show a few coherent highlights and
    /// bands instead of flecks. 0 shades with the model's own normals (the paper's Eq. 3 and 5
    /// exactly). Lines are unaffected. 0.02 suits bumpy scans; it costs time on dense
    /// meshes. [default: 0]
    #[arg(long, value_name = "RADIUS", help_heading = "Shading")]
    pub smooth_shading: Option<f32>,
    /// Drop highlight flecks smaller than a disc of PX pixels across (toon shading; 0 keeps
    /// every highlight). Costs a second render pass for the highlight mask; 6 suits bumpy
    /// scans. [default: 0]
    #[arg(long, value_name = "PX", help_heading = "Shading")]
    pub min_highlight: Option<f32>,
    /// Phong shininess n (> 0); shapes the Phong baseline's highlight.
    #[arg(long, value_name = "N", help_heading = "Shading")]
    pub shininess: Option<f32>,
    /// Where the model is evaluated.
    #[arg(long, value_enum, help_heading = "Shading")]
    pub evaluate: Option<EvaluateArg>,
    /// Anti-aliasing of band edges (the paper's stated limitation) and of outlines.
    ///
    /// Without a GPU (lavapipe, llvmpipe) 4x MSAA makes a frame 2-3x slower; `analytic` keeps
    /// the band edges smooth at almost the cost of `none`.
    #[arg(long, value_enum, help_heading = "Shading")]
    pub aa: Option<AaArg>,
    /// An N-tone ramp instead of two tones: increasing L·n thresholds, e.g. -0.2,0.3,0.8; the
    /// tones brighten evenly from shadow to fully lit.
    #[arg(
        long,
        value_name = "T1,T2,...",
        allow_hyphen_values = true,
        help_heading = "Shading"
    )]
    pub bands: Option<String>,
    /// Add a rim light where 1 - n·v >= THRESHOLD (default 0.6).
    #[arg(long, value_name = "THRESHOLD", num_args = 0..=1, default_missing_value = "0.6", help_heading = "Shading")]
    pub rim: Option<f32>,
    /// a_l, ambient light colour (R,G,B linear or #RRGGBB).
    #[arg(long, value_name = "COLOUR", value_parser = args::color, help_heading = "Colours")]
    pub ambient_light: Option<Vec4>,
    /// d_l, diffuse light colour.
    #[arg(long, value_name = "COLOUR", value_parser = args::color, help_heading = "Colours")]
    pub diffuse_light: Option<Vec4>,
    /// S_l, specular light colour.
    #[arg(long, value_name = "COLOUR", value_parser = args::color, help_heading = "Colours")]
    pub specular_light: Option<Vec4>,
    /// a_m, ambient material colour (default: the model's colour and texture).
    #[arg(long, value_name = "COLOUR", value_parser = args::color, help_heading = "Colours")]
    pub ambient_material: Option<Vec4>,
    /// d_m, diffuse material colour (default: the model's colour and texture).
    #[arg(long, value_name = "COLOUR", value_parser = args::color, help_heading = "Colours")]
    pub diffuse_material: Option<Vec4>,
    /// S_m, specular material colour.
    #[arg(long, value_name = "COLOUR", value_parser = args::color, help_heading = "Colours")]
    pub specular_material: Option<Vec4>,
    /// A texture image (PNG or JPEG) for every material, e.g. for an OBJ without an .mtl file.
    #[arg(long, value_name = "IMAGE", help_heading = "Colours")]
    pub texture: Option<PathBuf>,

    /// Draw no lines: shading only. Lines (silhouettes and boundaries, and creases on
    /// CAD-like models, see --creases) are drawn by default, as the paper's result is toon
    /// shading with stylized lines.
    #[arg(long, help_heading = "Lines", conflicts_with = "lines")]
    pub no_lines: bool,
    /// Draw lines even where the style file turns them off (`lines.enabled = false`).
    #[arg(long, help_heading = "Lines")]
    pub lines: bool,
    /// Line types, comma-separated. Mesh edges: silhouette, boundary, crease, material (`all`:
    /// these four). Curves across faces: contour (smooth silhouettes), suggestive (suggestive
    /// contours), ridge, valley, intersection.
    #[arg(long, value_name = "TYPES", help_heading = "Lines")]
    pub line_types: Option<String>,
    /// Threshold of suggestive contours: `Dw kr` times the squared model diagonal must exceed
    /// it (default 1; higher keeps fewer, stronger ones).
    #[arg(long, value_name = "T", help_heading = "Lines")]
    pub suggestive_threshold: Option<f32>,
    /// Threshold of ridges and valleys: principal curvature times the model diagonal must
    /// exceed it (default 10, features of radius under a tenth of the model).
    #[arg(long, value_name = "T", help_heading = "Lines")]
    pub ridge_threshold: Option<f32>,
    /// Creases (edges sharper than --crease-angle): `auto` draws them on CAD-like models only,
    /// those with at least 2% of their edges sharper than 60° and 20% between coplanar
    /// triangles (flat faces split in few triangles), or 10% sharp edges (a box); `on` always;
    /// `off` never. --line-types overrides `auto`. `inkshade info` prints the measures.
    #[arg(long, value_enum, value_name = "WHEN", help_heading = "Lines")]
    pub creases: Option<CreasesArg>,
    /// Dihedral angle in degrees above which an edge is a crease.
    #[arg(long, value_name = "DEG", help_heading = "Lines")]
    pub crease_angle: Option<f32>,
    /// Line width: MIN (lit) and MAX (darkest), e.g. 1.5,4. In pixels at an image height of
    /// 1024 (scaled with the image height) unless --line-units px.
    #[arg(long, value_name = "MIN[,MAX]", value_parser = args::widths, help_heading = "Lines")]
    pub line_width: Option<(f32, Option<f32>)>,
    /// Line colour (`R,G,B[,A]` linear, or `#RRGGBB[AA]`).
    #[arg(long, value_name = "COLOUR", value_parser = args::color, help_heading = "Lines")]
    pub line_color: Option<Vec4>,
    /// Constant line width (no thickening toward dark regions).
    #[arg(long, help_heading = "Lines")]
    pub no_line_style: bool,
    /// Taper open stroke ends over this many pixels (reference pixels, as --line-width).
    #[arg(long, value_name = "PX", help_heading = "Lines")]
    pub taper: Option<f32>,
    /// What stroke width follows.
    #[arg(long, value_enum, help_heading = "Lines")]
    pub line_darkness: Option<DarknessArg>,
    /// Drop strokes shorter than this many pixels on screen (0 keeps all). Cures the flicker of
    /// tiny silhouette loops in animations; see `inkshade turntable --stability`.
    #[arg(long, value_name = "PX", help_heading = "Lines")]
    pub min_stroke_length: Option<f32>,
    /// Hysteresis on the facing test, in degrees (0-45, default 0 = off). In animations
    /// (turntable, viewer), faces seen within this angle of edge-on keep the previous frame's
    /// facing, so silhouettes on near-grazing faces stop flickering; 2-5 is a good start. A
    /// single image is unaffected.
    #[arg(long, value_name = "DEG", help_heading = "Lines")]
    pub facing_hysteresis: Option<f32>,
    /// What line widths, tapers, dashes and --min-stroke-length are measured in: `reference`
    /// pixels at an image height of 1024, scaled with the image (a 3072-high image draws 3x
    /// wider lines, so it looks the same), or absolute `px`. Default: the style's `units`
    /// (reference).
    #[arg(long, value_enum, value_name = "UNITS", help_heading = "Lines")]
    pub line_units: Option<UnitsArg>,
}

impl RenderArgs {
    /// The style from `--style` (or the defaults) with every given flag applied on top.
    ///
    /// # Errors
    /// An unknown preset, a bad style file, or a value out of range.
    pub fn style(&self) -> anyhow::Result<Style> {
        let mut style = match &self.style {
            Some(s) => Style::load(s)?,
            // The `default` preset: lines on, smoothed shading normals.
            None => Style::load("default")?,
        };
        let sh = &mut style.shading;
        match self.shading {
            Some(ShadingArg::Phong) => sh.shading = ShadingModel::Phong,
            Some(ShadingArg::Toon) => sh.shading = ShadingModel::Toon,
            Some(ShadingArg::None) | None => {}
        }
        if let Some(l) = self.light {
            sh.light = l;
        }
        if let Some(s) = self.light_space {
            sh.light_space = match s {
                LightSpaceArg::View => LightSpace::View,
                LightSpaceArg::World => LightSpace::World,
            };
        }
        if let Some(t) = self.diffuse_threshold {
            sh.diffuse_threshold = t;
        }
        if let Some(t) = self.specular_threshold {
            sh.specular_threshold = t;
        }
        if self.no_specular {
            sh.specular_enabled = false;
        }
        if let Some(s) = self.specular {
            sh.specular = match s {
                SpecularArg::Paper => SpecularModel::Paper,
                SpecularArg::Phong => SpecularModel::Phong,
                SpecularArg::Blinn => SpecularModel::Blinn,
            };
        }
        if let Some(n) = self.shininess {
            sh.shininess = n;
        }
        if let Some(r) = self.smooth_shading {
            sh.smooth_shading = r;
        }
        if let Some(d) = self.min_highlight {
            sh.min_highlight_px = d;
        }
        if let Some(e) = self.evaluate {
            sh.evaluate = match e {
                EvaluateArg::Pixel => Evaluate::Pixel,
                EvaluateArg::Vertex => Evaluate::Vertex,
            };
        }
        if let Some(a) = self.aa {
            sh.aa = match a {
                AaArg::None => AaMode::None,
                AaArg::Analytic => AaMode::Analytic,
                AaArg::Msaa => AaMode::Msaa,
                AaArg::All => AaMode::All,
            };
        }
        if let Some(b) = &self.bands {
            sh.bands = parse_bands(b)?;
        }
        if let Some(t) = self.rim {
            sh.rim = Some(Rim {
                threshold: t,
                ..Rim::default()
            });
        }
        let rgb = |c: Vec4| c.truncate();
        if let Some(c) = self.ambient_light {
            sh.ambient_light = rgb(c);
        }
        if let Some(c) = self.diffuse_light {
            sh.diffuse_light = rgb(c);
        }
        if let Some(c) = self.specular_light {
            sh.specular_light = rgb(c);
        }
        if let Some(c) = self.ambient_material {
            sh.ambient_material = Some(rgb(c));
        }
        if let Some(c) = self.diffuse_material {
            sh.diffuse_material = Some(rgb(c));
        }
        if let Some(c) = self.specular_material {
            sh.specular_material = rgb(c);
        }

        let li = &mut style.lines;
        if self.no_lines && self.shading == Some(ShadingArg::None) {
            anyhow::bail!(
                "--shading none with --no-lines draws nothing; drop one of them (--shading none \
                 draws lines only)"
            );
        }
        if self.lines || self.shading == Some(ShadingArg::None) {
            li.enabled = true;
        }
        if self.no_lines {
            li.enabled = false;
        }
        if !li.sets.is_empty() {
            // The set flags style the implicit set; a style with sets styles each set itself.
            let given = [
                ("--line-types", self.line_types.is_some()),
                ("--line-width", self.line_width.is_some()),
                ("--line-color", self.line_color.is_some()),
                ("--no-line-style", self.no_line_style),
                ("--taper", self.taper.is_some()),
            ];
            if let Some((flag, _)) = given.iter().find(|g| g.1) {
                anyhow::bail!(
                    "{flag}: the style `{}` has line sets ([[lines.set]]), which set their own \
                     types, widths, colours and tapers; edit them in a copy of the style \
                     (`inkshade styles show NAME` prints a preset) or drop the flag",
                    self.style.as_deref().unwrap_or("")
                );
            }
        }
        if let Some(types) = &self.line_types {
            let mask = parse_line_types(types)?;
            let on = |k| mask.contains(k);
            li.silhouette = on(LineKinds::SILHOUETTE);
            li.boundary = on(LineKinds::BOUNDARY);
            li.crease = on(LineKinds::CREASE);
            li.material = on(LineKinds::MATERIAL);
            li.contour = on(LineKinds::CONTOUR);
            li.suggestive = on(LineKinds::SUGGESTIVE);
            li.ridge = on(LineKinds::RIDGE);
            li.valley = on(LineKinds::VALLEY);
            li.intersection = on(LineKinds::INTERSECTION);
        }
        if let Some(t) = self.suggestive_threshold {
            li.suggestive_threshold = t;
        }
        if let Some(t) = self.ridge_threshold {
            li.ridge_threshold = t;
        }
        match self.creases {
            Some(CreasesArg::On) => li.crease = true,
            Some(CreasesArg::Off) if self.line_types.is_none() => li.crease = false,
            _ => {}
        }
        if let Some(u) = self.line_units {
            li.units = match u {
                UnitsArg::Reference => WidthUnits::Reference,
                UnitsArg::Px => WidthUnits::Px,
            };
        }
        if let Some(a) = self.crease_angle {
            li.crease_angle_deg = a;
        }
        if let Some((min, max)) = self.line_width {
            li.width_min = min;
            li.width_max = max.unwrap_or(min.max(li.width_max));
        }
        if let Some(c) = self.line_color {
            li.color = c;
        }
        if self.no_line_style {
            li.stylized = false;
        }
        if let Some(t) = self.taper {
            li.taper_px = t;
        }
        if let Some(m) = self.min_stroke_length {
            li.min_length_px = m;
        }
        if let Some(h) = self.facing_hysteresis {
            li.facing_hysteresis_deg = h;
        }
        if let Some(d) = self.line_darkness {
            li.darkness = match d {
                DarknessArg::Band => LineDarkness::Band,
                DarknessArg::Smooth => LineDarkness::Smooth,
            };
        }
        style.validate().map_err(anyhow::Error::msg)?;
        Ok(style)
    }

    /// The flags that change nothing in a picture drawn with `style`, each as a sentence for a
    /// warning: line flags with lines off, Phong-only flags with toon shading and toon-only
    /// flags with Phong, highlight flags without a highlight, facing hysteresis in a single
    /// image (`animation` false), and camera flags another flag overrides.
    pub fn unused(&self, style: &Style, animation: bool) -> Vec<String> {
        let mut out = self.camera.unused();
        let toon = style.shading.shading == ShadingModel::Toon;
        if !style.lines.enabled {
            let why = if self.no_lines {
                "--no-lines"
            } else {
                "lines off (the style's lines.enabled = false)"
            };
            let given = [
                ("--line-types", self.line_types.is_some()),
                ("--crease-angle", self.crease_angle.is_some()),
                ("--creases", self.creases.is_some()),
                ("--line-width", self.line_width.is_some()),
                ("--line-color", self.line_color.is_some()),
                ("--no-line-style", self.no_line_style),
                ("--taper", self.taper.is_some()),
                ("--line-darkness", self.line_darkness.is_some()),
                ("--min-stroke-length", self.min_stroke_length.is_some()),
                ("--facing-hysteresis", self.facing_hysteresis.is_some()),
            ];
            for (flag, _) in given.iter().filter(|g| g.1) {
                out.push(format!("{flag} has no effect with {why}"));
            }
        } else if self.facing_hysteresis.is_some() && !animation {
            out.push(
                "--facing-hysteresis has no effect on a single image (it keeps the previous \
                 frame's facing in animations)"
                    .into(),
            );
        }
        if !toon && self.min_highlight.is_some() {
            out.push(
                "--min-highlight has no effect in Phong shading (it drops toon highlight flecks)"
                    .into(),
            );
        }
        if toon && self.shininess.is_some() {
            out.push(
                "--shininess has no effect in toon shading (it shapes the Phong baseline's \
                 highlight); add --shading phong"
                    .into(),
            );
        }
        if !toon {
            for (flag, given) in [
                ("--diffuse-threshold", self.diffuse_threshold.is_some()),
                ("--specular-threshold", self.specular_threshold.is_some()),
                ("--bands", self.bands.is_some()),
            ] {
                if given {
                    out.push(format!(
                        "{flag} has no effect in Phong shading (the thresholds are the toon \
                         model's); add --shading toon"
                    ));
                }
            }
        }
        if !style.shading.specular_enabled {
            for (flag, given) in [
                ("--specular", self.specular.is_some()),
                (
                    "--specular-threshold",
                    self.specular_threshold.is_some() && toon,
                ),
            ] {
                if given {
                    out.push(format!("{flag} has no effect without a highlight (--no-specular or the style's specular_enabled = false)"));
                }
            }
        }
        out
    }

    /// Prints each of [`RenderArgs::unused`] once on stderr, as `warning: ...`.
    pub fn warn_unused(&self, style: &Style, animation: bool) {
        warn_once(self.unused(style, animation));
    }

    /// Whether the surface is shaded at all (`--shading none` draws lines only).
    pub fn draws_surface(&self) -> bool {
        self.shading != Some(ShadingArg::None)
    }

    /// Camera, size, background and surface as one [`View`].
    ///
    /// # Errors
    /// A camera value out of range, or a bad style (for its `up` key).
    pub fn view(&self) -> anyhow::Result<View> {
        let style = self.style()?;
        Ok(View {
            camera: self.camera.params()?,
            up: self.camera.up_choice(&style),
            turntable: self.camera.fit == Some(FitArg::Spin),
            auto_creases: self.line_types.is_none()
                && matches!(self.creases, None | Some(CreasesArg::Auto)),
            size: self.size,
            background: self.background,
            surface: self.draws_surface(),
        })
    }
}

/// Prints each warning once on stderr, as `warning: ...`.
pub fn warn_once(warnings: impl IntoIterator<Item = String>) {
    let mut seen = std::collections::HashSet::new();
    for w in warnings {
        if seen.insert(w.clone()) {
            eprintln!("warning: {w}");
        }
    }
}

/// `--line-types a,b,...`: the types named (see [`LineKinds::from_name`]).
pub fn parse_line_types(types: &str) -> anyhow::Result<LineKinds> {
    let mut kinds = LineKinds::NONE;
    for t in types.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        match LineKinds::from_name(t) {
            Some(k) => kinds |= k,
            None => anyhow::bail!(
                "--line-types: unknown line type `{}`; choose from {}",
                inkshade_core::io::display_name(t),
                LineKinds::valid_names()
            ),
        }
    }
    Ok(kinds)
}

/// `--bands T1,T2,...`: tones brighten evenly from the shadow tone (below T1) to fully lit.
fn parse_bands(s: &str) -> anyhow::Result<Vec<Band>> {
    let mut ts = Vec::new();
    for p in s.split(',') {
        ts.push(args::threshold(p, true).map_err(|e| anyhow::anyhow!("--bands: {e}"))?);
    }
    if ts.windows(2).any(|w| w[1] <= w[0]) {
        anyhow::bail!("--bands {s}: thresholds must increase strictly, e.g. -0.2,0.3,0.8");
    }
    let n = ts.len() as f32;
    Ok(ts
        .iter()
        .enumerate()
        .map(|(i, &threshold)| Band {
            threshold,
            color: Vec3::splat((i as f32 + 1.0) / n),
        })
        .collect())
}
