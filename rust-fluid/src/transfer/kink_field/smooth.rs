//! A C^∞ curve near the membrane that labels the points of the normal-frame kink field's
//! band (`super::normal`): the foot parameter `t` of the projection onto the cubic spline
//! (`super::frame`) has a Hessian that jumps across every knot's normal ray (it involves
//! the spline's third derivative), so a profile `F(t)` would put a layer of load on each
//! ray that no quadrature sees. The label `u` is instead the foot parameter on this curve,
//! smooth in `x`.
//!
//! The curve is the low-pass of the nodes as a function of their index: with
//! `u_i = iπ/N` (`N + 1` nodes, the first and the last on the axis), `x(u) = Σ a_m cos mu`
//! and `y(u) = Σ b_m sin mu`, the coefficients the trapezoidal (DCT-I / DST-I) transforms of
//! the nodes' coordinates times the filter `exp(−(m/M)⁴)`: even and odd about the axis, so
//! the mirrored ring is one closed curve of period 2π.

/// The smooth curve (module doc).
#[derive(Clone, Debug)]
pub struct SmoothCurve {
    cos_x: Vec<f64>,
    sin_y: Vec<f64>,
    /// `x` and `y` with their derivatives `0 ..= TAYLOR` at `u_j = j·π/(intervals)`, exact
    /// from the series: [`SmoothCurve::eval`] expands about the nearest one.
    table: Vec<[[f64; TAYLOR + 1]; 2]>,
    intervals: usize,
}

/// The highest derivative the table keeps. From the nearest of `4N` table points
/// (`|δ| ≤ π/(8N)`) a Taylor polynomial of this degree leaves the fifth derivative of the
/// highest mode kept (`m ≈ 0.75N`, already filtered by `e^{−81}`) wrong by
/// `(mδ)^9/9!` ≈ 2e-10 of its own size, and every mode below `N/2` wrong by less than 1e-11
/// of its size, of which the filter keeps at most 1e-7 above `m = N/2`.
const TAYLOR: usize = 13;

/// `1/q` for the Taylor terms.
const RECIPROCALS: [f64; TAYLOR + 1] = [
    0.0,
    1.0,
    1.0 / 2.0,
    1.0 / 3.0,
    1.0 / 4.0,
    1.0 / 5.0,
    1.0 / 6.0,
    1.0 / 7.0,
    1.0 / 8.0,
    1.0 / 9.0,
    1.0 / 10.0,
    1.0 / 11.0,
    1.0 / 12.0,
    1.0 / 13.0,
];

impl SmoothCurve {
    /// Through (near) the half ring's nodes, keeping about `modes` modes.
    pub fn through(points: &[[f64; 2]], modes: usize) -> Self {
        let n = points.len() - 1;
        let u = |i: usize| std::f64::consts::PI * i as f64 / n as f64;
        let cutoff = modes.max(4) as f64;
        let last = (3 * modes).min(n);
        let mut cos_x = vec![0.0; last + 1];
        let mut sin_y = vec![0.0; last + 1];
        for m in 0..=last {
            let filter = (-(m as f64 / cutoff).powi(4)).exp();
            let mut a =
                0.5 * (points[0][0] + points[n][0] * (m as f64 * std::f64::consts::PI).cos());
            let mut b = 0.0;
            for (i, p) in points.iter().enumerate().take(n).skip(1) {
                let (s, c) = (m as f64 * u(i)).sin_cos();
                a += p[0] * c;
                b += p[1] * s;
            }
            let scale = 2.0 / n as f64 * filter;
            cos_x[m] = a * scale * if m == 0 || m == n { 0.5 } else { 1.0 };
            sin_y[m] = b * scale;
        }
        let mut curve = SmoothCurve {
            cos_x,
            sin_y,
            table: Vec::new(),
            intervals: 4 * n,
        };
        let h = std::f64::consts::PI / curve.intervals as f64;
        curve.table = (0..=curve.intervals)
            .map(|j| curve.series::<{ TAYLOR + 1 }>(j as f64 * h))
            .map(|(x, y)| [x, y])
            .collect();
        curve
    }

    /// `x` and `y` with their first five derivatives in `u` (any `u`: the curve has period
    /// `2π`, `x` even and `y` odd about `u = 0` and `u = π`), from the table.
    pub fn eval(&self, u: f64) -> ([f64; 6], [f64; 6]) {
        self.eval_first::<6>(u)
    }

