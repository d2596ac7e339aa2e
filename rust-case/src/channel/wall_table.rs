//! A wall given as a table of `(x, H)`: the monotone piecewise-cubic Hermite interpolant of
//! Fritsch & Carlson (SIAM J. Numer. Anal. 17, 1980), with the slopes of Fritsch & Butland
//! (1984) that SciPy's `PchipInterpolator` also uses:
//! - inside, `d_k = 0` where the data turn (`δ_{k−1}·δ_k ≤ 0`, `δ_k` the slope of the chord
//!   from row `k` to row `k+1`), otherwise the weighted harmonic mean
//!   `(w1 + w2)/(w1/δ_{k−1} + w2/δ_k)`, `w1 = 2Δ_k + Δ_{k−1}`, `w2 = Δ_k + 2Δ_{k−1}`;
//! - at the ends, the one-sided three-point estimate, set to 0 if its sign is not the first
//!   chord's and limited to `3δ` where the data turn at the next row;
//! - two rows: the straight line.
//!
//! Between rows the interpolant is the cubic Hermite of the two rows' values and slopes: C¹,
//! monotone where the data are, never outside the range of its two rows. The slopes are
//! computed once here and handed to the FEniCSx fluid with the table (the resolved case), so
//! both fluids evaluate the same cubic.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::PathBuf;

/// The table and its Hermite slopes (metres; `slope` dimensionless).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallTable {
    /// Where the table was read from (for messages and records).
    pub file: PathBuf,
    pub x: Vec<f64>,
    pub h: Vec<f64>,
    /// `dH/dx` at the rows (Fritsch–Butland).
    pub slope: Vec<f64>,
}

/// What is wrong with a table; `row` is the 0-based data row when one row is to blame.
#[derive(Clone, Debug, PartialEq)]
pub struct WallTableError {
    pub row: Option<usize>,
    pub message: String,
}

impl fmt::Display for WallTableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for WallTableError {}

fn error(row: Option<usize>, message: String) -> WallTableError {
    WallTableError { row, message }
}

impl WallTable {
    /// Check the rows (at least two, finite, `x` strictly increasing, `H > 0`) and compute
    /// the slopes.
    pub fn new(file: PathBuf, x: Vec<f64>, h: Vec<f64>) -> Result<Self, WallTableError> {
        if x.len() != h.len() {
            return Err(error(
                None,
                format!("{} x values but {} H values", x.len(), h.len()),
            ));
        }
        if x.len() < 2 {
            return Err(error(
                None,
                format!("{} row(s): a wall needs at least two rows (x, H)", x.len()),
            ));
        }
        for k in 0..x.len() {
            if !(x[k].is_finite() && h[k].is_finite()) {
                return Err(error(
                    Some(k),
                    format!("x = {}, H = {}: not finite", x[k], h[k]),
                ));
            }
            if h[k] <= 0.0 {
                return Err(error(
                    Some(k),
                    format!(
                        "H = {} m at x = {} m: the half height must be > 0",
                        h[k], x[k]
                    ),
                ));
            }
            if k > 0 && x[k] <= x[k - 1] {
                return Err(error(
                    Some(k),
                    format!(
                        "x = {} m after x = {} m: x must increase strictly from row to row",
                        x[k],
                        x[k - 1]
                    ),
                ));
            }
        }
        let slope = fritsch_butland_slopes(&x, &h);
        Ok(WallTable { file, x, h, slope })
    }

    /// The table must cover `[0, length]`.
    pub fn covers(&self, length: f64) -> Result<(), WallTableError> {
        let (first, last) = (self.x[0], self.x[self.x.len() - 1]);
        if first > 0.0 || last < length {
            return Err(error(
                None,
                format!(
                    "the rows cover x from {first} m to {last} m, not the channel [0, {length}] m"
                ),
            ));
        }
        Ok(())
    }

    /// The row interval `[x_k, x_{k+1}]` holding `x` (the first or last one outside the
    /// table), its width and `t = (x − x_k)/Δ`.
    fn interval(&self, x: f64) -> (usize, f64, f64) {
        let n = self.x.len();
        let k = self.x.partition_point(|&xk| xk <= x).clamp(1, n - 1) - 1;
        let d = self.x[k + 1] - self.x[k];
        (k, d, (x - self.x[k]) / d)
    }

    /// `H(x)` (m).
    pub fn height(&self, x: f64) -> f64 {
        let (k, d, t) = self.interval(x);
        let (t2, t3) = (t * t, t * t * t);
        (2.0 * t3 - 3.0 * t2 + 1.0) * self.h[k]
            + (t3 - 2.0 * t2 + t) * d * self.slope[k]
            + (-2.0 * t3 + 3.0 * t2) * self.h[k + 1]
            + (t3 - t2) * d * self.slope[k + 1]
    }

