//! Every WGSL twin of the sRGB formula in the workspace uses the constants of
//! `inkshade_core::color`, which is the one definition: each shader function that contains the
//! linear slope (`12.92`) must contain exactly the literals of the decoding or of the encoding
//! curve, and compare on the same side of its threshold (`<=`). The shader folders are scanned
//! at run time, so a twin added or moved later is covered without touching this test.

use std::path::{Path, PathBuf};

use inkshade_core::color::{
    SRGB_DECODE_THRESHOLD, SRGB_ENCODE_THRESHOLD, SRGB_GAMMA, SRGB_LINEAR_SLOPE, SRGB_OFFSET,
    SRGB_SCALE, linear_to_srgb, srgb_to_linear,
};

fn wgsl_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.filter_map(Result::ok) {
        let p = e.path();
        if p.is_dir() {
            wgsl_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "wgsl") {
            out.push(p);
        }
    }
}

/// The functions of a WGSL source: (name, body text), bodies matched by brace depth.
fn functions(src: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = src;
    while let Some(i) = rest.find("fn ") {
        let after = &rest[i + 3..];
        let name: String = after
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let Some(open) = after.find('{') else { break };
        let mut depth = 0;
        let mut end = open;
        for (k, c) in after[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + k;
                        break;
                    }
                }
                _ => {}
            }
        }
        out.push((name, after[open..=end].to_owned()));
        rest = &after[end..];
    }
    out
}

/// The floating-point literals of a WGSL text (numbers with a `.`), in order.
fn float_literals(body: &str) -> Vec<f32> {
    let mut out = Vec::new();
    let b = body.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let j = (i..b.len())
                .find(|&j| !(b[j].is_ascii_digit() || b[j] == b'.'))
                .unwrap_or(b.len());
            let tok = &body[i..j];
            if tok.contains('.') {
                out.push(tok.parse().expect("literal"));
            }
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn sorted(mut v: Vec<f32>) -> Vec<f32> {
    v.sort_by(f32::total_cmp);
    v.dedup();
    v
}

#[test]
fn wgsl_srgb_twins_use_the_core_constants() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    wgsl_files(&crates, &mut files);
    files.retain(|p| !p.components().any(|c| c.as_os_str() == "target"));
    assert!(
        !files.is_empty(),
        "no WGSL files under {}",
        crates.display()
    );
    let decode = sorted(vec![
        SRGB_LINEAR_SLOPE,
        SRGB_OFFSET,
        SRGB_SCALE,
        SRGB_GAMMA,
        SRGB_DECODE_THRESHOLD,
    ]);
    let encode = sorted(vec![
        SRGB_LINEAR_SLOPE,
        SRGB_OFFSET,
        SRGB_SCALE,
        1.0,
        SRGB_GAMMA,
        SRGB_ENCODE_THRESHOLD,
    ]);
    let mut twins = Vec::new();
    for path in &files {
        let src = std::fs::read_to_string(path).expect("read shader");
        for (name, body) in functions(&src) {
            let lits = float_literals(&body);
            if !lits.contains(&SRGB_LINEAR_SLOPE) {
                continue;
            }
            let set = sorted(lits);
            let threshold = if set == decode {
                SRGB_DECODE_THRESHOLD
            } else if set == encode {
                SRGB_ENCODE_THRESHOLD
            } else {
                panic!(
                    "{}: fn {name} has the sRGB slope but the literals {set:?}, not those of \
                     inkshade_core::color (decode {decode:?}, encode {encode:?})",
                    path.display()
                );
            };
            let compact: String = body.chars().filter(|c| !c.is_whitespace()).collect();
            assert!(
                compact.contains(&format!("<=vec3<f32>({threshold})"))
                    || compact.contains(&format!("<={threshold}")),
                "{}: fn {name} must take the linear segment for values <= {threshold}",
                path.display()
            );
            twins.push(format!("{}: {name}", path.display()));
        }
    }
    // The viewer decodes sRGB frames in its blit shader; if that twin disappears, this test
    // should be revisited rather than pass vacuously.
    assert!(
        twins.iter().any(|t| t.contains("linear_from_srgb")),
        "no WGSL twin found in {files:?}"
    );
    // The Rust curves themselves at the thresholds and ends.
    assert_eq!(srgb_to_linear(1.0), 1.0);
    assert_eq!(linear_to_srgb(0.0), 0.0);
}
