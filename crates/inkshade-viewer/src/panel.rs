//! The side panel: every shading and line parameter, the light-direction sphere, and the file
//! actions (style save/load, screenshot, reproducing command, model).

use glam::{Vec3, Vec4};
use inkshade_core::illum::{
    AaMode, Band, Evaluate, LightSpace, MAX_BANDS, Rim, ShadingModel, ShadingParams, SpecularModel,
};
use inkshade_core::lines::LineKinds;
use inkshade_core::style::{
    LineDarkness, LineSet, LineStyle, SetVisibility, SetWidth, Style, WidthFrom, WidthUnits,
};

use crate::orbit::Orbit;

/// Buttons pressed this frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Actions {
    /// Save the style to `style_path`.
    pub save_style: bool,
    /// Load the style from `style_path`.
    pub load_style: bool,
    /// Save a screenshot to `shot_path`.
    pub screenshot: bool,
    /// Build the `inkshade render` command.
    pub command: bool,
    /// Load the model in `model_path`.
    pub load_model: bool,
    /// Frame the model (`F`).
    pub frame_all: bool,
    /// Reset the view (`R`).
    pub reset: bool,
}

/// Text fields and choices the panel keeps between frames.
#[derive(Clone, Debug)]
pub(crate) struct PanelState {
    /// Style file for save/load and for the command.
    pub style_path: String,
    /// Screenshot file.
    pub shot_path: String,
    /// Screenshot at a chosen size instead of the view's.
    pub shot_custom: bool,
    /// The chosen screenshot size.
    pub shot_size: (u32, u32),
    /// Model to load.
    pub model_path: String,
    /// The last reproducing command.
    pub command: String,
    /// Write the style file above when the command is made (the command needs it unless the
    /// style is a preset).
    pub command_saves_style: bool,
    /// Put the light behind the model (negative view-facing component) when dragged.
    pub light_behind: bool,
    /// While the camera moves, draw without MSAA (analytic band edges stay), and redraw at
    /// full quality once it stops.
    pub fast_motion: bool,
}

impl PanelState {
    /// Fields with their starting values.
    pub fn new(model: &str, shot: Option<&std::path::Path>, shot_size: Option<(u32, u32)>) -> Self {
        Self {
            style_path: "inkshade-view.toml".to_owned(),
            shot_path: shot
                .map(|p| p.to_string_lossy().into_owned())
                .unwrap_or_else(|| "inkshade-view.png".to_owned()),
            shot_custom: shot_size.is_some(),
            shot_size: shot_size.unwrap_or((1920, 1080)),
            model_path: model.to_owned(),
            command: String::new(),
            command_saves_style: false,
            light_behind: false,
            fast_motion: true,
        }
    }
}

/// A label that leads with words and gives the paper's symbol after them in smaller, weaker
/// type: `"ambient light a_l"` is written `words("ambient light", "a_l")`.
pub(crate) fn words(text: &str, symbol: &str) -> egui::text::LayoutJob {
    let mut job = egui::text::LayoutJob::default();
    let body = egui::TextStyle::Body.resolve(&egui::Style::default());
    let small = egui::TextStyle::Small.resolve(&egui::Style::default());
    let color = egui::Visuals::dark().text_color();
    job.append(text, 0.0, egui::TextFormat::simple(body, color));
    if !symbol.is_empty() {
        job.append(
            symbol,
            6.0,
            egui::TextFormat::simple(small, egui::Visuals::dark().weak_text_color()),
        );
    }
    job
}

/// Splits `"ambient light (a_l)"`-style labels: the words, then the symbol in brackets.
fn split_label(label: &str) -> (&str, &str) {
    match label.rsplit_once(" (") {
        Some((w, sym)) => (w, sym.trim_end_matches(')')),
        None => (label, ""),
    }
}