    /// `x` and `y` with their first `D − 1` derivatives (`D ≤ 6`), from the table.
    pub fn eval_first<const D: usize>(&self, u: f64) -> ([f64; D], [f64; D]) {
        use std::f64::consts::{PI, TAU};
        // Fold u into [0, π]: x(−s) = x(s) and y(−s) = −y(s), so the p-th derivatives take the
        // signs (−1)^p and −(−1)^p.
        let mut s = if u.abs() < 64.0 {
            u
        } else {
            u - TAU * (u / TAU).round()
        };
        while s > PI {
            s -= TAU;
        }
        while s < -PI {
            s += TAU;
        }
        let mirrored = s < 0.0;
        if mirrored {
            s = -s;
        }
        let h = PI / self.intervals as f64;
        let j = ((s / h + 0.5) as usize).min(self.intervals);
        let delta = s - j as f64 * h;
        // δ/q for the Taylor terms.
        let mut step = [0.0; TAYLOR + 1];
        for (q, v) in step.iter_mut().enumerate().skip(1) {
            *v = delta * RECIPROCALS[q];
        }
        let row = &self.table[j];
        let (mut x, mut y) = ([0.0; D], [0.0; D]);
        for p in 0..D {
            // Σ_q f^{(p+q)} δ^q/q! by Horner's rule.
            let (mut ax, mut ay) = (row[0][TAYLOR], row[1][TAYLOR]);
            for r in (p..TAYLOR).rev() {
                let f = step[r + 1 - p];
                ax = row[0][r] + ax * f;
                ay = row[1][r] + ay * f;
            }
            let sign = if mirrored && p % 2 == 1 { -1.0 } else { 1.0 };
            x[p] = sign * ax;
            y[p] = if mirrored { -sign * ay } else { ay };
        }
        (x, y)
    }

    /// `x` and `y` with their first `D − 1` derivatives in `u`, summed from the series.
    fn series<const D: usize>(&self, u: f64) -> ([f64; D], [f64; D]) {
        let (mut x, mut y) = ([0.0; D], [0.0; D]);
        // sin mu and cos mu by the rotation recurrence (one sin_cos per evaluation).
        let (s1, c1) = u.sin_cos();
        let (mut s, mut c) = (0.0, 1.0);
        for (m, (&a, &b)) in self.cos_x.iter().zip(&self.sin_y).enumerate() {
            let k = m as f64;
            if m > 0 {
                (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
            }
            // d^p/du^p cos(ku) = k^p cos(ku + pπ/2), and the same for sin.
            let cycle_cos = [c, -s, -c, s];
            let cycle_sin = [s, c, -s, -c];
            let mut kp = 1.0;
            for p in 0..D {
                x[p] += a * kp * cycle_cos[p % 4];
                y[p] += b * kp * cycle_sin[p % 4];
                kp *= k;
            }
        }
        (x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table's Taylor expansion against the series itself, every derivative it returns, on
    /// a ring of 81 nodes, at labels on both sides of both axis points and between table
    /// points: to 1e-11 of each derivative's size.
    #[test]
    fn the_tabulated_curve_agrees_with_its_series() {
        let n = 80;
        let points: Vec<[f64; 2]> = (0..=n)
            .map(|i| {
                let t = std::f64::consts::PI * i as f64 / n as f64;
                let r = 1.0 + 0.2 * (2.0 * t).cos() + 0.05 * (5.0 * t).sin();
                [r * t.cos(), 0.7 * r * t.sin()]
            })
            .collect();
        let curve = SmoothCurve::through(&points, n / 4);
        let size: Vec<f64> = (0..6)
            .map(|p| {
                (0..=400)
                    .map(|k| {
                        let (x, y) = curve.series::<6>(k as f64 * std::f64::consts::PI / 400.0);
                        x[p].abs().max(y[p].abs())
                    })
                    .fold(0.0, f64::max)
            })
            .collect();
        let mut worst = 0.0f64;
        for k in 0..997 {
            let u = -0.6 + 4.4 * k as f64 / 996.0;
            let (x, y) = curve.eval(u);
            let (xs, ys) = curve.series::<6>(u);
            for p in 0..6 {
                worst = worst
                    .max((x[p] - xs[p]).abs() / size[p])
                    .max((y[p] - ys[p]).abs() / size[p]);
            }
        }
        assert!(worst < 1e-11, "worst relative difference {worst:.3e}");
    }
}
