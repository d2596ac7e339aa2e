//! The quasi-interpolating cubic B-spline of one direction of the stream function
//! (`coupling.stream_spline = "quasi-interpolating"`; docs/PHYSICS.md §7, docs/STUDIES.md §3,
//! "A smoothing spline for the stream function"). The FEniCSx fluid builds the same operators
//! (`fenicsx_fluid/stream_function.py`, `QuasiSpline`), checked against the shared vectors.
//!
//! The interpolating spline (`spline`) passes through the vertex values, so its kernel changes
//! shape with a point's position in its cell, and the immersed boundary's error with it (the
//! grid-position part of docs/STUDIES.md §3). The cubic B-spline with control points `c_i`
//! has the same kernel everywhere; its nodal value and slope are
//!
//! ```text
//! Ψ_i = (c_{i−1} + 4 c_i + c_{i+1})/6,   Ψ'_i = (c_{i+1} − c_{i−1})/2,
//! ```
//!
//! and with the quasi-interpolant control points `c_i = (−f_{i−1} + 8 f_i − f_{i+1})/6` the
//! composed stencils are `(−1, 4, 30, 4, −1)/36` for the value and `(1, −8, 0, 8, −1)/12` for
//! the slope: exact for cubics (the slope for quartics). The data and the control points are
//! continued past each end by one ghost node ([`Ghost`]), so the rows within two nodes of an
//! end are exact only for what the ghost rule keeps.
//!
//! The spline is linear in the data; [`QuasiSpline`] holds its value and slope operators as
//! sparse rows (five entries inside) and applies them and their transposes (the adjoint
//! spreading).

/// How the data continue past an end: by one ghost node `f_{−1}` (and `f_n` at the far end).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ghost {
    /// `f_{−1} = −f_1`: odd about the end node (the stream function on the symmetry axis,
    /// where `f_0 = 0`): the value there stays 0 and the second derivative vanishes.
    Odd,
    /// `f_{−1} = f_1`: even, zero slope at the end (a no-slip wall, `∂ψ/∂n = 0`).
    Even,
    /// `f_{−1} = 2f_0 − f_1`: linear continuation (the inlet and the outlet).
    Linear,
    /// A no-slip wall kept a streamline: zero slope at the end node *and* the value there
    /// equal to the data's. The control points are continued evenly and the end's control
    /// point is set to `c_0 = (3f_0 − c_1)/2`, the one that makes `Ψ_0 = (2c_1 + 4c_0)/6 =
    /// f_0`. ([`Ghost::Even`] keeps the zero slope only: its `Ψ_0` mixes in the row inside,
    /// so the wall is not a streamline of it.)
    Wall,
}

/// Sparse rows: `(column, weight)`.
type Rows = Vec<Vec<(usize, f64)>>;

/// The value and slope operators of the quasi-interpolating cubic B-spline on `n`
/// unit-spaced nodes.
#[derive(Clone, Debug)]
pub struct QuasiSpline {
    value: Rows,
    slope: Rows,
}

/// The ghost continuation: row `r` of the `(n + 2) × n` matrix taking the data to the nodes
/// `−1, 0, …, n` (row `r` is node `r − 1`).
fn extension(n: usize, start: Ghost, end: Ghost, r: usize) -> Vec<(usize, f64)> {
    let ghost = |g: Ghost, end_node: usize, inner: usize| match g {
        Ghost::Odd => vec![(inner, -1.0)],
        Ghost::Even | Ghost::Wall => vec![(inner, 1.0)],
        Ghost::Linear => vec![(end_node, 2.0), (inner, -1.0)],
    };
    match r {
        0 => ghost(start, 0, 1),
        r if r == n + 1 => ghost(end, n - 1, n - 2),
        r => vec![(r - 1, 1.0)],
    }
}

/// Merges duplicate columns of a row and drops zeros.
fn merged(mut row: Vec<(usize, f64)>) -> Vec<(usize, f64)> {
    row.sort_by_key(|&(j, _)| j);
    let mut out: Vec<(usize, f64)> = Vec::with_capacity(row.len());
    for (j, w) in row {
        match out.last_mut() {
            Some((k, v)) if *k == j => *v += w,
            _ => out.push((j, w)),
        }
    }
    out.retain(|&(_, w)| w != 0.0);
    out
}

/// The `n × n` operator of the three-point stencil `w` on the ghost-continued data.
fn stencil(n: usize, start: Ghost, end: Ghost, w: [f64; 3]) -> Rows {
    (0..n)
        .map(|i| {
            merged(
                (0..3)
                    .flat_map(|k| {
                        extension(n, start, end, i + k)
                            .into_iter()
                            .map(move |(j, e)| (j, w[k] * e))
                    })
                    .collect(),
            )
        })
        .collect()
}

