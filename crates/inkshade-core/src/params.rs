//! The error of a refused parameter value.
//!
//! Every `validate` of an option struct ([`crate::ShadingParams`], [`crate::CameraParams`],
//! [`crate::style::LineStyle`], [`crate::style::Style`]) returns a [`ParamError`]: which field,
//! the value it had, and what it must be. A program can point at the field (the viewer's panel
//! does), and its `Display` is the sentence a user reads: `width_max is 0.5; it must be a width
//! in pixels from width_min (1) to 256`.

use std::fmt;

/// A parameter value that was refused: the field, its value and the rule it broke.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParamError {
    /// The field's name as a style file spells it, with its section when there is one
    /// (`lines.width_max`, `bands[2].threshold`, `diffuse_threshold (t_h)`).
    pub field: String,
    /// The refused value, as text.
    pub value: String,
    /// What the value must be, as the end of a sentence (`it must be a number in [-1, 1]`).
    pub expected: String,
}

impl ParamError {
    /// A refusal of `value` for `field`.
    pub fn new(
        field: impl Into<String>,
        value: impl fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        ParamError {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }

    /// The same error with `section.` put before the field name (`lines.width_max`).
    pub fn in_section(mut self, section: &str) -> Self {
        self.field = format!("{section}.{}", self.field);
        self
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} is {}; {}", self.field, self.value, self.expected)
    }
}

impl std::error::Error for ParamError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_names_field_value_and_rule() {
        let e = ParamError::new("width_max", 0.5, "it must be at least 1").in_section("lines");
        assert_eq!(e.field, "lines.width_max");
        assert_eq!(
            e.to_string(),
            "lines.width_max is 0.5; it must be at least 1"
        );
    }
}
