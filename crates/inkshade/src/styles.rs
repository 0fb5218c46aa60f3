//! `inkshade styles`: list the built-in presets and print one as TOML.

use anyhow::Result;
use clap::{Args, Subcommand};
use inkshade_core::style::{PRESETS, preset, preset_names};

/// Arguments of `inkshade styles`.
#[derive(Args, Debug)]
pub struct StylesArgs {
    #[command(subcommand)]
    pub action: Option<StylesAction>,
}

/// What `inkshade styles` does.
#[derive(Subcommand, Debug)]
pub enum StylesAction {
    /// List the presets (the default action).
    List,
    /// Print a preset's TOML, to copy into a style file and edit.
    Show {
        /// The preset's name.
        name: String,
    },
}

/// Runs `inkshade styles`.
pub fn run(args: &StylesArgs) -> Result<()> {
    match &args.action {
        None | Some(StylesAction::List) => {
            for (name, about, _) in PRESETS {
                println!("{name:<10} {about}");
            }
            println!();
            println!("Use one with `--style NAME`; print it with `inkshade styles show NAME`.");
        }
        Some(StylesAction::Show { name }) => match preset(name) {
            Some(text) => print!("{text}"),
            None => anyhow::bail!(
                "unknown preset `{name}`; the presets are {}",
                preset_names()
            ),
        },
    }
    Ok(())
}