/// `a · b` of two sparse square operators.
fn product(a: &Rows, b: &Rows) -> Rows {
    a.iter()
        .map(|row| {
            merged(
                row.iter()
                    .flat_map(|&(k, w)| b[k].iter().map(move |&(j, v)| (j, w * v)))
                    .collect(),
            )
        })
        .collect()
}

fn apply(a: &Rows, x: &[f64]) -> Vec<f64> {
    a.iter()
        .map(|row| row.iter().map(|&(j, w)| w * x[j]).sum())
        .collect()
}

fn add_transpose(a: &Rows, y: &[f64], out: &mut [f64]) {
    for (row, &yi) in a.iter().zip(y) {
        for &(j, w) in row {
            out[j] += w * yi;
        }
    }
}

impl QuasiSpline {
    /// The spline on `nodes` nodes with the ghost rules `start` (before node 0) and `end`
    /// (after the last node).
    ///
    /// # Panics
    /// With fewer than 3 nodes (a ghost needs the node next to the end).
    pub fn new(nodes: usize, start: Ghost, end: Ghost) -> Self {
        assert!(
            nodes >= 3,
            "a quasi-interpolating spline needs 3 nodes, got {nodes}"
        );
        let mut control = stencil(nodes, start, end, [-1.0 / 6.0, 8.0 / 6.0, -1.0 / 6.0]);
        // A wall's control point: (3 f_end − c_inner)/2.
        for (g, end_node, inner) in [(start, 0, 1), (end, nodes - 1, nodes - 2)] {
            if g == Ghost::Wall {
                let row = merged(
                    std::iter::once((end_node, 1.5))
                        .chain(control[inner].iter().map(|&(j, w)| (j, -0.5 * w)))
                        .collect(),
                );
                control[end_node] = row;
            }
        }
        let value = stencil(nodes, start, end, [1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0]);
        let slope = stencil(nodes, start, end, [-0.5, 0.0, 0.5]);
        QuasiSpline {
            value: product(&value, &control),
            slope: product(&slope, &control),
        }
    }

    pub fn nodes(&self) -> usize {
        self.value.len()
    }

    /// The spline's values at the nodes.
    pub fn values(&self, f: &[f64]) -> Vec<f64> {
        apply(&self.value, f)
    }

    /// The spline's slopes at the nodes.
    pub fn slopes(&self, f: &[f64]) -> Vec<f64> {
        apply(&self.slope, f)
    }

    /// `f̄ += Vᵀ v̄`, the transpose of [`QuasiSpline::values`].
    pub fn add_values_transpose(&self, v_bar: &[f64], f_bar: &mut [f64]) {
        add_transpose(&self.value, v_bar, f_bar);
    }

