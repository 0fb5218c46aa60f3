//! Sampling a keyframe track at a time: `STEP`, `LINEAR` and `CUBICSPLINE`, as glTF 2.0
//! defines them.
//!
//! Before the first key a track holds its first value, after the last its last. Between keys
//! `k` and `k + 1`, with `s = (t - t_k) / (t_{k+1} - t_k)`:
//! - `STEP` gives `v_k`;
//! - `LINEAR` gives `(1 - s) v_k + s v_{k+1}`; for rotations the spherical interpolation along
//!   the shorter arc (the quaternions' sign chosen so that their dot product is positive);
//! - `CUBICSPLINE` gives the cubic Hermite curve
//!   `(2s³ - 3s² + 1) v_k + d (s³ - 2s² + s) b_k + (-2s³ + 3s²) v_{k+1} + d (s³ - s²) a_{k+1}`,
//!   with `d = t_{k+1} - t_k`, `b` the out-tangents and `a` the in-tangents; a rotation is
//!   normalised after.
//!
//! The key is found by binary search, `O(log keys)` per track.

use glam::Quat;

use super::clip::{Interpolation, Sampler};

/// The value of `sampler` at time `t`, written to `out` (`sampler.width()` values; a
/// `rotation` is treated as a quaternion). `out` shorter than the width gets what fits.
pub fn sample(sampler: &Sampler, t: f32, rotation: bool, out: &mut [f32]) {
    let w = sampler.width;
    let input = &sampler.input;
    let cubic = sampler.interpolation == Interpolation::CubicSpline;
    // The value of key k: for cubic splines the middle of its three parts.
    let value = |k: usize| {
        let at = if cubic { (3 * k + 1) * w } else { k * w };
        &sampler.output[at..at + w]
    };
    let n = input.len();
    let t = if t.is_finite() { t } else { input[0] };
    let put = |out: &mut [f32], v: &[f32]| {
        for (o, x) in out.iter_mut().zip(v) {
            *o = *x;
        }
    };
    if t <= input[0] || n == 1 {
        put(out, value(0));
        return;
    }
    if t >= input[n - 1] {
        put(out, value(n - 1));
        return;
    }
    // input[k] <= t < input[k + 1].
    let k = input.partition_point(|&x| x <= t) - 1;
    let (t0, t1) = (input[k], input[k + 1]);
    let d = t1 - t0;
    let s = ((t - t0) / d).clamp(0.0, 1.0);
    match sampler.interpolation {
        Interpolation::Step => put(out, value(k)),
        Interpolation::Linear if rotation && w == 4 => {
            let q = |v: &[f32]| Quat::from_xyzw(v[0], v[1], v[2], v[3]);
            let (a, b) = (q(value(k)), q(value(k + 1)));
            let r = slerp(a, b, s);
            put(out, &r.to_array());
        }
        Interpolation::Linear => {
            let (a, b) = (value(k), value(k + 1));
            for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
                *o = x + (y - x) * s;
            }
        }
        Interpolation::CubicSpline => {
            let o = &sampler.output;
            let (s2, s3) = (s * s, s * s * s);
            let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
            let h10 = d * (s3 - 2.0 * s2 + s);
            let h01 = -2.0 * s3 + 3.0 * s2;
            let h11 = d * (s3 - s2);
            let v0 = (3 * k + 1) * w;
            let b0 = (3 * k + 2) * w;
            let a1 = (3 * (k + 1)) * w;
            let v1 = (3 * (k + 1) + 1) * w;
            for (c, slot) in out.iter_mut().enumerate().take(w) {
                *slot = h00 * o[v0 + c] + h10 * o[b0 + c] + h01 * o[v1 + c] + h11 * o[a1 + c];
            }
            if rotation && w == 4 && out.len() >= 4 {
                let q = Quat::from_xyzw(out[0], out[1], out[2], out[3]).normalize();
                let q = if q.is_finite() { q } else { Quat::IDENTITY };
                put(out, &q.to_array());
            }
        }
    }
}

