//! `inkshade`: a cartoon renderer. Toon shading and stylized ink lines for 3D models.

mod args;
mod bench;
mod caption;
mod compare;
mod gpu;
mod info;
mod malloc;
mod model;
mod output;
mod render;
mod render_args;
mod scene;
mod signals;
mod styles;
mod svg_out;
mod turntable;
mod view;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Cartoon rendering of 3D models: toon shading and stylized ink lines, after Al-Rousan et al.,
/// "Stylized Line Drawing and Shading Effects for Cartoon Rendering".
///
/// MODEL is a file (.obj, .ply, .stl, .gltf, .glb) or a built-in model: sphere, torus, cube,
/// cube-unwelded, knot, blob (with an optional resolution, e.g. `sphere:128`).
#[derive(Parser, Debug)]
#[command(name = "inkshade", version, about, long_about)]
struct Cli {
    /// Replace existing read-only output files (without it they are refused, as `cp` does).
    #[arg(long, global = true, display_order = 1000)]
    force: bool,
    #[command(flatten)]
    limits: model::LoadLimits,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print what a model holds: counts, bounds, topology (welded vertices, components,
    /// boundary and non-manifold edges), and the load time.
    Info(info::InfoArgs),
    /// Render a model to an image with toon or Phong shading and optional stylized lines.
    Render(Box<render::RenderCmd>),
    /// The paper's comparison figure: Phong, toon, and toon with stylized lines, side by side.
    Compare(Box<compare::CompareArgs>),
    /// Render the model spinning about its vertical axis to a GIF, an animated PNG or frames.
    Turntable(Box<turntable::TurntableArgs>),
    /// Open the interactive viewer: orbit, tune every parameter live, save styles and
    /// screenshots.
    View(Box<view::ViewCmd>),
    /// Time each stage (load, topology, upload, render, readback, PNG, lines) on real models.
    Bench(bench::BenchArgs),
    /// List the built-in style presets, or print one as TOML.
    Styles(styles::StylesArgs),
}

fn main() -> ExitCode {
    malloc::keep_freed_memory();
    // Before clap, so that `--help | head` also ends quietly; the viewer keeps SIGPIPE ignored.
    let is_view = std::env::args_os().nth(1).is_some_and(|a| a == "view");
    if !is_view {
        signals::quiet_broken_pipe();
    }
    signals::install();
    let cli = Cli::parse();
    output::set_force(cli.force);
    model::set_load_options(cli.limits.options());
    let result = match &cli.command {
        Command::Info(args) => info::run(args),
        Command::Render(cmd) if cmd.is_batch() => render::batch::run(cmd),
        Command::Render(cmd) => render::single::run(cmd),
        Command::Bench(args) => bench::run(args),
        Command::Compare(args) => compare::run(args),
        Command::Turntable(args) => turntable::run(args),
        Command::View(cmd) => view::run(cmd),
        Command::Styles(args) => styles::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(_) if signals::interrupted() => {
            eprintln!("interrupted; outputs not finished were not written");
            ExitCode::from(signals::EXIT_INTERRUPTED)
        }
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