fn rgb(ui: &mut egui::Ui, label: &str, c: &mut Vec3) -> bool {
    ui.horizontal(|ui| {
        let mut a = c.to_array();
        let changed = ui.color_edit_button_rgb(&mut a).changed();
        let (w, sym) = split_label(label);
        ui.label(words(w, sym));
        if changed {
            *c = Vec3::from_array(a);
        }
        changed
    })
    .inner
}

fn optional_rgb(ui: &mut egui::Ui, label: &str, c: &mut Option<Vec3>) -> bool {
    ui.horizontal(|ui| {
        let mut on = c.is_some();
        let mut changed = ui.checkbox(&mut on, "").changed();
        let mut a = c.unwrap_or(Vec3::splat(0.8)).to_array();
        let edit = ui.add_enabled_ui(on, |ui| ui.color_edit_button_rgb(&mut a).changed());
        changed |= edit.inner;
        let (w, sym) = split_label(label);
        ui.label(words(w, sym));
        if changed {
            *c = on.then(|| Vec3::from_array(a));
        }
        changed
    })
    .inner
}

fn combo<T: PartialEq + Copy>(
    ui: &mut egui::Ui,
    label: &str,
    value: &mut T,
    options: &[(T, &str)],
) -> bool {
    let current = options
        .iter()
        .find(|(v, _)| v == value)
        .map_or("?", |(_, n)| n);
    let mut changed = false;
    egui::ComboBox::from_label(label)
        .selected_text(current)
        .show_ui(ui, |ui| {
            for (v, name) in options {
                changed |= ui.selectable_value(value, *v, *name).changed();
            }
        });
    changed
}

/// The range of the light-direction sliders: at least ±1, and wide enough for the largest
/// component (rounded up), so the sliders show the vector itself.
pub(crate) fn light_slider_reach(light: Vec3) -> f32 {
    let m = light.abs().max_element();
    if m.is_finite() && m > 1.0 {
        m.ceil().min(1e6)
    } else {
        1.0
    }
}

/// A small sphere: the light direction is the point dragged on it (x right, y up, z toward the
/// viewer, in the light's space). Returns whether it changed.
pub(crate) fn light_sphere(ui: &mut egui::Ui, light: &mut Vec3, behind: bool) -> bool {
    let size = 96.0;
    let (rect, resp) =
        ui.allocate_exact_size(egui::vec2(size, size), egui::Sense::click_and_drag());
    let c = rect.center();
    let r = size * 0.5 - 4.0;
    let painter = ui.painter_at(rect);
    painter.circle_filled(c, r, egui::Color32::from_gray(70));
    painter.circle_stroke(c, r, egui::Stroke::new(1.0, egui::Color32::from_gray(150)));
    let l = light.try_normalize().unwrap_or(Vec3::Z);
    let dot = c + egui::vec2(l.x, -l.y) * r;
    if l.z >= 0.0 {
        painter.circle_filled(dot, 5.0, egui::Color32::from_rgb(255, 220, 80));
    } else {
        painter.circle_stroke(
            dot,
            5.0,
            egui::Stroke::new(2.0, egui::Color32::from_rgb(255, 220, 80)),
        );
    }
    let mut changed = false;
    if (resp.dragged() || resp.clicked())
        && let Some(p) = resp.interact_pointer_pos()
    {
        let v = (p - c) / r;
        let (x, y) = (v.x, -v.y);
        let d2 = x * x + y * y;
        let dir = if d2 >= 1.0 {
            let n = d2.sqrt();
            Vec3::new(x / n, y / n, 0.0)
        } else {
            let z = (1.0 - d2).sqrt();
            Vec3::new(x, y, if behind { -z } else { z })
        };
        if dir.is_finite() && dir.length_squared() > 1e-6 {
            *light = dir;
            changed = true;
        }
    }
    resp.on_hover_text("drag: direction toward the light (dot filled: in front, ring: behind)");
    changed
}