    /// `dH/dx`.
    pub fn slope(&self, x: f64) -> f64 {
        let (k, d, t) = self.interval(x);
        let t2 = t * t;
        (6.0 * t2 - 6.0 * t) * (self.h[k] - self.h[k + 1]) / d
            + (3.0 * t2 - 4.0 * t + 1.0) * self.slope[k]
            + (3.0 * t2 - 2.0 * t) * self.slope[k + 1]
    }

    /// The heights that bound `H` on `[0, length]`: the rows inside it and the two ends
    /// (the interpolant never leaves the range of its two rows).
    fn bounding_heights(&self, length: f64) -> impl Iterator<Item = f64> + '_ {
        let inside = self
            .x
            .iter()
            .zip(&self.h)
            .filter(move |(x, _)| **x > 0.0 && **x < length)
            .map(|(_, h)| *h);
        inside.chain([self.height(0.0), self.height(length)])
    }

    /// `min H` over `[0, length]`.
    pub fn min_height(&self, length: f64) -> f64 {
        self.bounding_heights(length).fold(f64::INFINITY, f64::min)
    }

    /// `max H` over `[0, length]`.
    pub fn max_height(&self, length: f64) -> f64 {
        self.bounding_heights(length).fold(0.0, f64::max)
    }

    /// The rows inside `(0, length)` where `H` has a local minimum: lower than the row
    /// before, and the next row of another height is higher (a flat bottom counts once, at
    /// its first row).
    pub fn local_minima(&self, length: f64) -> Vec<f64> {
        let n = self.x.len();
        let mut out = Vec::new();
        for k in 1..n - 1 {
            if !(self.x[k] > 0.0 && self.x[k] < length) || self.h[k] >= self.h[k - 1] {
                continue;
            }
            let next = (k + 1..n).map(|j| self.h[j]).find(|&h| h != self.h[k]);
            if next.is_some_and(|h| h > self.h[k]) {
                out.push(self.x[k]);
            }
        }
        out
    }

    /// `∫0^length g(H(x)) dx` by 8-point Gauss–Legendre on four sub-intervals of each row
    /// interval (the interpolant is a cubic there; `g` smooth).
    pub fn integrate(&self, length: f64, g: impl Fn(f64) -> f64) -> f64 {
        const SUB: usize = 4;
        let mut sum = 0.0;
        for k in 0..self.x.len() - 1 {
            let (a, b) = (self.x[k].max(0.0), self.x[k + 1].min(length));
            if b <= a {
                continue;
            }
            let w = (b - a) / SUB as f64;
            for s in 0..SUB {
                let mid = a + (s as f64 + 0.5) * w;
                for (node, weight) in GAUSS_8 {
                    sum += 0.5 * w * weight * g(self.height(mid + 0.5 * w * node));
                }
            }
        }
        sum
    }
}

/// Gauss–Legendre nodes and weights on [−1, 1], 8 points.
const GAUSS_8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// The slopes of the module doc.
fn fritsch_butland_slopes(x: &[f64], h: &[f64]) -> Vec<f64> {
    let n = x.len();
    let dx: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|k| (h[k + 1] - h[k]) / dx[k]).collect();
    if n == 2 {
        return vec![delta[0]; 2];
    }
    let mut d = vec![0.0; n];
    for k in 1..n - 1 {
        if delta[k - 1] * delta[k] > 0.0 {
            let w1 = 2.0 * dx[k] + dx[k - 1];
            let w2 = dx[k] + 2.0 * dx[k - 1];
            d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
        }
    }
    d[0] = end_slope(dx[0], dx[1], delta[0], delta[1]);
    d[n - 1] = end_slope(dx[n - 2], dx[n - 3], delta[n - 2], delta[n - 3]);
    d
}

