//! `inkshade render` with several models: load in parallel, render on one GPU device, report
//! every failure at the end without stopping at the first.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use inkshade_core::topology::PrepareOptions;
use rayon::prelude::*;

use super::{RenderCmd, is_glob};
use crate::model::{DEFAULT_MODEL, load_model};
use crate::scene::Scene;
use crate::{gpu, output};

/// Expands globs; other arguments pass through unchanged.
fn expand(models: &[String]) -> Result<Vec<String>> {
    let mut out = Vec::new();
    for m in models {
        if is_glob(m) {
            let paths = glob::glob(m).with_context(|| format!("`{m}` is not a valid glob"))?;
            let mut found: Vec<String> = paths
                .filter_map(|p| p.ok())
                .filter(|p| p.is_file())
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            if found.is_empty() {
                bail!("`{m}` matches no files");
            }
            found.sort();
            out.extend(found);
        } else {
            out.push(m.clone());
        }
    }
    if out.is_empty() {
        out.push(DEFAULT_MODEL.to_owned());
    }
    Ok(out)
}

/// `DIR/NAME.png` for each model, unique even when two models share a file stem, also when
/// the stems differ only in case (`Bunny.obj` and `bunny.ply` would be one file on a
/// case-insensitive file system): the second gets its extension added (`bunny_ply.png`), then
/// a number. Returns the names and, for each renamed one, a line for the log.
fn output_names(dir: &Path, specs: &[String]) -> (Vec<PathBuf>, Vec<String>) {
    let mut used = HashSet::new();
    let mut renamed = Vec::new();
    let names = specs
        .iter()
        .map(|s| {
            let stem = super::output_stem(s);
            let mut name = stem.clone();
            if !used.insert(name.to_lowercase()) {
                let ext = Path::new(s)
                    .extension()
                    .map(|e| e.to_string_lossy().into_owned())
                    .unwrap_or_default();
                name = if ext.is_empty() {
                    format!("{stem}_2")
                } else {
                    format!("{stem}_{ext}")
                };
                let mut k = 2;
                while !used.insert(name.to_lowercase()) {
                    k += 1;
                    name = if ext.is_empty() {
                        format!("{stem}_{k}")
                    } else {
                        format!("{stem}_{ext}_{k}")
                    };
                }
                renamed.push(format!(
                    "{s} -> {name}.png (another model of the batch is named {stem})"
                ));
            }
            dir.join(format!("{name}.png"))
        })
        .collect();
    (names, renamed)
}