/// The shading section. Returns whether anything changed.
fn shading_ui(ui: &mut egui::Ui, s: &mut ShadingParams, state: &mut PanelState) -> bool {
    let mut ch = false;
    ch |= combo(
        ui,
        "shading model",
        &mut s.shading,
        &[
            (ShadingModel::Toon, "toon (Eq. 3, 5)"),
            (ShadingModel::Phong, "Phong (Eq. 1, 4)"),
        ],
    );
    ch |= rgb(ui, "ambient light (a_l)", &mut s.ambient_light);
    ch |= optional_rgb(
        ui,
        "ambient material, override (a_m)",
        &mut s.ambient_material,
    );
    ch |= rgb(ui, "diffuse light (d_l)", &mut s.diffuse_light);
    ch |= optional_rgb(
        ui,
        "diffuse material, override (d_m)",
        &mut s.diffuse_material,
    );
    ch |= rgb(ui, "specular light (S_l)", &mut s.specular_light);
    ch |= rgb(ui, "specular material (S_m)", &mut s.specular_material);
    ch |= ui
        .add(
            egui::Slider::new(&mut s.diffuse_threshold, -1.0..=1.0)
                .text(words("diffuse threshold", "t_h")),
        )
        .changed();
    ch |= ui
        .add(
            egui::Slider::new(&mut s.specular_threshold, -1.0..=0.999)
                .text(words("highlight threshold", "t_s")),
        )
        .changed();
    ch |= ui
        .add(
            egui::Slider::new(&mut s.shininess, 1.0..=512.0)
                .logarithmic(true)
                .text(words("shininess", "n")),
        )
        .changed();
    ch |= ui.checkbox(&mut s.specular_enabled, "highlight").changed();
    ch |= combo(
        ui,
        "specular model",
        &mut s.specular,
        &[
            (SpecularModel::Phong, "Phong R·v"),
            (SpecularModel::Blinn, "Blinn N·H"),
            (SpecularModel::Paper, "paper L·v"),
        ],
    );
    ui.horizontal(|ui| {
        ch |= ui
            .radio_value(&mut s.evaluate, Evaluate::Pixel, "per pixel")
            .changed();
        ch |= ui
            .radio_value(&mut s.evaluate, Evaluate::Vertex, "per vertex")
            .changed();
    });
    ch |= combo(
        ui,
        "anti-aliasing",
        &mut s.aa,
        &[
            (AaMode::None, "none"),
            (AaMode::Analytic, "analytic bands"),
            (AaMode::Msaa, "4x MSAA"),
            (AaMode::All, "analytic + MSAA"),
        ],
    );
    ui.checkbox(&mut state.fast_motion, "no MSAA while moving")
        .on_hover_text(
            "orbiting, panning, zooming and spinning draw without 4x MSAA (about half the \
             frame time on a software GPU); the view is redrawn at full quality when it stops",
        );
    ch |= bands_ui(ui, &mut s.bands);
    ch |= rim_ui(ui, &mut s.rim);

    ui.separator();
    ui.label("light direction");
    ui.horizontal(|ui| {
        ch |= light_sphere(ui, &mut s.light, state.light_behind);
        ui.vertical(|ui| {
            // The vector as the style holds it (a saved [1, 1, 2] shows 1, 1, 2): each slider
            // spans the largest component, so none is clamped for display.
            let reach = light_slider_reach(s.light);
            for (i, axis) in ["x", "y", "z"].iter().enumerate() {
                let mut v = s.light[i];
                if ui
                    .add(egui::Slider::new(&mut v, -reach..=reach).text(*axis))
                    .changed()
                {
                    s.light[i] = v;
                    ch = true;
                }
            }
            ui.checkbox(&mut state.light_behind, "behind");
        });
    });
    ch |= combo(
        ui,
        "light space",
        &mut s.light_space,
        &[
            (LightSpace::View, "view (moves with camera)"),
            (LightSpace::World, "world"),
        ],
    );
    ch
}

