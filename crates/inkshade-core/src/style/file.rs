//! Style files: TOML in and out, and the built-in presets (the `style` feature).

use super::Style;
use crate::params::ParamError;

/// The built-in presets: name, one-line description, TOML text.
///
/// Each is a style file, so `inkshade styles show NAME` can print it for users to copy.
pub const PRESETS: [(&str, &str, &str); 8] = [
    (
        "default",
        "toon shading, phong highlight, silhouette and boundary lines",
        include_str!("../presets/default.toml"),
    ),
    (
        "paper",
        "the paper's model exactly: 2 tones plus highlight, per pixel, no AA extras",
        include_str!("../presets/paper.toml"),
    ),
    (
        "bands3",
        "three tones (shadow, half-tone, lit) plus highlight and lines",
        include_str!("../presets/bands3.toml"),
    ),
    (
        "ink",
        "black-and-white manga: white fill, one black shadow band, bold lines",
        include_str!("../presets/ink.toml"),
    ),
    (
        "gooch",
        "warm-to-cool tones after Gooch et al., thin dark lines",
        include_str!("../presets/gooch.toml"),
    ),
    (
        "rim",
        "two tones plus a rim light near the silhouette",
        include_str!("../presets/rim.toml"),
    ),
    (
        "technical",
        "line sets: bold outlines, thin constant creases, hidden lines dashed grey",
        include_str!("../presets/technical.toml"),
    ),
    (
        "sketch",
        "line sets: tapered pencil strokes over a soft grey tone",
        include_str!("../presets/sketch.toml"),
    ),
];

/// A style could not be read.
#[derive(Debug, thiserror::Error)]
pub enum StyleError {
    /// The name is neither a preset nor an existing file.
    #[error("unknown style `{0}`: it is not a preset ({list}) and no such file exists", list = preset_names())]
    Unknown(String),
    /// The TOML is malformed or has an unknown key or a bad value type. The message names the
    /// line.
    #[error("{source_name}: {message}")]
    Parse {
        /// The file or preset name.
        source_name: String,
        /// toml's message, with the line, column and the offending text.
        message: String,
    },
    /// A value is out of range.
    #[error("{source_name}: {error}")]
    Invalid {
        /// The file or preset name.
        source_name: String,
        /// Which value, and its allowed range.
        #[source]
        error: ParamError,
    },
    /// The file could not be read.
    #[error("{path}: cannot read the style file: {source}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

/// The preset names, comma-separated.
pub fn preset_names() -> String {
    PRESETS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
}

impl Style {
    /// Parses a style from TOML text; `source_name` names it in messages.
    ///
    /// # Errors
    /// [`StyleError::Parse`] for malformed TOML or unknown keys (with the line), and
    /// [`StyleError::Invalid`] for values out of range.
    pub fn from_toml(text: &str, source_name: &str) -> Result<Style, StyleError> {
        Self::parse(text, source_name, true)
    }

    /// [`Style::from_toml`], quoting the offending line in messages only when `quote` is set
    /// (see [`Style::load`] for when a file is quoted).
    fn parse(text: &str, source_name: &str, quote: bool) -> Result<Style, StyleError> {
        let style: Style = toml::from_str(text).map_err(|e| StyleError::Parse {
            source_name: source_name.to_owned(),
            message: describe_toml_error(&e, text, quote),
        })?;
        style.validate().map_err(|error| StyleError::Invalid {
            source_name: source_name.to_owned(),
            error,
        })?;
        Ok(style)
    }

    /// A preset by name, or a TOML file by path (a preset name wins unless the path exists and
    /// has a `.toml` extension or a path separator).
    ///
    /// # Errors
    /// [`StyleError`] for an unknown name, an unreadable file, or a bad file.
    pub fn load(name_or_path: &str) -> Result<Style, StyleError> {
        let path = std::path::Path::new(name_or_path);
        let looks_like_path = name_or_path.contains(['/', '\\']) || name_or_path.ends_with(".toml");
        if !looks_like_path && let Some(text) = preset(name_or_path) {
            return Style::from_toml(text, &format!("preset `{name_or_path}`"));
        }
        if looks_like_path || path.exists() {
            let text = read_style_file(path).map_err(|source| StyleError::Io {
                path: name_or_path.to_owned(),
                source,
            })?;
            // A file named like a style is quoted in messages; any other file (`--style
            // /etc/shadow`) is described by line and column only, so that a mistyped path can
            // never print another file's contents.
            let quote = path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
            return Style::parse(&text, name_or_path, quote);
        }
        Err(StyleError::Unknown(name_or_path.to_owned()))
    }

    /// The style as TOML, in the format [`Style::from_toml`] reads.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# cannot serialize: {e}\n"))
    }
}

/// The largest style file read: styles are a few kilobytes; anything bigger is not one.
pub const MAX_STYLE_BYTES: u64 = 1 << 20;

/// Reads a style file: only a regular file (after following symlinks) of at most
/// [`MAX_STYLE_BYTES`], in UTF-8. A FIFO or a device (`/dev/zero`) is refused before it is
/// opened, so it can neither block nor fill memory, and a file that is not UTF-8 text is refused
/// without quoting any of it.
fn read_style_file(path: &std::path::Path) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind, Read as _};
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a folder"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(Error::new(
            ErrorKind::InvalidInput,
            format!(
                "it is {what}; give a TOML style file (`inkshade styles show default` prints one)"
            ),
        ));
    }
    if meta.len() > MAX_STYLE_BYTES {
        return Err(Error::new(
            ErrorKind::InvalidData,
            format!(
                "it is larger than {} KiB, so it is not a style file; give a TOML style file",
                MAX_STYLE_BYTES / 1024
            ),
        ));
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)?
        .take(MAX_STYLE_BYTES + 1)
        .read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_STYLE_BYTES {
        return Err(Error::new(
            ErrorKind::InvalidData,
            "it grew past the style file limit while being read; give a TOML style file",
        ));
    }
    String::from_utf8(bytes).map_err(|_| {
        Error::new(
            ErrorKind::InvalidData,
            "it is not UTF-8 text, so it is not a TOML style file; give a TOML style file \
             (`inkshade styles show default` prints one)",
        )
    })
}

