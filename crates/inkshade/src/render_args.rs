//! The flags shared by every command that renders: camera, shading, lines and output.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use glam::{Vec3, Vec4};
use inkshade_core::camera::CameraParams;
use inkshade_core::illum::{AaMode, Band, Evaluate, LightSpace, Rim, ShadingModel, SpecularModel};
use inkshade_core::lines::LineKinds;
use inkshade_core::style::{LineDarkness, Style, WidthUnits};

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

    /// Orthographic projection (with yaw 0 and pitch 0 the camera looks down world -Z).
    #[arg(long, help_heading = "Camera")]
    pub ortho: bool,
    /// Orbit angle about the world Y axis, in degrees.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        help_heading = "Camera"
    )]
    pub yaw: f32,
    /// Orbit elevation, in degrees (clamped short of ±90).
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 0.0,
        allow_negative_numbers = true,
        help_heading = "Camera"
    )]
    pub pitch: f32,
    /// Camera distance from the model's centre, in model units (default: auto-framed).
    #[arg(long, value_name = "UNITS", help_heading = "Camera")]
    pub distance: Option<f32>,
    /// Vertical field of view in degrees (perspective only).
    #[arg(long, value_name = "DEG", default_value_t = CameraParams::default().fov_deg, help_heading = "Camera")]
    pub fov: f32,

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

    /// Draw stylized lines (silhouettes and boundaries by default).
    #[arg(long, help_heading = "Lines")]
    pub lines: bool,
    /// Line types, comma-separated: silhouette, boundary, crease, material (or all).
    #[arg(long, value_name = "TYPES", help_heading = "Lines")]
    pub line_types: Option<String>,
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
            None => Style::default(),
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
        if self.lines || self.shading == Some(ShadingArg::None) {
            li.enabled = true;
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
            let kinds = parse_line_types(types)?;
            li.silhouette = kinds.contains(LineKinds::SILHOUETTE);
            li.boundary = kinds.contains(LineKinds::BOUNDARY);
            li.crease = kinds.contains(LineKinds::CREASE);
            li.material = kinds.contains(LineKinds::MATERIAL);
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

    /// Whether the surface is shaded at all (`--shading none` draws lines only).
    pub fn draws_surface(&self) -> bool {
        self.shading != Some(ShadingArg::None)
    }

    /// Camera, size, background and surface as one [`View`].
    pub fn view(&self) -> anyhow::Result<View> {
        Ok(View {
            camera: self.camera()?,
            size: self.size,
            background: self.background,
            surface: self.draws_surface(),
        })
    }

    /// The camera flags.
    pub fn camera(&self) -> anyhow::Result<CameraParams> {
        let params = {
            let mut o = CameraParams::default();
            o.yaw_deg = self.yaw;
            o.pitch_deg = self.pitch;
            o.distance = self.distance;
            o.fov_deg = self.fov;
            o.ortho = self.ortho;
            o
        };
        params.validate().map_err(anyhow::Error::msg)?;
        Ok(params)
    }
}

/// `--line-types a,b,...`: the types named (see [`LineKinds::from_name`]).
pub fn parse_line_types(types: &str) -> anyhow::Result<LineKinds> {
    let mut kinds = LineKinds::NONE;
    for t in types.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        match LineKinds::from_name(t) {
            Some(k) => kinds |= k,
            None => anyhow::bail!(
                "--line-types: unknown line type `{}`; choose from {} (or all)",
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