fn bands_ui(ui: &mut egui::Ui, bands: &mut Vec<Band>) -> bool {
    let mut ch = false;
    ui.horizontal(|ui| {
        let mut n = bands.len();
        ui.label("tone bands");
        if ui
            .add(egui::DragValue::new(&mut n).range(0..=MAX_BANDS))
            .on_hover_text("0: the paper's two tones with t_h; N: an N-band ramp")
            .changed()
        {
            let n = n.min(MAX_BANDS);
            // New bands spread evenly over (-1, 1) with tones brightening toward the lit end.
            *bands = (0..n)
                .map(|i| {
                    let f = (i as f32 + 1.0) / (n as f32 + 1.0);
                    bands.get(i).copied().unwrap_or(Band {
                        threshold: -1.0 + 2.0 * f,
                        color: Vec3::splat((i as f32 + 1.0) / n as f32),
                    })
                })
                .collect();
            ch = true;
        }
    });
    for (i, b) in bands.iter_mut().enumerate() {
        ui.horizontal(|ui| {
            let mut a = b.color.to_array();
            if ui.color_edit_button_rgb(&mut a).changed() {
                b.color = Vec3::from_array(a);
                ch = true;
            }
            ch |= ui
                .add(
                    egui::Slider::new(&mut b.threshold, -1.0..=1.0).text(format!("band {}", i + 1)),
                )
                .changed();
        });
    }
    ch
}

fn rim_ui(ui: &mut egui::Ui, rim: &mut Option<Rim>) -> bool {
    let mut ch = false;
    let mut on = rim.is_some();
    if ui.checkbox(&mut on, "rim light").changed() {
        *rim = on.then(Rim::default);
        ch = true;
    }
    if let Some(r) = rim {
        ui.indent("rim", |ui| {
            let mut a = r.color.to_array();
            ui.horizontal(|ui| {
                if ui.color_edit_button_rgb(&mut a).changed() {
                    r.color = Vec3::from_array(a);
                    ch = true;
                }
                ui.label("rim colour");
            });
            ch |= ui
                .add(egui::Slider::new(&mut r.threshold, 0.0..=0.999).text("rim threshold"))
                .changed();
            ch |= ui.checkbox(&mut r.lit_only, "lit side only").changed();
        });
    }
    ch
}

/// The lines section.
fn lines_ui(ui: &mut egui::Ui, l: &mut LineStyle) -> bool {
    let mut ch = false;
    ch |= ui.checkbox(&mut l.enabled, "draw lines").changed();
    ui.add_enabled_ui(l.enabled, |ui| {
        ui.horizontal(|ui| {
            ch |= ui.checkbox(&mut l.silhouette, "silhouette").changed();
            ch |= ui.checkbox(&mut l.boundary, "boundary").changed();
        });
        ui.horizontal(|ui| {
            ch |= ui.checkbox(&mut l.crease, "crease").changed();
            ch |= ui.checkbox(&mut l.material, "material").changed();
        });
        ch |= ui
            .add(egui::Slider::new(&mut l.crease_angle_deg, 1.0..=179.0).text("crease angle °"))
            .changed();
        ch |= ui
            .add(egui::Slider::new(&mut l.width_min, 0.25..=32.0).text("min width px"))
            .changed();
        ch |= ui
            .add(egui::Slider::new(&mut l.width_max, 0.25..=64.0).text("max width px"))
            .changed();
        if l.width_max < l.width_min {
            l.width_max = l.width_min;
        }
        ch |= ui
            .add(egui::Slider::new(&mut l.taper_px, 0.0..=64.0).text("taper px"))
            .changed();
        ch |= ui
            .add(egui::Slider::new(&mut l.min_length_px, 0.0..=64.0).text("min stroke length px"))
            .on_hover_text("drop strokes shorter than this (cures flicker of tiny loops)")
            .changed();
        ch |= ui
            .add(
                egui::Slider::new(&mut l.facing_hysteresis_deg, 0.0..=45.0)
                    .text("facing hysteresis °"),
            )
            .on_hover_text(
                "faces this close to edge-on keep last frame's facing (steadier silhouettes \
                 while orbiting; 0 = exact Eq. 6)",
            )
            .changed();
        ch |= ui
            .checkbox(&mut l.stylized, "thicker toward dark (stylized)")
            .changed();
        ch |= combo(
            ui,
            "darkness",
            &mut l.darkness,
            &[
                (LineDarkness::Band, "toon band"),
                (LineDarkness::Smooth, "smooth 1 - L·n"),
            ],
        );
        ui.horizontal(|ui| {
            let mut c = l.color.to_array();
            if ui.color_edit_button_rgba_unmultiplied(&mut c).changed() {
                l.color = Vec4::from_array(c);
                ch = true;
            }
            ui.label("line colour");
        });
    });
    ch
}

