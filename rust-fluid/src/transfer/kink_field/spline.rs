//! A cubic spline on increasing knots with clamped or natural ends: `R(θ)` and `J(θ)` of
//! the kink field (`super`).

/// A cubic spline through `(t_k, y_k)` on increasing knots, with either end clamped to a
/// slope or natural (zero curvature).
#[derive(Clone, Debug)]
pub struct Spline {
    t: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
}

#[derive(Clone, Copy, Debug)]
pub enum End {
    Slope(f64),
    Natural,
}

impl Spline {
    pub fn new(t: &[f64], y: &[f64], start: End, end: End) -> Self {
        let n = t.len();
        assert!(n >= 3 && y.len() == n);
        let h: Vec<f64> = (0..n - 1).map(|k| t[k + 1] - t[k]).collect();
        // Tridiagonal system for the second derivatives m_k.
        let (mut lo, mut di, mut up, mut rhs) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for k in 1..n - 1 {
            lo[k] = h[k - 1];
            di[k] = 2.0 * (h[k - 1] + h[k]);
            up[k] = h[k];
            rhs[k] = 6.0 * ((y[k + 1] - y[k]) / h[k] - (y[k] - y[k - 1]) / h[k - 1]);
        }
        match start {
            End::Slope(s) => {
                di[0] = 2.0 * h[0];
                up[0] = h[0];
                rhs[0] = 6.0 * ((y[1] - y[0]) / h[0] - s);
            }
            End::Natural => di[0] = 1.0,
        }
        match end {
            End::Slope(s) => {
                lo[n - 1] = h[n - 2];
                di[n - 1] = 2.0 * h[n - 2];
                rhs[n - 1] = 6.0 * (s - (y[n - 1] - y[n - 2]) / h[n - 2]);
            }
            End::Natural => di[n - 1] = 1.0,
        }
        // Thomas algorithm.
        for k in 1..n {
            let w = lo[k] / di[k - 1];
            di[k] -= w * up[k - 1];
            rhs[k] -= w * rhs[k - 1];
        }
        let mut m = vec![0.0; n];
        m[n - 1] = rhs[n - 1] / di[n - 1];
        for k in (0..n - 1).rev() {
            m[k] = (rhs[k] - up[k] * m[k + 1]) / di[k];
        }
        Spline {
            t: t.to_vec(),
            y: y.to_vec(),
            m,
        }
    }

    /// Value and first three derivatives at `s` (clamped into the knots' range).
    pub fn eval(&self, s: f64) -> [f64; 4] {
        self.eval_in(self.interval(s), s)
    }

    /// The knot interval `[t_k, t_{k+1}]` of `s` (the first or the last outside the range).
    pub fn interval(&self, s: f64) -> usize {
        let n = self.t.len();
        match self.t.partition_point(|&tk| tk <= s) {
            0 => 0,
            p if p >= n => n - 2,
            p => p - 1,
        }
    }

    /// [`Spline::eval`] on the piece of the interval `k` (of a spline on the same knots).
    pub fn eval_in(&self, k: usize, s: f64) -> [f64; 4] {
        let h = self.t[k + 1] - self.t[k];
        let a = (self.t[k + 1] - s) / h;
        let b = (s - self.t[k]) / h;
        let (m0, m1, y0, y1) = (self.m[k], self.m[k + 1], self.y[k], self.y[k + 1]);
        [
            a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0,
            (y1 - y0) / h - (3.0 * a * a - 1.0) / 6.0 * h * m0 + (3.0 * b * b - 1.0) / 6.0 * h * m1,
            a * m0 + b * m1,
            (m1 - m0) / h,
        ]
    }
}