/// Runs a batch render.
pub fn run(cmd: &RenderCmd) -> Result<()> {
    let start = Instant::now();
    let specs = expand(&cmd.models)?;
    let dir = cmd.output.clone().unwrap_or_else(|| PathBuf::from("."));
    if dir
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        && !dir.is_dir()
    {
        bail!(
            "{} models need an output folder: write -o DIR/ (with the trailing slash)",
            specs.len()
        );
    }
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("{}: cannot create the output folder", dir.display()))?;
    let style = cmd.render.style()?;
    let view = cmd.render.view()?;
    super::warn_unused(cmd, &style, false);
    let (outputs, renamed) = output_names(&dir, &specs);
    if !cmd.quiet {
        for r in &renamed {
            eprintln!("note: {r}");
        }
    }
    let mut renderer = gpu::start(cmd.render.backend)?;

    let bar = if cmd.quiet {
        ProgressBar::hidden()
    } else {
        let b =
            ProgressBar::with_draw_target(Some(specs.len() as u64), ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} models  {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b
    };
    // Loading and topology run on every core; the one GPU device renders as models arrive, and
    // PNG encoding goes back to the pool. The channel is unbounded on purpose: a loader blocked
    // on a full channel would hold a rayon worker, and the rendering thread's own parallel work
    // (upload, lines) waits for those workers, which would deadlock.
    let (tx, rx) = std::sync::mpsc::channel();
    let texture = cmd.render.texture.clone();
    let mut failures: Vec<(String, String)> = Vec::new();
    let mut written = 0usize;
    std::thread::scope(|s| {
        let specs_ref = &specs;
        let style_ref = &style;
        s.spawn(move || {
            specs_ref
                .par_iter()
                .enumerate()
                .for_each_with(tx, |tx, (i, spec)| {
                    if crate::signals::interrupted() {
                        return;
                    }
                    let model = load_model(spec, texture.as_deref(), &PrepareOptions::default())
                        .and_then(|mut m| {
                            m.print_texture_warning();
                            m.apply_style(style_ref)?;
                            Ok(m)
                        });
                    let _ = tx.send((i, model));
                });
        });
        rayon::in_place_scope(|pool| {
            for (i, model) in rx.iter() {
                if crate::signals::interrupted() {
                    break;
                }
                let spec = &specs[i];
                bar.set_message(spec.clone());
                let result = model.and_then(|model| {
                    let mut scene = Scene::new(model, &mut renderer)?;
                    Ok(scene.frame(&mut renderer, &style, &view)?.image)
                });
                match result {
                    Ok(image) => {
                        let path = outputs[i].clone();
                        let bar = bar.clone();
                        let spec = spec.clone();
                        pool.spawn(move |_| {
                            if let Err(e) =
                                output::write_png(&path, image.width, image.height, &image.rgba8)
                            {
                                bar.println(format!("error: {spec}: {e:#}"));
                            }
                            bar.inc(1);
                        });
                        written += 1;
                    }
                    Err(e) => {
                        bar.inc(1);
                        failures.push((spec.clone(), format!("{e:#}")));
                    }
                }
            }
        });
    });
    bar.finish_and_clear();
    if crate::signals::interrupted() {
        bail!("interrupted after {written} of {} models", specs.len());
    }
    let missing: Vec<&PathBuf> = outputs
        .iter()
        .enumerate()
        .filter(|(i, p)| !failures.iter().any(|f| f.0 == specs[*i]) && !p.exists())
        .map(|(_, p)| p)
        .collect();
    for p in &missing {
        failures.push((
            p.display().to_string(),
            "the image could not be written".into(),
        ));
    }
    let ok = written - missing.len().min(written);
    if !cmd.quiet {
        eprintln!(
            "rendered {ok} of {} models into {} in {:.2} s",
            specs.len(),
            dir.display(),
            start.elapsed().as_secs_f64()
        );
    }
    if !failures.is_empty() {
        eprintln!("{} failed:", failures.len());
        for (spec, e) in &failures {
            // Load errors already start with the file's path.
            if e.starts_with(spec.as_str()) {
                eprintln!("  {e}");
            } else {
                eprintln!("  {spec}: {e}");
            }
        }
        bail!("{} of {} models failed", failures.len(), specs.len());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn output_names_are_unique() {
        let specs = [
            "a/bunny.obj",
            "b/bunny.ply",
            "sphere:32",
            "c/bunny.obj",
            "d/BUNNY.obj",
            "e/Bunny_ply.ply",
        ]
        .map(String::from);
        let (names, renamed) = output_names(Path::new("out"), &specs);
        let set: HashSet<_> = names
            .iter()
            .map(|p| p.to_string_lossy().to_lowercase())
            .collect();
        assert_eq!(
            set.len(),
            specs.len(),
            "unique also without case: {names:?}"
        );
        assert_eq!(names[0], Path::new("out/bunny.png"));
        assert_eq!(names[1], Path::new("out/bunny_ply.png"));
        assert_eq!(names[2], Path::new("out/sphere_32.png"));
        // Every renamed model is reported, naming the model and its file.
        assert_eq!(renamed.len(), 4, "{renamed:?}");
        assert!(
            renamed[0].starts_with("b/bunny.ply -> bunny_ply.png"),
            "{renamed:?}"
        );
    }
}