/// A comma-separated list of name globs, edited as text.
fn globs_ui(ui: &mut egui::Ui, label: &str, globs: &mut Vec<String>, hint: &str) -> bool {
    ui.horizontal(|ui| {
        let mut text = globs.join(", ");
        let changed = ui
            .add(egui::TextEdit::singleline(&mut text).desired_width(120.0))
            .on_hover_text(hint)
            .changed();
        ui.label(label);
        if changed {
            *globs = text
                .split(',')
                .map(str::trim)
                .filter(|g| !g.is_empty())
                .map(str::to_owned)
                .collect();
        }
        changed
    })
    .inner
}

/// One set's selection and style; returns whether it changed.
fn set_ui(ui: &mut egui::Ui, set: &mut LineSet) -> bool {
    let mut ch = false;
    ui.horizontal(|ui| {
        ch |= ui
            .add(egui::TextEdit::singleline(&mut set.name).desired_width(120.0))
            .changed();
        ui.label("name");
    });
    ui.label("selection");
    ui.horizontal_wrapped(|ui| {
        for &(name, kind) in LineKinds::NAMES {
            let mut on = set.types.contains(kind);
            if ui.checkbox(&mut on, name).changed() {
                let others = LineKinds::from_bits_truncate(set.types.bits() & !kind.bits());
                let next = if on { set.types | kind } else { others };
                // A set keeps at least one type.
                if !next.is_empty() {
                    set.types = next;
                    ch = true;
                }
            }
        }
    });
    ch |= combo(
        ui,
        "visibility",
        &mut set.visibility,
        &[
            (SetVisibility::Visible, "visible"),
            (SetVisibility::Hidden, "hidden"),
            (SetVisibility::All, "all"),
        ],
    );
    ch |= globs_ui(
        ui,
        "materials",
        &mut set.materials,
        "material name patterns, comma-separated (* and ?); empty: all",
    );
    ch |= globs_ui(
        ui,
        "objects",
        &mut set.objects,
        "object name patterns (* and ?); they select or drop the whole model; empty: all",
    );
    ui.label("style");
    ui.horizontal(|ui| {
        let mut c = set.color.to_array();
        if ui.color_edit_button_rgba_unmultiplied(&mut c).changed() {
            set.color = Vec4::from_array(c);
            ch = true;
        }
        ui.label("colour");
    });
    ch |= combo(
        ui,
        "width from",
        &mut set.width_from,
        &[
            (WidthFrom::Darkness, "darkness"),
            (WidthFrom::Constant, "constant"),
            (WidthFrom::Depth, "depth"),
        ],
    );
    let (mut min, mut max) = set.width.min_max();
    let wc = ui
        .add(egui::Slider::new(&mut min, 0.25..=32.0).text("min width"))
        .changed()
        | ui.add(egui::Slider::new(&mut max, 0.25..=64.0).text("max width"))
            .changed();
    if wc {
        max = max.max(min);
        set.width = if min == max {
            SetWidth::Constant(min)
        } else {
            SetWidth::Range { min, max }
        };
        ch = true;
    }
    ch |= ui
        .add(egui::Slider::new(&mut set.taper, 0.0..=64.0).text("taper"))
        .changed();
    ui.horizontal(|ui| {
        let mut dashed = set.dash.is_some();
        if ui.checkbox(&mut dashed, "dashed").changed() {
            set.dash = dashed.then_some([4.0, 3.0]);
            ch = true;
        }
        if let Some([on, off]) = set.dash.as_mut() {
            ch |= ui
                .add(egui::DragValue::new(on).range(0.25..=256.0).prefix("on "))
                .changed();
            ch |= ui
                .add(egui::DragValue::new(off).range(0.25..=256.0).prefix("off "))
                .changed();
        }
    });
    ch |= ui
        .add(egui::Slider::new(&mut set.opacity, 0.0..=1.0).text("opacity"))
        .changed();
    ui.horizontal(|ui| {
        ch |= ui
            .add(egui::DragValue::new(&mut set.order).range(-99..=99))
            .changed();
        ui.label("order (higher draws on top)");
    });
    ch
}

