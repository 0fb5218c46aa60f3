//! The window: winit events, the egui frame (panel, 3D view, overlay), camera input, and the
//! smoke-test mode.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use inkshade_core::camera::Camera;
use inkshade_core::illum::AaMode;
use inkshade_core::style::Style;
use inkshade_core::up_axis::UpChoice;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::window::{Window, WindowId};

use crate::command::{CommandSpec, render_command};
use crate::error::ViewerError;
use crate::gfx::Gfx;
use crate::options::ViewerOptions;
use crate::orbit::Orbit;
use crate::panel::{Actions, PanelState, panel_ui};
use crate::pipeline::{Event, FrameRequest, Job, ModelInfo, Pipeline, Purpose};
use crate::snapshot::write_atomic;
use crate::stats::Stats;

/// Frames in the pipeline at once with one render worker: one in the lines thread, one in the
/// render worker. Each further worker adds one (see `Viewer::max_in_flight`).
const MAX_IN_FLIGHT: u32 = 2;
/// Degrees turned per frame with `spin`.
const SPIN_DEG: f32 = 2.0;
/// Messages kept in the panel.
const MAX_MESSAGES: usize = 6;
/// How long after the last camera input the view still counts as moving.
const MOTION_HOLD: Duration = Duration::from_millis(200);

/// The anti-aliasing of a frame drawn while the camera moves: MSAA off, analytic band edges
/// kept (MSAA roughly doubles a frame on a software GPU; moving edges hide the aliasing).
fn motion_aa(aa: AaMode) -> AaMode {
    match aa {
        AaMode::All => AaMode::Analytic,
        AaMode::Msaa => AaMode::None,
        other => other,
    }
}

/// Wakes the event loop when the pipeline has news.
#[derive(Debug, Clone, Copy)]
struct Wake;

/// Checks the options before anything opens.
fn validate(opts: &ViewerOptions) -> Result<(), ViewerError> {
    let (w, h) = opts.size;
    if !(64..=16384).contains(&w) || !(64..=16384).contains(&h) {
        return Err(ViewerError::Options(format!(
            "window size {w}x{h}: each side must be 64 to 16384 pixels"
        )));
    }
    if let Some((sw, sh)) = opts.screenshot_size
        && (!(1..=16384).contains(&sw) || !(1..=16384).contains(&sh))
    {
        return Err(ViewerError::Options(format!(
            "screenshot size {sw}x{sh}: each side must be 1 to 16384 pixels"
        )));
    }
    if let Some(n) = opts.renderers
        && !(1..=2).contains(&n)
    {
        return Err(ViewerError::Options(format!(
            "renderers {n}: use 1 or 2 (or leave it out: 2 on a software rasterizer, 1 on a GPU)"
        )));
    }
    if opts.frames == Some(0) {
        return Err(ViewerError::Options(
            "frames must be at least 1 (or left out to run until the window closes)".into(),
        ));
    }
    if opts.background.iter().any(|c| !c.is_finite()) {
        return Err(ViewerError::Options(format!(
            "background {:?} must be four finite numbers",
            opts.background
        )));
    }
    opts.style
        .validate()
        .map_err(|e| ViewerError::Options(format!("style: {e}")))?;
    opts.camera
        .validate()
        .map_err(|e| ViewerError::Options(format!("camera: {e}")))?;
    Ok(())
}

/// Runs the viewer (see `inkshade_viewer::run` in `lib.rs`).
pub(crate) fn run(opts: ViewerOptions) -> Result<(), ViewerError> {
    validate(&opts)?;
    let event_loop = EventLoop::<Wake>::with_user_event()
        .build()
        .map_err(|e| ViewerError::EventLoop(e.to_string()))?;
    let proxy = event_loop.create_proxy();
    let mut app = App {
        opts,
        proxy: Some(proxy),
        view: None,
        result: Ok(()),
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| ViewerError::EventLoop(e.to_string()))?;
    // Stop the workers before returning (joins the threads).
    app.view = None;
    app.result
}

