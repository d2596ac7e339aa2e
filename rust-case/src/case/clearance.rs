//! How far the capsule's centre is from the wall of the channel: the minimum distance from the
//! centre `(xc, yc)` to the nearer of the two walls `y = ±H(x)`, `0 ≤ x ≤ L` (Eq. 1). For a
//! centre inside the channel (`|yc| < H(xc)`) the nearer wall is the one on its side,
//! `y = sign(yc)·H(x)` (the other is farther by `2|yc|` at least in `y`), so the distance is
//! that from `(xc, |yc|)` to `y = H(x)`.
//!
//! `d²(x) = (x − xc)² + (H(x) − |yc|)²` can have several local minima (a capsule upstream of the throat
//! sees the converging wall; one far downstream the diverging one), so it is sampled densely
//! over the whole wall and every sampled local minimum is refined by golden-section search on
//! the bracket of its two neighbours. The end points `x = 0` and `x = L` are samples.

use crate::channel::Channel;

/// Samples over the wall. With the refinement the distance is exact to rounding (its `x` to
/// about √ε relative, where `d²` is flat) for any wall that does not oscillate on a scale
/// finer than `L/SAMPLES`; Eq. 1 never does.
const SAMPLES: usize = 4096;

/// Minimum distance (m) from `(xc, yc)` to the nearer wall `y = ±H(x)` (module doc: for a
/// centre inside the channel), and the `x` where it occurs.
pub fn distance_to_wall(channel: &Channel, xc: f64, yc: f64) -> (f64, f64) {
    let l = channel.length;
    let yc = yc.abs();
    let d2 = |x: f64| {
        let h = channel.height(x) - yc;
        (x - xc) * (x - xc) + h * h
    };
    let xs: Vec<f64> = (0..=SAMPLES)
        .map(|k| l * k as f64 / SAMPLES as f64)
        .collect();
    let vs: Vec<f64> = xs.iter().map(|&x| d2(x)).collect();
    let mut best = (f64::INFINITY, 0.0);
    for k in 0..=SAMPLES {
        let left = if k == 0 { f64::INFINITY } else { vs[k - 1] };
        let right = if k == SAMPLES {
            f64::INFINITY
        } else {
            vs[k + 1]
        };
        if vs[k] > left || vs[k] > right {
            continue;
        }
        let lo = xs[k.saturating_sub(1)];
        let hi = xs[(k + 1).min(SAMPLES)];
        let (x, v) = golden_section(&d2, lo, hi);
        let (x, v) = if v < vs[k] { (x, v) } else { (xs[k], vs[k]) };
        if v < best.0 {
            best = (v, x);
        }
    }
    (best.0.sqrt(), best.1)
}

/// Minimum of a unimodal `f` on `[a, b]`.
fn golden_section(f: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if b - a <= 1e-15 * (a.abs() + b.abs()).max(f64::MIN_POSITIVE) {
            break;
        }
        if fc <= fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    let x = 0.5 * (a + b);
    (x, f(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed() -> Channel {
        Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1)
    }

    #[test]
    fn straight_channel_distance_is_the_half_height() {
        let c = Channel::cosine(1e-3, 1e-3, 5e-3, 1);
        let (d, _) = distance_to_wall(&c, 2e-3, 0.0);
        assert!((d - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn at_the_throat_the_distance_is_h0() {
        let (d, x) = distance_to_wall(&seed(), 2.25e-3, 0.0);
        assert!((d - 0.215e-3).abs() < 1e-15, "{d}");
        assert!((x - 2.25e-3).abs() < 1e-9);
    }

    #[test]
    fn off_the_axis_the_distance_is_to_the_nearer_wall_on_either_side() {
        let c = Channel::cosine(1e-3, 1e-3, 5e-3, 1);
        for yc in [0.3e-3, -0.3e-3] {
            let (d, _) = distance_to_wall(&c, 2e-3, yc);
            assert!((d - 0.7e-3).abs() < 1e-15, "{yc}: {d}");
        }
        // The seed throat: from (L/2, ±0.1 mm) the wall is H0 − 0.1 mm away.
        for yc in [0.1e-3, -0.1e-3] {
            let (d, x) = distance_to_wall(&seed(), 2.25e-3, yc);
            assert!((d - 0.115e-3).abs() < 1e-15, "{d}");
            assert!((x - 2.25e-3).abs() < 1e-9);
        }
    }

    #[test]
    fn minimum_is_below_every_dense_sample_and_on_the_wall() {
        let c = seed();
        for &xc in &[0.1e-3, 0.75e-3, 1.5e-3, 3.9e-3] {
            let (d, x) = distance_to_wall(&c, xc, 0.0);
            let dd = ((x - xc).powi(2) + c.height(x).powi(2)).sqrt();
            assert!((d - dd).abs() < 1e-18);
            for k in 0..=100_000 {
                let s = c.length * k as f64 / 100_000.0;
                let ds = ((s - xc).powi(2) + c.height(s).powi(2)).sqrt();
                assert!(d <= ds * (1.0 + 1e-14), "xc = {xc}: {d} > {ds} at {s}");
            }
            // The minimum is a stationary point: d/dx d² = 2(x − xc) + 2 H H' = 0 (x itself is
            // only found to about √ε relative: d² is flat there).
            if x > 0.0 && x < c.length {
                let g = (x - xc) + c.height(x) * c.slope(x);
                assert!(g.abs() < 1e-7 * c.length, "{g}");
            }
        }
    }
}
