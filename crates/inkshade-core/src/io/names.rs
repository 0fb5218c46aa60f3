//! Names and other text taken from files, made safe to print.
//!
//! Material, object and node names come from the model, so a hostile file can hold megabytes of
//! them or raw terminal escapes. Every message that quotes such a name goes through
//! [`display_name`]: control characters are escaped (`\u{1b}` for ESC) and the result is cut at
//! [`MAX_NAME_CHARS`] characters with an ellipsis, so a name can neither flood the terminal nor
//! drive it.

use std::borrow::Cow;
use std::fmt::Write as _;

/// The most characters of a name that messages quote (the rest becomes `…`).
pub const MAX_NAME_CHARS: usize = 80;

/// `name` as it may be printed: control characters escaped, cut at [`MAX_NAME_CHARS`]
/// characters. Borrowed when nothing needed changing.
pub fn display_name(name: &str) -> Cow<'_, str> {
    display_text(name, MAX_NAME_CHARS)
}

/// The most characters of a loader's warning that is printed.
pub const MAX_MESSAGE_CHARS: usize = 600;

/// `text` with control characters escaped and cut at `max_chars` characters (plus `…`), as
/// [`display_name`] does for names. Messages that embed text from a file pass through this with
/// [`MAX_MESSAGE_CHARS`] before they are printed.
pub fn display_text(text: &str, max_chars: usize) -> Cow<'_, str> {
    let clean = text.chars().all(|c| !c.is_control());
    if clean && text.chars().nth(max_chars).is_none() {
        return Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(max_chars.min(text.len()) + 8);
    for (shown, c) in text.chars().enumerate() {
        if shown >= max_chars {
            out.push('…');
            break;
        }
        if c.is_control() {
            match c {
                '\t' => out.push_str("\\t"),
                '\n' => out.push_str("\\n"),
                '\r' => out.push_str("\\r"),
                _ => {
                    let _ = write!(out, "\\u{{{:x}}}", c as u32);
                }
            }
        } else {
            out.push(c);
        }
    }
    Cow::Owned(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_names_are_borrowed() {
        assert!(matches!(display_name("Material.001"), Cow::Borrowed(_)));
        assert!(matches!(display_name(""), Cow::Borrowed(_)));
        let exact: String = "x".repeat(MAX_NAME_CHARS);
        assert!(matches!(display_name(&exact), Cow::Borrowed(_)));
    }

    #[test]
    fn escapes_are_escaped_and_long_names_cut() {
        let shown = display_name("red\u{1b}[2J\u{7}\nend");
        assert_eq!(shown, "red\\u{1b}[2J\\u{7}\\nend");
        assert!(!shown.chars().any(char::is_control));
        let long = "é".repeat(20_000_000 / 2);
        let shown = display_name(&long);
        assert_eq!(shown.chars().count(), MAX_NAME_CHARS + 1);
        assert!(shown.ends_with('…'));
        // Cut by characters, never inside a UTF-8 sequence; escapes count as one character.
        let ctl = "\u{1b}".repeat(1000);
        let shown = display_name(&ctl);
        assert_eq!(shown.matches("\\u{1b}").count(), MAX_NAME_CHARS);
    }
}