struct App {
    opts: ViewerOptions,
    proxy: Option<EventLoopProxy<Wake>>,
    view: Option<Viewer>,
    result: Result<(), ViewerError>,
}

/// A message shown in the panel.
struct Message {
    error: bool,
    text: String,
    /// When it was posted: messages fade out after [`MESSAGE_SHOW`].
    at: Instant,
}

/// How long an info message shows at full strength (errors twice as long), then it fades
/// over [`MESSAGE_FADE`].
const MESSAGE_SHOW: Duration = Duration::from_secs(4);
const MESSAGE_FADE: Duration = Duration::from_secs(1);

impl Message {
    /// Opacity now, in `[0, 1]`: 1 while fresh, then fading to 0.
    fn alpha(&self, now: Instant) -> f32 {
        let show = if self.error {
            2 * MESSAGE_SHOW
        } else {
            MESSAGE_SHOW
        };
        let age = now.saturating_duration_since(self.at);
        if age <= show {
            1.0
        } else {
            1.0 - ((age - show).as_secs_f32() / MESSAGE_FADE.as_secs_f32()).min(1.0)
        }
    }
}

/// The name of the preset `style` equals, if any.
fn preset_named(style: &Style) -> Option<&'static str> {
    inkshade_core::style::PRESETS
        .iter()
        .find(|(name, _, _)| Style::load(name).is_ok_and(|p| &p == style))
        .map(|(name, _, _)| *name)
}

/// Smoke-test progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Smoke {
    /// Rendering view frames.
    Frames,
    /// The screenshot was requested; waiting for it.
    Shooting,
}

/// Everything that exists once the window does.
struct Viewer {
    gfx: Gfx,
    egui_ctx: egui::Context,
    egui_state: egui_winit::State,
    pipeline: Pipeline,
    panel: PanelState,
    show_panel: bool,
    style: Style,
    /// The last style that passed validation (what frames are rendered with).
    valid_style: Style,
    background: [f32; 4],
    orbit: Orbit,
    model: Option<ModelInfo>,
    /// A model arrived and is not framed yet (framing needs the view's size); `true` for the
    /// first model, whose framing becomes the home view.
    framing: Option<bool>,
    /// `--up`: an axis, or `auto` for each model's convention.
    up_choice: UpChoice,
    loading: Option<String>,
    /// Why the edited style is not valid (frames keep the last valid one).
    style_error: Option<String>,
    /// 3D view size in physical pixels, from the last layout.
    view_px: (u32, u32),
    seq: u64,
    /// The newest frame on screen (frames from two render workers can finish out of order).
    shown_seq: u64,
    in_flight: u32,
    /// [`MAX_IN_FLIGHT`] plus one per render worker after the first.
    max_in_flight: u32,
    dirty: bool,
    messages: Vec<Message>,
    stats: Stats,
    frames_done: u32,
    smoke: Option<Smoke>,
    smoke_done: bool,
    /// `--stats`: the window's messages also go to stderr.
    print_messages: bool,
    /// The "no room for the view" message was shown (once per run).
    no_room_said: bool,
    next_repaint: Option<Instant>,
    /// The view spins (`--spin`): always moving.
    spinning: bool,
    /// When the camera was last moved by input.
    moved: Option<Instant>,
    /// The last view frame sent was drawn at motion quality (a full one is owed).
    reduced_shown: bool,
}

