//! Animation clips: channels that drive one property of one node through a keyframe sampler.
//!
//! A clip is what a glTF `animation` holds. Its samplers are checked once, when they are
//! built ([`Sampler::new`]): key times finite and strictly increasing, values finite and as
//! many as the keys and the interpolation need. Sampling then never fails and never reads out
//! of bounds, whatever the file said.

/// How a sampler interpolates between keys (glTF `interpolation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// The value of the last key at or before the time.
    Step,
    /// Linear between keys (spherical linear for rotations).
    Linear,
    /// Cubic Hermite between keys, with an in-tangent, a value and an out-tangent per key.
    CubicSpline,
}

impl Interpolation {
    /// The glTF name: `STEP`, `LINEAR` or `CUBICSPLINE`.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Step => "STEP",
            Interpolation::Linear => "LINEAR",
            Interpolation::CubicSpline => "CUBICSPLINE",
        }
    }
}

/// The node property a channel drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Property {
    /// The translation (3 values).
    Translation,
    /// The rotation, a unit quaternion `x, y, z, w` (4 values).
    Rotation,
    /// The scale (3 values).
    Scale,
    /// The morph-target weights of the node's mesh (one value per target).
    Weights,
}

impl Property {
    /// The glTF name of the property, as in `target.path`.
    pub fn name(self) -> &'static str {
        match self {
            Property::Translation => "translation",
            Property::Rotation => "rotation",
            Property::Scale => "scale",
            Property::Weights => "weights",
        }
    }
}

/// Keyframes: times and values, checked on construction.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampler {
    pub(crate) input: Vec<f32>,
    pub(crate) output: Vec<f32>,
    pub(crate) interpolation: Interpolation,
    pub(crate) width: usize,
}

/// Why keyframes were refused (the loader adds which accessor held them).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SamplerError {
    /// No key times.
    #[error("it has no key times")]
    Empty,
    /// A key time is NaN or infinite.
    #[error("key time {0} is not a finite number")]
    NonFiniteTime(usize),
    /// A key time is not greater than the one before it.
    #[error("key time {0} is not greater than the one before it (times must increase)")]
    NotIncreasing(usize),
    /// The values do not match the keys.
    #[error("it holds {values} values, but {keys} keys of {width} values need {needed}")]
    ValueCount {
        /// Values given.
        values: usize,
        /// Keys.
        keys: usize,
        /// Values per key and element.
        width: usize,
        /// Values needed.
        needed: usize,
    },
    /// A value is NaN or infinite.
    #[error("value {0} is not a finite number")]
    NonFiniteValue(usize),
    /// A channel asks for no values at all (weights of a mesh without targets).
    #[error("its values have width 0")]
    ZeroWidth,
}

impl Sampler {
    /// Keyframes at the times `input`, with `width` values per key in `output` (three times as
    /// many for [`Interpolation::CubicSpline`]: in-tangent, value, out-tangent).
    ///
    /// # Errors
    /// [`SamplerError`] for no keys, a time that is not finite or does not increase, a value
    /// count that does not match, or a value that is not finite.
    pub fn new(
        input: Vec<f32>,
        output: Vec<f32>,
        interpolation: Interpolation,
        width: usize,
    ) -> Result<Self, SamplerError> {
        if width == 0 {
            return Err(SamplerError::ZeroWidth);
        }
        if input.is_empty() {
            return Err(SamplerError::Empty);
        }
        if let Some(k) = input.iter().position(|t| !t.is_finite()) {
            return Err(SamplerError::NonFiniteTime(k));
        }
        if let Some(k) = input.windows(2).position(|w| w[1] <= w[0]) {
            return Err(SamplerError::NotIncreasing(k + 1));
        }
        let per_key = if interpolation == Interpolation::CubicSpline {
            3 * width
        } else {
            width
        };
        let needed = input.len().saturating_mul(per_key);
        if output.len() != needed {
            return Err(SamplerError::ValueCount {
                values: output.len(),
                keys: input.len(),
                width,
                needed,
            });
        }
        if let Some(k) = output.iter().position(|v| !v.is_finite()) {
            return Err(SamplerError::NonFiniteValue(k));
        }
        Ok(Self {
            input,
            output,
            interpolation,
            width,
        })
    }

    /// The first and last key times.
    pub fn range(&self) -> (f32, f32) {
        (self.input[0], self.input[self.input.len() - 1])
    }

    /// Number of keys.
    pub fn keys(&self) -> usize {
        self.input.len()
    }

    /// Values per key (3, 4, or the number of morph targets).
    pub fn width(&self) -> usize {
        self.width
    }

