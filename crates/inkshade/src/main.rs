//! `inkshade`: a cartoon renderer. Toon shading and stylized ink lines for 3D models.

mod info;
mod model;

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
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print what a model holds: counts, bounds, topology (welded vertices, components,
    /// boundary and non-manifold edges), and the load time.
    Info(info::InfoArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Info(args) => info::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