/// The line sets: one collapsible section per set, and buttons to add and remove sets.
fn sets_ui(ui: &mut egui::Ui, l: &mut LineStyle) -> bool {
    let mut ch = false;
    if l.sets.is_empty() {
        ui.label("No sets: the Lines section above is one implicit set.");
    }
    let mut remove = None;
    for (i, set) in l.sets.iter_mut().enumerate() {
        let title = format!(
            "{} ({}, {})",
            set.display_name(i),
            set.types.names().collect::<Vec<_>>().join("+"),
            set.visibility.name()
        );
        egui::CollapsingHeader::new(title)
            .id_salt(("line set", i))
            .default_open(false)
            .show(ui, |ui| {
                ch |= set_ui(ui, set);
                if ui.button("Remove this set").clicked() {
                    remove = Some(i);
                }
            });
    }
    if let Some(i) = remove {
        l.sets.remove(i);
        ch = true;
    }
    ui.horizontal(|ui| {
        if ui.button("Add a set").clicked() {
            let mut set = if l.sets.is_empty() {
                // The first set starts as the implicit one, so the image does not change.
                l.implicit_set()
            } else {
                LineSet::default()
            };
            set.name = format!("set {}", l.sets.len() + 1);
            set.order = l.sets.iter().map(|s| s.order).max().map_or(0, |o| o + 1);
            l.sets.push(set);
            ch = true;
        }
    });
    let mut px = l.units == WidthUnits::Px;
    if ui
        .checkbox(&mut px, "widths in absolute pixels")
        .on_hover_text("off: pixels at an image height of 1024, scaled with the image")
        .changed()
    {
        l.units = if px {
            WidthUnits::Px
        } else {
            WidthUnits::Reference
        };
        ch = true;
    }
    ch
}

fn camera_ui(ui: &mut egui::Ui, orbit: &mut Orbit, actions: &mut Actions) -> bool {
    let mut ch = false;
    let p = &mut orbit.params;
    ch |= ui
        .add(egui::Slider::new(&mut p.yaw_deg, -180.0..=180.0).text("yaw °"))
        .changed();
    ch |= ui
        .add(egui::Slider::new(&mut p.pitch_deg, -90.0..=90.0).text("pitch °"))
        .changed();
    ch |= ui
        .add(egui::Slider::new(&mut p.fov_deg, 5.0..=120.0).text("field of view °"))
        .changed();
    ch |= ui.checkbox(&mut p.ortho, "orthographic").changed();
    ui.horizontal(|ui| {
        actions.frame_all |= ui.button("Frame all (F)").clicked();
        actions.reset |= ui.button("Reset (R)").clicked();
    });
    ch
}