/// The one-sided three-point slope at an end, `h0` the end interval, `m0` its chord slope.
fn end_slope(h0: f64, h1: f64, m0: f64, m1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if d.signum() != m0.signum() || m0 == 0.0 {
        0.0
    } else if m0.signum() != m1.signum() && d.abs() > 3.0 * m0.abs() {
        3.0 * m0
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(x: &[f64], h: &[f64]) -> WallTable {
        WallTable::new("t.csv".into(), x.to_vec(), h.to_vec()).unwrap()
    }

    #[test]
    fn passes_through_the_rows_with_continuous_slope() {
        let t = table(&[0.0, 1.0, 2.5, 3.0, 4.0], &[2.0, 1.0, 0.5, 0.8, 2.0]);
        for k in 0..5 {
            assert!((t.height(t.x[k]) - t.h[k]).abs() < 1e-15);
            let e = 1e-7;
            if k > 0 && k < 4 {
                let left = t.slope(t.x[k] - e);
                let right = t.slope(t.x[k] + e);
                assert!((left - right).abs() < 1e-5, "slope jumps at row {k}");
            }
        }
        // The slope is the derivative of the height.
        for &x in &[0.3, 1.7, 2.9, 3.5] {
            let e = 1e-6;
            let fd = (t.height(x + e) - t.height(x - e)) / (2.0 * e);
            assert!((fd - t.slope(x)).abs() < 1e-8, "{x}");
        }
    }

    #[test]
    fn a_straight_line_is_reproduced_exactly() {
        let t = table(&[0.0, 0.3, 1.0, 2.2], &[1.0, 1.6, 3.0, 5.4]);
        for &x in &[0.1, 0.5, 1.9] {
            assert!((t.height(x) - (1.0 + 2.0 * x)).abs() < 1e-14);
            assert!((t.slope(x) - 2.0).abs() < 1e-13);
        }
    }

    #[test]
    fn no_overshoot_between_rows_and_a_flat_turn_at_the_data_minimum() {
        // A sharp step: a C² spline would overshoot below 1 and above 2.
        let t = table(&[0.0, 1.0, 1.1, 2.0, 3.0], &[2.0, 2.0, 1.0, 1.0, 1.5]);
        for k in 0..=3000 {
            let x = 3.0 * k as f64 / 3000.0;
            let h = t.height(x);
            assert!((1.0 - 1e-15..=2.0 + 1e-15).contains(&h), "H({x}) = {h}");
        }
        assert_eq!(t.slope[1], 0.0);
        assert_eq!(t.slope[3], 0.0);
        // The flat bottom is one throat, at its first row.
        assert_eq!(t.local_minima(3.0), vec![1.1]);
        assert_eq!(t.min_height(3.0), 1.0);
        assert_eq!(t.max_height(3.0), 2.0);
    }

    #[test]
    fn slopes_agree_with_the_published_formula_on_a_hand_example() {
        // Rows 0, 1, 3 with H 0, 1, 2: δ = 1, 0.5; Δ = 1, 2.
        // d1 = (w1+w2)/(w1/δ0 + w2/δ1), w1 = 2·2+1 = 5, w2 = 2+2 = 4: 9/(5 + 8) = 9/13.
        // d0 = ((2·1+2)·1 − 1·0.5)/3 = 3.5/3; d2 = ((2·2+1)·0.5 − 2·1)/3 = 0.5/3.
        let t = table(&[0.0, 1.0, 3.0], &[1.0, 2.0, 3.0]);
        assert!((t.slope[1] - 9.0 / 13.0).abs() < 1e-15);
        assert!((t.slope[0] - 3.5 / 3.0).abs() < 1e-15);
        assert!((t.slope[2] - 0.5 / 3.0).abs() < 1e-15);
    }

    #[test]
    fn integrates_a_cubic_wall_exactly() {
        // A straight wall H = 1 + x on [0, 2]: ∫ dx/H³ = (1 − 1/9)/2.
        let t = table(&[0.0, 0.5, 2.0], &[1.0, 1.5, 3.0]);
        let v = t.integrate(2.0, |h| h.powi(-3));
        assert!((v - 4.0 / 9.0).abs() < 1e-13, "{v}");
        // Only [0, L] counts.
        let half = t.integrate(1.0, |h| h.powi(-3));
        assert!((half - 0.5 * (1.0 - 0.25)).abs() < 1e-13, "{half}");
    }

    #[test]
    fn bad_tables_are_refused_with_the_row() {
        let bad = |x: &[f64], h: &[f64]| {
            WallTable::new("t.csv".into(), x.to_vec(), h.to_vec()).unwrap_err()
        };
        assert_eq!(bad(&[0.0], &[1.0]).row, None);
        let e = bad(&[0.0, 1.0, 1.0], &[1.0, 1.0, 1.0]);
        assert_eq!(e.row, Some(2));
        assert!(e.message.contains("increase strictly"), "{e}");
        let e = bad(&[0.0, 1.0, 2.0], &[1.0, 0.0, 1.0]);
        assert_eq!(e.row, Some(1));
        assert!(e.message.contains("> 0"), "{e}");
        assert_eq!(bad(&[0.0, f64::NAN], &[1.0, 1.0]).row, Some(1));
        let t = table(&[0.1, 1.0], &[1.0, 1.0]);
        assert!(t
            .covers(1.0)
            .unwrap_err()
            .message
            .contains("not the channel"));
        assert!(table(&[0.0, 1.0], &[1.0, 1.0]).covers(1.0).is_ok());
    }
}