    /// The interpolation.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }
}

/// One channel: `sampler` drives `property` of `node`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Channel {
    /// The node index.
    pub node: usize,
    /// The property.
    pub property: Property,
    /// Index into [`Clip::samplers`] (checked when the clip is built).
    pub sampler: usize,
}

/// One animation: its name, channels and samplers.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    /// The file's name for the animation, or `animation N`.
    pub name: String,
    pub(crate) channels: Vec<Channel>,
    pub(crate) samplers: Vec<Sampler>,
}

impl Clip {
    /// A clip of `channels` over `samplers`.
    ///
    /// # Errors
    /// A message naming the first channel whose sampler index is out of range or whose
    /// sampler's width does not fit its property (`width` gives the width a node property
    /// needs: 3, 4, or the node's morph-target count).
    pub fn new(
        name: String,
        channels: Vec<Channel>,
        samplers: Vec<Sampler>,
        width: impl Fn(&Channel) -> usize,
    ) -> Result<Self, String> {
        for (i, c) in channels.iter().enumerate() {
            let Some(s) = samplers.get(c.sampler) else {
                return Err(format!(
                    "channel {i} names sampler {}, but the animation has only {}",
                    c.sampler,
                    samplers.len()
                ));
            };
            let need = width(c);
            if s.width != need {
                return Err(format!(
                    "channel {i} drives the {} of node {} ({need} values per key) with \
                     sampler {} of {} values per key",
                    c.property.name(),
                    c.node,
                    c.sampler,
                    s.width
                ));
            }
        }
        Ok(Self {
            name,
            channels,
            samplers,
        })
    }

    /// The channels.
    pub fn channels(&self) -> &[Channel] {
        &self.channels
    }

    /// The samplers.
    pub fn samplers(&self) -> &[Sampler] {
        &self.samplers
    }

    /// The first key time over all samplers (0 for a clip without channels).
    pub fn start(&self) -> f32 {
        self.samplers
            .iter()
            .map(|s| s.range().0)
            .reduce(f32::min)
            .unwrap_or(0.0)
    }

    /// The last key time over all samplers: the clip's duration, as glTF viewers show it (time
    /// runs from 0; before a sampler's first key it holds its first value).
    pub fn duration(&self) -> f32 {
        self.samplers
            .iter()
            .map(|s| s.range().1)
            .fold(0.0, f32::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samplers_refuse_bad_keys() {
        let lin = Interpolation::Linear;
        assert_eq!(
            Sampler::new(vec![], vec![], lin, 3),
            Err(SamplerError::Empty)
        );
        assert_eq!(
            Sampler::new(vec![0.0, 1.0, 1.0], vec![0.0; 9], lin, 3),
            Err(SamplerError::NotIncreasing(2))
        );
        assert_eq!(
            Sampler::new(vec![0.0, f32::NAN], vec![0.0; 6], lin, 3),
            Err(SamplerError::NonFiniteTime(1))
        );
        assert!(matches!(
            Sampler::new(vec![0.0, 1.0], vec![0.0; 6], Interpolation::CubicSpline, 3),
            Err(SamplerError::ValueCount { needed: 18, .. })
        ));
        let mut v = vec![0.0; 6];
        v[4] = f32::INFINITY;
        assert_eq!(
            Sampler::new(vec![0.0, 1.0], v, lin, 3),
            Err(SamplerError::NonFiniteValue(4))
        );
        let s = Sampler::new(vec![0.5, 2.0], vec![0.0; 6], lin, 3).unwrap();
        assert_eq!(s.range(), (0.5, 2.0));
    }

    #[test]
    fn clips_check_sampler_indices_and_widths() {
        let s = Sampler::new(vec![0.0, 1.0], vec![0.0; 6], Interpolation::Linear, 3).unwrap();
        let ch = |sampler, property| Channel {
            node: 0,
            property,
            sampler,
        };
        let width = |c: &Channel| match c.property {
            Property::Rotation => 4,
            _ => 3,
        };
        let e = Clip::new(
            "a".into(),
            vec![ch(1, Property::Translation)],
            vec![s.clone()],
            width,
        )
        .unwrap_err();
        assert!(e.contains("sampler 1"), "{e}");
        let e = Clip::new(
            "a".into(),
            vec![ch(0, Property::Rotation)],
            vec![s.clone()],
            width,
        )
        .unwrap_err();
        assert!(e.contains("rotation"), "{e}");
        let c = Clip::new("a".into(), vec![ch(0, Property::Scale)], vec![s], width).unwrap();
        assert_eq!(c.duration(), 1.0);
    }
}