/// Spherical interpolation from `a` to `b` along the shorter arc, for unit or near-unit
/// quaternions (normalised first; a zero quaternion counts as the identity).
fn slerp(a: Quat, b: Quat, s: f32) -> Quat {
    let unit = |q: Quat| {
        let n = q.normalize();
        if n.is_finite() { n } else { Quat::IDENTITY }
    };
    let (a, mut b) = (unit(a), unit(b));
    let mut dot = a.dot(b);
    if dot < 0.0 {
        b = -b;
        dot = -dot;
    }
    if dot > 0.9995 {
        // Nearly equal: linear, then normalised (sin θ underflows).
        return unit(a + (b - a) * s);
    }
    let theta = dot.clamp(-1.0, 1.0).acos();
    let sin = theta.sin();
    let wa = ((1.0 - s) * theta).sin() / sin;
    let wb = (s * theta).sin() / sin;
    unit(a * wa + b * wb)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(times: &[f32], values: &[f32], i: Interpolation, w: usize) -> Sampler {
        Sampler::new(times.to_vec(), values.to_vec(), i, w).unwrap()
    }

    #[test]
    fn step_and_linear_hold_outside_and_interpolate_inside() {
        let lin = track(&[1.0, 3.0], &[0.0, 10.0], Interpolation::Linear, 1);
        let step = track(&[1.0, 3.0], &[0.0, 10.0], Interpolation::Step, 1);
        let mut v = [0.0];
        for (t, want_lin, want_step) in [
            (0.0, 0.0, 0.0),
            (1.0, 0.0, 0.0),
            (2.0, 5.0, 0.0),
            (2.5, 7.5, 0.0),
            (3.0, 10.0, 10.0),
            (9.0, 10.0, 10.0),
        ] {
            sample(&lin, t, false, &mut v);
            assert!((v[0] - want_lin).abs() < 1e-6, "linear at {t}: {}", v[0]);
            sample(&step, t, false, &mut v);
            assert_eq!(v[0], want_step, "step at {t}");
        }
    }

    #[test]
    fn cubic_spline_is_hermite_and_hits_keys() {
        // One scalar from 0 to 1 over [0, 2] with zero tangents: the smoothstep
        // 3s² - 2s³, symmetric about the midpoint.
        let c = track(
            &[0.0, 2.0],
            &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            Interpolation::CubicSpline,
            1,
        );
        let mut v = [0.0];
        for (t, want) in [(0.0, 0.0), (0.5, 0.156_25), (1.0, 0.5), (2.0, 1.0)] {
            sample(&c, t, false, &mut v);
            assert!((v[0] - want).abs() < 1e-6, "at {t}: {}", v[0]);
        }
        // Tangent 1 per second everywhere with values on the line v = t: the curve is the line.
        let line = track(
            &[0.0, 2.0],
            &[1.0, 0.0, 1.0, 1.0, 2.0, 1.0],
            Interpolation::CubicSpline,
            1,
        );
        for t in [0.3f32, 0.9, 1.7] {
            sample(&line, t, false, &mut v);
            assert!((v[0] - t).abs() < 1e-5, "at {t}: {}", v[0]);
        }
    }

    #[test]
    fn rotations_slerp_at_constant_angular_speed_on_the_short_arc() {
        let a = Quat::IDENTITY;
        let b = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        // The second key written with the opposite sign: still the short way round.
        let nb = -b;
        let values: Vec<f32> = a.to_array().into_iter().chain(nb.to_array()).collect();
        let s = track(&[0.0, 1.0], &values, Interpolation::Linear, 4);
        let mut v = [0.0; 4];
        for t in [0.25f32, 0.5, 0.75] {
            sample(&s, t, true, &mut v);
            let q = Quat::from_array(v);
            let want = Quat::from_rotation_y(t * std::f32::consts::FRAC_PI_2);
            assert!(q.dot(want).abs() > 0.999_999, "at {t}: {q:?}");
            assert!((q.length() - 1.0).abs() < 1e-5);
        }
    }
}