impl ApplicationHandler<Wake> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.view.is_some() {
            return;
        }
        match Viewer::new(event_loop, &self.opts, self.proxy.take()) {
            Ok(v) => self.view = Some(v),
            Err(e) => {
                self.result = Err(e);
                event_loop.exit();
            }
        }
    }

    fn user_event(&mut self, _event_loop: &ActiveEventLoop, _event: Wake) {
        if let Some(v) = &self.view {
            v.gfx.window.request_redraw();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(v) = self.view.as_mut() else { return };
        let response = v.egui_state.on_window_event(&v.gfx.window, &event);
        // egui-winit asks for a repaint after every RedrawRequested; honouring that would
        // redraw the window in a loop and starve the render thread of CPU.
        let repaint = response.repaint && !matches!(event, WindowEvent::RedrawRequested);
        match event {
            WindowEvent::CloseRequested => {
                if v.smoke.is_some() {
                    self.result = Err(ViewerError::Smoke(
                        "the window was closed before the frames were rendered".into(),
                    ));
                }
                event_loop.exit();
            }
            WindowEvent::Resized(size) => {
                v.gfx.resize(size.width, size.height);
                v.gfx.window.request_redraw();
            }
            WindowEvent::RedrawRequested => match v.redraw(&self.opts) {
                Ok(true) => {}
                Ok(false) => event_loop.exit(),
                Err(e) => {
                    self.result = Err(e);
                    event_loop.exit();
                }
            },
            _ => {}
        }
        if repaint {
            v.gfx.window.request_redraw();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(v) = self.view.as_ref() else { return };
        match v.next_repaint {
            Some(t) if t <= Instant::now() => {
                v.gfx.window.request_redraw();
                event_loop.set_control_flow(ControlFlow::Wait);
            }
            Some(t) => event_loop.set_control_flow(ControlFlow::WaitUntil(t)),
            None => event_loop.set_control_flow(ControlFlow::Wait),
        }
    }
}

impl Viewer {
    fn new(
        event_loop: &ActiveEventLoop,
        opts: &ViewerOptions,
        proxy: Option<EventLoopProxy<Wake>>,
    ) -> Result<Viewer, ViewerError> {
        let attrs = Window::default_attributes()
            .with_title(format!("inkshade - {}", opts.model))
            .with_inner_size(PhysicalSize::new(opts.size.0, opts.size.1));
        let window = Arc::new(
            event_loop
                .create_window(attrs)
                .map_err(|e| ViewerError::Window(e.to_string()))?,
        );
        let gfx = Gfx::new(event_loop, window.clone(), opts.backend, opts.present)?;
        let egui_ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            egui_ctx.clone(),
            egui::ViewportId::ROOT,
            event_loop,
            Some(window.scale_factor() as f32),
            None,
            Some(gfx.max_texture_side()),
        );
        let pipeline = Pipeline::start(opts.backend, opts.renderers, move || {
            if let Some(p) = &proxy {
                // Fails only when the event loop is gone, and then nobody needs waking.
                let _ = p.send_event(Wake);
            }
        });
        pipeline.send(Job::Load(
            opts.model.clone(),
            Box::new(opts.load_options.clone()),
            opts.style.shading.smooth_shading,
        ));
        let mut v = Viewer {
            gfx,
            egui_ctx,
            egui_state,
            pipeline,
            panel: PanelState::new(
                &opts.model,
                opts.screenshot.as_deref(),
                opts.screenshot_size,
            ),
            show_panel: opts.panel,
            style: opts.style.clone(),
            valid_style: opts.style.clone(),
            style_error: None,
            background: opts.background,
            orbit: Orbit::new(opts.camera),
            model: None,
            framing: None,
            up_choice: opts.up,
            loading: Some(opts.model.clone()),
            view_px: (0, 0),
            seq: 0,
            shown_seq: 0,
            in_flight: 0,
            max_in_flight: MAX_IN_FLIGHT,
            dirty: true,
            messages: Vec::new(),
            stats: Stats::new(),
            frames_done: 0,
            smoke: opts.frames.map(|_| Smoke::Frames),
            print_messages: opts.stats,
            no_room_said: false,
            smoke_done: false,
            next_repaint: None,
            spinning: opts.spin,
            moved: None,
            reduced_shown: false,
        };
        v.info(format!("window: {}", v.gfx.adapter));
        window.request_redraw();
        Ok(v)
    }

    fn info(&mut self, text: String) {
        if self.print_messages {
            eprintln!("inkshade view: {text}");
        }
        self.push(false, text);
    }

    fn error(&mut self, text: String) {
        eprintln!("inkshade view: {text}");
        self.push(true, text);
    }

    fn push(&mut self, error: bool, text: String) {
        self.messages.push(Message {
            error,
            text,
            at: Instant::now(),
        });
        if self.messages.len() > MAX_MESSAGES {
            self.messages.remove(0);
        }
    }

    /// A failure that ends smoke mode, and is only shown otherwise.
    fn fail(&mut self, text: String) -> Result<(), ViewerError> {
        self.error(text.clone());
        if self.smoke.is_some() {
            Err(ViewerError::Smoke(text))
        } else {
            Ok(())
        }
    }

    /// Handles what the pipeline reported.
    fn drain_events(&mut self) -> Result<(), ViewerError> {
        while let Ok(event) = self.pipeline.events.try_recv() {
            match event {
                Event::Ready { adapter, workers } => {
                    self.max_in_flight = MAX_IN_FLIGHT + workers.saturating_sub(1);
                    self.stats.workers = workers;
                    let split = if workers > 1 {
                        format!("; {workers} devices drawing alternate frames")
                    } else {
                        String::new()
                    };
                    self.info(format!("renderer: {adapter}{split}"));
                }
                Event::Notice(text) => self.info(text),
                Event::Fatal(e) => self.fail(format!("the renderer cannot start: {e}"))?,
                Event::ModelLoaded(info) => {
                    self.loading = None;
                    for w in &info.warnings {
                        self.push(false, format!("warning: {}: {w}", info.spec));
                    }
                    self.info(format!(
                        "{}: {} triangles, {} vertices, ready in {:.0} ms",
                        info.spec,
                        info.triangles,
                        info.vertices,
                        info.load_time.as_secs_f64() * 1e3
                    ));
                    self.gfx
                        .window
                        .set_title(&format!("inkshade - {}", info.spec));
                    self.panel.model_path = info.spec.clone();
                    let up = match self.up_choice {
                        UpChoice::Axis(a) => a,
                        _ => info.auto_up.axis,
                    };
                    self.orbit.set_up(up);
                    // A new model keeps the angles and is framed at its first frame; the
                    // first one's framing is the home view.
                    self.framing = Some(self.model.is_none());
                    self.model = Some(info);
                    self.dirty = true;
                }
                Event::ModelFailed(e) => {
                    self.loading = None;
                    self.fail(e)?;
                }
                Event::Frame(result) => {
                    self.in_flight = self.in_flight.saturating_sub(1);
                    match result {
                        Ok(mut done) => {
                            if let Some(image) = done.image.take() {
                                self.frames_done += 1;
                                // An older frame than the one shown (the other worker was
                                // faster) is dropped, and not counted as shown.
                                if done.seq > self.shown_seq {
                                    self.shown_seq = done.seq;
                                    self.stats.frame(done.info);
                                    self.gfx.presenter.upload_view(image);
                                } else {
                                    self.stats.dropped();
                                }
                            } else {
                                self.stats.frame(done.info);
                            }
                            if let Some(path) = &done.saved {
                                self.info(format!("saved {}", path.display()));
                                if self.smoke == Some(Smoke::Shooting) {
                                    self.smoke_done = true;
                                }
                            }
                        }
                        Err((_, e)) => self.fail(format!("frame: {e}"))?,
                    }
                }
            }
        }
        Ok(())
    }

    /// One window frame. `Ok(false)` ends the viewer (smoke mode done).
    fn redraw(&mut self, opts: &ViewerOptions) -> Result<bool, ViewerError> {
        let t0 = Instant::now();
        self.drain_events()?;
        if self.smoke_done {
            if opts.stats
                && let Some(s) = self.stats.finish(Instant::now())
            {
                eprintln!("{}", s.line());
            }
            return Ok(false);
        }
        let raw = self.egui_state.take_egui_input(&self.gfx.window);
        let ctx = self.egui_ctx.clone();
        let mut actions = Actions::default();
        let mut changed = false;
        let output = ctx.run_ui(raw, |ui| self.ui(ui, &mut actions, &mut changed));
        let egui::FullOutput {
            platform_output,
            textures_delta,
            shapes,
            pixels_per_point,
            viewport_output,
        } = output;
        self.egui_state
            .handle_platform_output(&self.gfx.window, platform_output);
        if let Err(e) = self
            .gfx
            .paint(&ctx, shapes, textures_delta, pixels_per_point)
        {
            self.error(e);
        }
        if changed {
            self.style_changed();
        }
        self.handle(actions, opts);
        self.request_frames(opts);

        let now = Instant::now();
        self.stats.ui(now - t0);
        if let Some(s) = self.stats.tick(now)
            && opts.stats
        {
            eprintln!("{}", s.line());
        }
        let delay = viewport_output
            .get(&egui::ViewportId::ROOT)
            .map_or(Duration::MAX, |v| v.repaint_delay);
        let mut next = if delay.is_zero() {
            self.gfx.window.request_redraw();
            None
        } else {
            now.checked_add(delay.min(Duration::from_secs(3600)))
        };
        // A motion-quality frame is on screen: wake up when the motion ends to replace it.
        if self.reduced_shown
            && let Some(end) = self.moved.and_then(|t| t.checked_add(MOTION_HOLD))
        {
            next = Some(next.map_or(end, |n| n.min(end)));
        }
        self.next_repaint = next;
        Ok(true)
    }

    /// The panel or camera changed: keep the style if it is valid, else say why not.
    fn style_changed(&mut self) {
        self.dirty = true;
        match self.style.validate() {
            Ok(()) => {
                self.valid_style = self.style.clone();
                self.style_error = None;
            }
            Err(e) => self.style_error = Some(e.to_string()),
        }
    }

    /// Sends view frames while fewer than `max_in_flight` are in the pipeline and something
    /// changed (or the view spins, or smoke mode wants more frames).
    fn request_frames(&mut self, opts: &ViewerOptions) {
        if self.model.is_none() {
            return;
        }
        let (mut w, mut h) = self.view_px;
        let smoking = self.smoke == Some(Smoke::Frames);
        if w == 0 || h == 0 {
            if !self.no_room_said {
                self.no_room_said = true;
                self.info(
                    "the side panel leaves no room for the 3D view: widen the window or press \
                     Tab to hide the panel"
                        .to_owned(),
                );
            }
            if !smoking {
                return;
            }
            // Smoke mode must still end: its frames are drawn at 1x1 and the screenshot at
            // its own size.
            (w, h) = (w.max(1), h.max(1));
        }
        if self.reduced_shown && !self.moving(Instant::now()) {
            // The camera stopped: redraw at full quality.
            self.dirty = true;
        }
        let want = opts.frames.unwrap_or(0);
        let continuous = opts.spin || smoking;
        while self.in_flight < self.max_in_flight && (self.dirty || continuous) {
            if smoking && self.frames_done + self.in_flight >= want {
                break;
            }
            if opts.spin {
                self.orbit.spin(SPIN_DEG);
            }
            self.send_frame(w, h, Purpose::View);
            self.dirty = false;
            if !continuous {
                break;
            }
        }
        if smoking && self.frames_done >= want && self.in_flight == 0 {
            match &opts.screenshot {
                Some(path) => {
                    let (sw, sh) = opts.screenshot_size.unwrap_or((w, h));
                    self.send_frame(sw, sh, Purpose::Screenshot(path.clone()));
                    self.smoke = Some(Smoke::Shooting);
                }
                None => {
                    self.smoke_done = true;
                    self.gfx.window.request_redraw();
                }
            }
        }
    }

    fn send_frame(&mut self, width: u32, height: u32, purpose: Purpose) {
        if let (Some(home), Some(m)) = (self.framing, &self.model)
            && self.view_px.0 > 0
            && self.view_px.1 > 0
        {
            let (w, h) = self.view_px;
            self.orbit
                .fix_framing(&m.frame_points, m.bounds, w, h, home);
            self.framing = None;
        }
        self.seq += 1;
        let mut style = self.valid_style.clone();
        if purpose == Purpose::View {
            let fast = self.panel.fast_motion && self.moving(Instant::now());
            if fast {
                style.shading.aa = motion_aa(style.shading.aa);
            }
            self.reduced_shown = fast && style.shading.aa != self.valid_style.shading.aa;
        }
        let req = FrameRequest {
            seq: self.seq,
            orbit: self.orbit,
            width,
            height,
            style,
            background: self.background,
            purpose,
        };
        if self.pipeline.send(Job::Frame(Box::new(req))) {
            self.in_flight += 1;
        } else {
            self.error("the render pipeline has stopped".into());
        }
    }

    /// Whether the camera is moving: spinning, or moved in the last [`MOTION_HOLD`].
    fn moving(&self, now: Instant) -> bool {
        self.spinning
            || self
                .moved
                .is_some_and(|t| now.duration_since(t) < MOTION_HOLD)
    }

    /// The size a screenshot is taken at.
    fn shot_size(&self) -> (u32, u32) {
        if self.panel.shot_custom {
            self.panel.shot_size
        } else {
            self.view_px
        }
    }

    fn handle(&mut self, a: Actions, opts: &ViewerOptions) {
        if a.frame_all {
            if let Some(m) = &self.model {
                let (w, h) = (self.view_px.0.max(1), self.view_px.1.max(1));
                self.orbit.frame_all(&m.frame_points, m.bounds, w, h);
            }
            self.dirty = true;
        }
        if a.reset {
            self.orbit.reset();
            self.dirty = true;
        }
        if a.save_style {
            let path = PathBuf::from(self.panel.style_path.trim());
            match write_atomic(&path, self.valid_style.to_toml().as_bytes()) {
                Ok(()) => self.info(format!("saved style {}", path.display())),
                Err(e) => self.error(format!("cannot save the style: {e}")),
            }
        }
        if a.load_style {
            let name = self.panel.style_path.trim().to_owned();
            match Style::load(&name) {
                Ok(s) => {
                    self.style = s.clone();
                    self.valid_style = s;
                    self.style_error = None;
                    self.dirty = true;
                    self.info(format!("loaded style {name}"));
                }
                Err(e) => self.error(format!("cannot load the style: {e}")),
            }
        }
        if a.screenshot {
            let (w, h) = self.shot_size();
            let path = PathBuf::from(self.panel.shot_path.trim());
            if self.model.is_none() {
                self.error("no model is loaded, so there is nothing to save".into());
            } else if w == 0 || h == 0 {
                self.error("the view has no size yet".into());
            } else {
                self.send_frame(w, h, Purpose::Screenshot(path));
            }
        }
        if a.command {
            self.make_command(opts);
        }
        if a.load_model {
            let spec = self.panel.model_path.trim().to_owned();
            if spec.is_empty() {
                self.error("give a model file or a built-in name to load".into());
            } else {
                self.loading = Some(spec.clone());
                self.pipeline.send(Job::Load(
                    spec,
                    Box::new(opts.load_options.clone()),
                    self.valid_style.shading.smooth_shading,
                ));
            }
        }
    }

    /// Shows, prints and copies the reproducing command; writes the style file only when the
    /// panel asks, and says where (a preset style needs no file).
    fn make_command(&mut self, opts: &ViewerOptions) {
        let style_path = PathBuf::from(self.panel.style_path.trim());
        let preset = preset_named(&self.valid_style);
        let mut wrote = None;
        if preset.is_none() && self.panel.command_saves_style {
            if let Err(e) = write_atomic(&style_path, self.valid_style.to_toml().as_bytes()) {
                self.error(format!("cannot save the style for the command: {e}"));
                return;
            }
            wrote = Some(style_path.clone());
        }
        let model = self
            .model
            .as_ref()
            .map_or(opts.model.as_str(), |m| m.spec.as_str());
        let style_arg = preset.map_or_else(|| style_path.clone(), PathBuf::from);
        let cmd = render_command(&CommandSpec {
            model,
            style_path: &style_arg,
            camera: &self.orbit.params,
            size: self.shot_size(),
            background: self.background,
            backend: opts.backend,
            output: Path::new(self.panel.shot_path.trim()),
        });
        println!("{cmd}");
        self.egui_ctx.copy_text(cmd.clone());
        self.panel.command = cmd;
        let file = match (preset, wrote) {
            (Some(name), _) => format!("the style is the `{name}` preset, so no file is needed"),
            (None, Some(p)) => format!("wrote the style to {}", p.display()),
            (None, None) => format!(
                "the command reads the style from {}: tick \"and save the style file\" or \
                 press Save style to write it",
                style_path.display()
            ),
        };
        if self.orbit.has_viewer_only_state() {
            self.info(format!(
                "command copied; {file}. note: `inkshade render` has no flag for the viewer's \
                 orthographic zoom; press F to frame the model for an exact match"
            ));
        } else {
            self.info(format!("command copied to the clipboard; {file}"));
        }
    }

    /// The egui frame: keys, dropped files, panel, 3D view.
    fn ui(&mut self, ui: &mut egui::Ui, actions: &mut Actions, changed: &mut bool) {
        let ctx = ui.ctx().clone();
        if !ctx.egui_wants_keyboard_input() {
            ctx.input(|i| {
                actions.frame_all |= i.key_pressed(egui::Key::F);
                actions.reset |= i.key_pressed(egui::Key::R);
                if i.key_pressed(egui::Key::Tab) {
                    self.show_panel = !self.show_panel;
                }
            });
        }
        let dropped: Option<PathBuf> =
            ctx.input(|i| i.raw.dropped_files.first().map(|f| f.path().to_path_buf()));
        if let Some(p) = dropped {
            self.panel.model_path = p.to_string_lossy().into_owned();
            actions.load_model = true;
        }
        let hovering = ctx.input(|i| !i.raw.hovered_files.is_empty());
        if self.show_panel {
            // The panel's fill is the surface's clear colour (see `Gfx::paint`), not a
            // rectangle: egui's shader is costly per pixel on a software rasterizer.
            let frame = egui::Frame::side_top_panel(ui.style()).fill(egui::Color32::TRANSPARENT);
            egui::Panel::left("inkshade-panel")
                .frame(frame)
                .resizable(true)
                .default_size(330.0)
                .show(ui, |ui| {
                    ui.heading("inkshade");
                    let (c, a) = panel_ui(
                        ui,
                        &mut self.style,
                        &mut self.background,
                        &mut self.orbit,
                        &mut self.panel,
                    );
                    *changed |= c;
                    actions.save_style |= a.save_style;
                    actions.load_style |= a.load_style;
                    actions.screenshot |= a.screenshot;
                    actions.command |= a.command;
                    actions.load_model |= a.load_model;
                    actions.frame_all |= a.frame_all;
                    actions.reset |= a.reset;
                });
        }
        egui::CentralPanel::no_frame().show(ui, |ui| self.view_ui(ui, changed, hovering));
    }

    /// The 3D view with camera input and the overlay.
    fn view_ui(&mut self, ui: &mut egui::Ui, changed: &mut bool, hovering: bool) {
        let rect = ui.available_rect_before_wrap();
        let ppp = ui.ctx().pixels_per_point();
        self.view_px = (
            (rect.width() * ppp).round().max(0.0) as u32,
            (rect.height() * ppp).round().max(0.0) as u32,
        );
        let resp = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        if self.gfx.presenter.has_view() {
            painter.add(egui_wgpu::Callback::new_paint_callback(
                rect,
                crate::present::ViewCallback,
            ));
        } else {
            painter.rect_filled(rect, 0.0, egui::Color32::from_gray(40));
        }
        if let Some(bounds) = self.model.as_ref().map(|m| m.bounds) {
            let cam: Camera =
                self.orbit
                    .camera(bounds, self.view_px.0.max(1), self.view_px.1.max(1));
            let d = resp.drag_delta() * ppp;
            if d != egui::Vec2::ZERO {
                if resp.dragged_by(egui::PointerButton::Primary) {
                    self.orbit.orbit(d.x, d.y);
                    *changed = true;
                    self.moved = Some(Instant::now());
                } else if resp.dragged_by(egui::PointerButton::Secondary)
                    || resp.dragged_by(egui::PointerButton::Middle)
                {
                    self.orbit
                        .pan_by(d.x, d.y, self.view_px.0.max(1), self.view_px.1.max(1));
                    *changed = true;
                    self.moved = Some(Instant::now());
                }
            }
            if resp.hovered() {
                let scroll = ui.input(|i| i.smooth_scroll_delta.y);
                if scroll != 0.0 {
                    self.orbit.zoom(scroll / 50.0, &cam);
                    *changed = true;
                    self.moved = Some(Instant::now());
                }
            }
        }
        self.overlay(&painter, rect, hovering);
    }

    fn overlay(&self, painter: &egui::Painter, rect: egui::Rect, hovering: bool) {
        let s = &self.stats.summary;
        let mut text = format!(
            "{}\n{} triangles   {} line edges   {} strokes",
            crate::stats::Summary::overlay_line(&self.stats),
            s.last.triangles,
            s.last.line_edges,
            s.last.strokes
        );
        if let Some(l) = &self.loading {
            text.push_str(&format!("\nloading {l} ..."));
        }
        let pad = egui::vec2(6.0, 6.0);
        let font = egui::FontId::monospace(12.0);
        let galley = painter.layout_no_wrap(text, font.clone(), egui::Color32::WHITE);
        let pos = rect.min + pad;
        painter.rect_filled(
            egui::Rect::from_min_size(pos, galley.size()).expand(4.0),
            3.0,
            egui::Color32::from_black_alpha(150),
        );
        painter.galley(pos, galley, egui::Color32::WHITE);

        // The newest message only, one strip at the bottom, fading out; a style error stays
        // while it lasts (with --stats every message also goes to stderr).
        let now = Instant::now();
        let style_error = self
            .style_error
            .as_ref()
            .map(|e| (true, format!("style not applied: {e}"), 1.0));
        let newest = self
            .messages
            .last()
            .map(|m| (m.error, m.text.clone(), m.alpha(now)))
            .filter(|m| m.2 > 0.0);
        if let Some((error, text, alpha)) = style_error.or(newest) {
            let color = if error {
                egui::Color32::from_rgb(255, 120, 110)
            } else {
                egui::Color32::from_gray(230)
            }
            .gamma_multiply(alpha);
            let galley = painter.layout(text, font, color, rect.width() - 20.0);
            let p = egui::pos2(rect.min.x + pad.x, rect.max.y - pad.y - galley.size().y);
            painter.rect_filled(
                egui::Rect::from_min_size(p, galley.size()).expand(3.0),
                3.0,
                egui::Color32::from_black_alpha((150.0 * alpha) as u8),
            );
            painter.galley(p, galley, color);
            if alpha > 0.0 {
                painter
                    .ctx()
                    .request_repaint_after(Duration::from_millis(50));
            }
        }
        if hovering {
            painter.rect_filled(rect, 0.0, egui::Color32::from_black_alpha(100));
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "drop a model file to load it",
                egui::FontId::proportional(22.0),
                egui::Color32::WHITE,
            );
        }
    }
}