/// Draws the whole panel; returns whether the style or camera changed, and the buttons
/// pressed.
pub(crate) fn panel_ui(
    ui: &mut egui::Ui,
    style: &mut Style,
    background: &mut [f32; 4],
    orbit: &mut Orbit,
    state: &mut PanelState,
) -> (bool, Actions) {
    let mut actions = Actions::default();
    let mut changed = false;
    egui::ScrollArea::vertical().show(ui, |ui| {
        egui::CollapsingHeader::new("Shading")
            .default_open(true)
            .show(ui, |ui| {
                changed |= shading_ui(ui, &mut style.shading, state)
            });
        egui::CollapsingHeader::new("Lines")
            .default_open(true)
            .show(ui, |ui| changed |= lines_ui(ui, &mut style.lines));
        egui::CollapsingHeader::new("Line sets")
            .default_open(!style.lines.sets.is_empty())
            .show(ui, |ui| changed |= sets_ui(ui, &mut style.lines));
        egui::CollapsingHeader::new("Camera")
            .default_open(false)
            .show(ui, |ui| {
                changed |= camera_ui(ui, orbit, &mut actions);
                ui.horizontal(|ui| {
                    let mut c = *background;
                    if ui.color_edit_button_rgba_unmultiplied(&mut c).changed() {
                        *background = c;
                        changed = true;
                    }
                    ui.label("background");
                });
            });
        egui::CollapsingHeader::new("Files")
            .default_open(true)
            .show(ui, |ui| files_ui(ui, state, &mut actions));
    });
    (changed, actions)
}

fn files_ui(ui: &mut egui::Ui, state: &mut PanelState, actions: &mut Actions) {
    ui.label("style (TOML)");
    ui.text_edit_singleline(&mut state.style_path);
    ui.horizontal(|ui| {
        actions.save_style |= ui.button("Save style").clicked();
        actions.load_style |= ui.button("Load style").clicked();
    });
    ui.separator();
    ui.label("screenshot (PNG)");
    ui.text_edit_singleline(&mut state.shot_path);
    ui.horizontal(|ui| {
        ui.checkbox(&mut state.shot_custom, "size");
        ui.add_enabled_ui(state.shot_custom, |ui| {
            ui.add(egui::DragValue::new(&mut state.shot_size.0).range(1..=16384));
            ui.label("x");
            ui.add(egui::DragValue::new(&mut state.shot_size.1).range(1..=16384));
        });
    });
    actions.screenshot |= ui.button("Save screenshot").clicked();
    ui.separator();
    ui.horizontal(|ui| {
        actions.command |= ui
            .button("Command for this view")
            .on_hover_text(
                "shows the `inkshade render` command that reproduces this view and copies it \
                 to the clipboard; a style that is no preset goes through the style file above",
            )
            .clicked();
        ui.checkbox(&mut state.command_saves_style, "and save the style file");
    });
    ui.add(
        egui::TextEdit::multiline(&mut state.command)
            .desired_rows(3)
            .code_editor(),
    );
    ui.separator();
    ui.label("model (path or built-in; or drop a file on the window)");
    ui.text_edit_singleline(&mut state.model_path);
    actions.load_model |= ui.button("Load model").clicked();
}

#[cfg(test)]
mod label_tests {
    use super::*;

    #[test]
    fn light_sliders_span_the_saved_vector() {
        // A saved [1, 1, 2] must show 1, 1, 2: the sliders reach 2.
        assert_eq!(light_slider_reach(Vec3::new(1.0, 1.0, 2.0)), 2.0);
        assert_eq!(light_slider_reach(Vec3::new(0.2, -0.5, 0.3)), 1.0);
        assert_eq!(light_slider_reach(Vec3::new(-3.5, 0.0, 0.0)), 4.0);
        assert_eq!(light_slider_reach(Vec3::NAN), 1.0);
    }

    #[test]
    fn labels_lead_with_words() {
        assert_eq!(split_label("ambient light (a_l)"), ("ambient light", "a_l"));
        let job = words("diffuse threshold", "t_h");
        assert!(job.text.starts_with("diffuse threshold"));
        assert!(job.text.ends_with("t_h"));
        // The symbol is set smaller than the words.
        let (w, s) = (&job.sections[0].format, &job.sections[1].format);
        assert!(s.font_id.size < w.font_id.size);
    }
}