    /// `f̄ += Dᵀ s̄`, the transpose of [`QuasiSpline::slopes`].
    pub fn add_slopes_transpose(&self, s_bar: &[f64], f_bar: &mut [f64]) {
        add_transpose(&self.slope, s_bar, f_bar);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: usize = 12;

    fn samples(p: impl Fn(f64) -> f64) -> Vec<f64> {
        (0..N).map(|k| p(k as f64)).collect()
    }

    #[test]
    fn the_interior_stencils_are_the_quasi_interpolants() {
        let s = QuasiSpline::new(N, Ghost::Linear, Ghost::Linear);
        let value = [-1.0, 4.0, 30.0, 4.0, -1.0].map(|w| w / 36.0);
        let slope = [1.0, -8.0, 0.0, 8.0, -1.0].map(|w| w / 12.0);
        for i in 2..N - 2 {
            let expect = |w: [f64; 5]| -> Vec<(usize, f64)> {
                (0..5)
                    .filter(|&k| w[k] != 0.0)
                    .map(|k| (i + k - 2, w[k]))
                    .collect()
            };
            for (got, want) in [(&s.value[i], expect(value)), (&s.slope[i], expect(slope))] {
                assert_eq!(got.len(), want.len(), "row {i}: {got:?}");
                for (&(j, w), &(k, v)) in got.iter().zip(&want) {
                    assert_eq!(j, k);
                    assert!((w - v).abs() < 1e-15, "row {i}: {got:?}");
                }
            }
        }
    }

    #[test]
    fn cubics_are_reproduced_away_from_the_ends_and_quartic_slopes_too() {
        let s = QuasiSpline::new(N, Ghost::Linear, Ghost::Linear);
        let p = |t: f64| 0.3 - 1.2 * t + 0.7 * t * t - 0.05 * t.powi(3);
        let dp = |t: f64| -1.2 + 1.4 * t - 0.15 * t * t;
        let (v, d) = (s.values(&samples(p)), s.slopes(&samples(p)));
        for i in 2..N - 2 {
            assert!((v[i] - p(i as f64)).abs() < 1e-12, "value at {i}");
            assert!((d[i] - dp(i as f64)).abs() < 1e-12, "slope at {i}");
        }
        let q = |t: f64| t.powi(4) / 100.0;
        let d = s.slopes(&samples(q));
        for i in 2..N - 2 {
            assert!(
                (d[i] - 0.04 * (i as f64).powi(3)).abs() < 1e-12,
                "quartic slope at {i}"
            );
        }
        // The interior value stencil is not exact for a quartic: its error is the
        // quasi-interpolant's fourth-order term, Σ w_k k⁴/24 · f'''' = −f''''/36.
        let v = s.values(&samples(q));
        assert!((v[5] - q(5.0) + 0.24 / 36.0).abs() < 1e-12);
    }

    #[test]
    fn linear_ghosts_reproduce_linear_data_everywhere() {
        let s = QuasiSpline::new(N, Ghost::Linear, Ghost::Linear);
        let f = samples(|t| 2.0 - 0.5 * t);
        for (i, (v, d)) in s.values(&f).iter().zip(s.slopes(&f)).enumerate() {
            assert!((v - (2.0 - 0.5 * i as f64)).abs() < 1e-14, "value at {i}");
            assert!((d + 0.5).abs() < 1e-14, "slope at {i}");
        }
    }

    #[test]
    fn an_odd_start_keeps_zero_and_odd_data_and_an_even_end_has_zero_slope() {
        let s = QuasiSpline::new(N, Ghost::Odd, Ghost::Even);
        // Odd data about node 0 (f_0 = 0): its value there stays 0, a line keeps its slope.
        let line = samples(|t| 0.7 * t);
        assert!(s.values(&line)[0].abs() < 1e-15);
        assert!((s.slopes(&line)[0] - 0.7).abs() < 1e-14);
        let odd_cubic = samples(|t| t - 0.01 * t.powi(3));
        assert!(s.values(&odd_cubic)[0].abs() < 1e-15);
        // Any data: zero slope at the even end.
        let any = samples(|t| (0.9 * t).sin() + 0.1 * t);
        assert!(s.slopes(&any)[N - 1].abs() < 1e-15);
    }

    #[test]
    fn a_wall_end_keeps_the_value_and_a_zero_slope_and_the_interior_exactness() {
        let s = QuasiSpline::new(N, Ghost::Odd, Ghost::Wall);
        let any = samples(|t| (0.9 * t).sin() + 0.1 * t);
        assert!((s.values(&any)[N - 1] - any[N - 1]).abs() < 1e-14);
        assert!(s.slopes(&any)[N - 1].abs() < 1e-14);
        let p = |t: f64| 0.3 * t - 0.02 * t.powi(3);
        let v = s.values(&samples(p));
        for (i, v) in v.iter().enumerate().take(N - 3).skip(2) {
            assert!((v - p(i as f64)).abs() < 1e-12, "value at {i}");
        }
        let both = QuasiSpline::new(N, Ghost::Wall, Ghost::Wall);
        let v = both.values(&any);
        assert!((v[0] - any[0]).abs() < 1e-14 && (v[N - 1] - any[N - 1]).abs() < 1e-14);
    }

    #[test]
    fn the_transposes_are_the_transposes() {
        for (start, end) in [
            (Ghost::Odd, Ghost::Even),
            (Ghost::Even, Ghost::Even),
            (Ghost::Linear, Ghost::Linear),
            (Ghost::Odd, Ghost::Wall),
            (Ghost::Wall, Ghost::Wall),
        ] {
            let s = QuasiSpline::new(N, start, end);
            let f = samples(|t| (1.3 * t).cos() + 0.2 * t);
            let g = samples(|t| (0.4 * t).sin() - 0.05 * t * t);
            let mut vt = vec![0.0; N];
            let mut dt = vec![0.0; N];
            s.add_values_transpose(&g, &mut vt);
            s.add_slopes_transpose(&g, &mut dt);
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a * b).sum::<f64>();
            assert!((dot(&s.values(&f), &g) - dot(&f, &vt)).abs() < 1e-13);
            assert!((dot(&s.slopes(&f), &g) - dot(&f, &dt)).abs() < 1e-13);
        }
    }
}
