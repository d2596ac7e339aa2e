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
}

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
        SmoothCurve { cos_x, sin_y }
    }

    /// `x` and `y` with their first five derivatives in `u`.
    pub fn eval(&self, u: f64) -> ([f64; 6], [f64; 6]) {
        let (mut x, mut y) = ([0.0; 6], [0.0; 6]);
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
            for p in 0..6 {
                x[p] += a * kp * cycle_cos[p % 4];
                y[p] += b * kp * cycle_sin[p % 4];
                kp *= k;
            }
        }
        (x, y)
    }
}