/// toml's error as one message: the line and column, what is wrong, and (when `quote`) the
/// offending line, cut and escaped by [`crate::io::display_name`].
fn describe_toml_error(e: &toml::de::Error, text: &str, quote: bool) -> String {
    let what = e.message().trim_end();
    let Some(span) = e.span() else {
        return what.to_owned();
    };
    let at = span.start.min(text.len());
    let at = (0..=at)
        .rev()
        .find(|&i| text.is_char_boundary(i))
        .unwrap_or(0);
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line_no = text[..at].matches('\n').count() + 1;
    let column = text[line_start..at].chars().count() + 1;
    let line = text[line_start..].lines().next().unwrap_or("");
    // The key of a `key = value` line, named unless the message names it already (only for
    // files that are quoted anyway: see `Style::load`).
    let key = line.split_once('=').map(|(k, _)| k.trim()).filter(|k| {
        quote
            && !k.is_empty()
            && k.len() <= 64
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
            && !what.contains(&format!("`{k}`"))
    });
    let mut out = match key {
        Some(k) => format!("line {line_no}, column {column}: key `{k}`: {what}"),
        None => format!("line {line_no}, column {column}: {what}"),
    };
    if quote {
        out.push_str(&format!("\n  | {}", crate::io::display_name(line)));
    } else {
        out.push_str(" (the file is not quoted: its name does not end in .toml)");
    }
    out
}

/// The TOML text of preset `name`.
pub fn preset(name: &str) -> Option<&'static str> {
    PRESETS
        .iter()
        .find(|p| p.0.eq_ignore_ascii_case(name))
        .map(|p| p.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_parses_and_validates() {
        for (name, _, text) in PRESETS {
            let s = Style::from_toml(text, name).unwrap_or_else(|e| panic!("{e}"));
            s.validate().unwrap();
        }
    }

    #[test]
    fn round_trip() {
        let mut s = Style::default();
        s.shading.diffuse_threshold = -0.25;
        s.lines.enabled = true;
        s.lines.width_max = 7.0;
        let back = Style::from_toml(&s.to_toml(), "rt").unwrap();
        assert_eq!(s, back);
    }

    #[test]
    fn unknown_key_names_key_and_line() {
        let text = "[shading]\ndiffuse_threshold = 0.2\ndifuse_light = [1, 1, 1]\n";
        let err = Style::from_toml(text, "my.toml").unwrap_err().to_string();
        assert!(err.contains("difuse_light"), "{err}");
        assert!(err.contains("line 3"), "{err}");
        let err = Style::from_toml("[shadin]\n", "x").unwrap_err().to_string();
        assert!(err.contains("shadin") && err.contains("line 1"), "{err}");
    }

    #[test]
    fn out_of_range_is_refused() {
        let err = Style::from_toml("[shading]\ndiffuse_threshold = 1.5\n", "x").unwrap_err();
        assert!(matches!(err, StyleError::Invalid { .. }), "{err}");
        let err = Style::from_toml("[lines]\nwidth_min = 0\n", "x").unwrap_err();
        assert!(err.to_string().contains("width_min"), "{err}");
    }

    fn scratch(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("inkshade-style-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn a_file_that_is_not_a_style_is_never_quoted() {
        let secret = "root:$6$SECRETHASH:19000:0:99999:7:::\n";
        let p = scratch("shadow", secret.as_bytes());
        let err = Style::load(p.to_str().unwrap()).unwrap_err().to_string();
        assert!(
            !err.contains("SECRETHASH") && !err.contains("root:"),
            "{err}"
        );
        assert!(err.contains("line 1"), "{err}");
        let p = scratch("binary.toml", b"\xff\xfe\x00secret\x00");
        let err = Style::load(p.to_str().unwrap()).unwrap_err().to_string();
        assert!(
            err.contains("not UTF-8") && !err.contains("secret"),
            "{err}"
        );
    }

    #[test]
    fn snippets_are_cut_and_escaped() {
        let line = format!(
            "[shading]\ndiffuse_threshold = \u{1b}[2J{}\n",
            "x".repeat(5000)
        );
        let p = scratch("long.toml", line.as_bytes());
        let err = Style::load(p.to_str().unwrap()).unwrap_err().to_string();
        assert!(!err.contains('\u{1b}'), "{err}");
        assert!(err.contains("line 2"), "{err}");
        assert!(err.len() < 600, "{} bytes: {err}", err.len());
    }

    #[cfg(unix)]
    #[test]
    fn fifos_and_devices_are_refused_without_blocking() {
        let err = Style::load("/dev/zero").unwrap_err().to_string();
        assert!(err.contains("not a regular file"), "{err}");
        let dir = std::env::temp_dir().join(format!("inkshade-style-fifo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("pipe.toml");
        let _ = std::fs::remove_file(&fifo);
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.map(|s| s.success()).unwrap_or(false) {
            let err = Style::load(fifo.to_str().unwrap()).unwrap_err().to_string();
            assert!(err.contains("not a regular file"), "{err}");
        } else {
            eprintln!("skipped the FIFO case: mkfifo is not available");
        }
    }

    #[test]
    fn unknown_preset_lists_presets() {
        let err = Style::load("nosuchstyle").unwrap_err().to_string();
        assert!(err.contains("paper"), "{err}");
    }
}
