//! The membrane's own frame: a C² closed curve through the half ring's nodes and its mirror
//! image, and the closest-point projection of a point onto it, `x ↦ (t, d)` (the curve's
//! parameter at the foot point and the signed normal distance, positive outside), as jets of
//! `(x, y)` to the third derivatives: what the normal-frame kink field (`super::normal`)
//! needs.
//!
//! The curve is `X(t) = (x(t), y(t))` with `t` the chord length from the first node, `x` a
//! cubic spline with zero slope at both ends (even about the axis) and `y` one with zero
//! curvature there (odd about the axis): continued by reflection across the axis it is a
//! closed C² curve of period `2T` (`T` the half ring's chord length).

use super::jet::Jet;
use super::spline::{End, Spline};

/// The half ring as a C² curve (module doc).
#[derive(Clone, Debug)]
pub struct Frame {
    x: Spline,
    y: Spline,
    /// The knots `t_k` (chord length, m).
    pub knots: Vec<f64>,
    /// The half ring's chord length `T` (m).
    pub length: f64,
    /// +1 if the half ring runs counter-clockwise (increasing `t` with the inside on the
    /// left), −1 if clockwise: the outward normal is `orient·(τ_y, −τ_x)`.
    pub orient: f64,
    nodes: Vec<[f64; 2]>,
    grid: NodeGrid,
}

/// The nodes binned on a square grid of the longest chord's width, for the nearest node of a
/// point near the membrane without looking at every node.
#[derive(Clone, Debug)]
struct NodeGrid {
    origin: [f64; 2],
    width: f64,
    shape: [usize; 2],
    /// The nodes of bin `(i, j)`: `order[start[i·shape[1] + j] .. start[…+1]]`.
    start: Vec<usize>,
    order: Vec<usize>,
}

impl NodeGrid {
    fn new(nodes: &[[f64; 2]]) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut width = 0.0f64;
        for (k, p) in nodes.iter().enumerate() {
            for a in 0..2 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
            if k > 0 {
                width = width.max((p[0] - nodes[k - 1][0]).hypot(p[1] - nodes[k - 1][1]));
            }
        }
        // At most about 4n bins, however unequal the chords.
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let width = width
            .max(extent / (2.0 * (nodes.len() as f64).sqrt()))
            .max(1e-300);
        let shape = [0, 1].map(|a| ((hi[a] - lo[a]) / width) as usize + 1);
        let bin = |p: &[f64; 2]| {
            let i = (((p[0] - lo[0]) / width) as usize).min(shape[0] - 1);
            let j = (((p[1] - lo[1]) / width) as usize).min(shape[1] - 1);
            i * shape[1] + j
        };
        let mut start = vec![0usize; shape[0] * shape[1] + 1];
        for p in nodes {
            start[bin(p) + 1] += 1;
        }
        for b in 0..shape[0] * shape[1] {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        let mut order = vec![0usize; nodes.len()];
        for (k, p) in nodes.iter().enumerate() {
            let b = bin(p);
            order[fill[b]] = k;
            fill[b] += 1;
        }
        NodeGrid {
            origin: lo,
            width,
            shape,
            start,
            order,
        }
    }

    /// The node nearest to `(px, py)` (the lowest index among equals, as a scan of all nodes
    /// gives): the bins in rings of growing Chebyshev distance around the point's bin, until
    /// the next ring cannot hold a nearer node.
    fn nearest(&self, nodes: &[[f64; 2]], px: f64, py: f64) -> Option<usize> {
        let ci = ((px - self.origin[0]) / self.width).floor();
        let cj = ((py - self.origin[1]) / self.width).floor();
        let span = self.shape[0].max(self.shape[1]) as f64;
        if !(ci.abs() < 4.0 * span + 4.0 && cj.abs() < 4.0 * span + 4.0) {
            // Far away (or not a number): a scan of all nodes.
            return (0..nodes.len()).min_by(|&a, &b| {
                let da = (nodes[a][0] - px).powi(2) + (nodes[a][1] - py).powi(2);
                let db = (nodes[b][0] - px).powi(2) + (nodes[b][1] - py).powi(2);
                da.total_cmp(&db)
            });
        }
        let (ci, cj) = (ci as i64, cj as i64);
        let rings = span as i64 + ci.abs().max(cj.abs()) + 1;
        let mut best: Option<(f64, usize)> = None;
        for r in 0..=rings {
            for i in (ci - r).max(0)..=(ci + r).min(self.shape[0] as i64 - 1) {
                let mut visit = |j: i64| {
                    if j < 0 || j >= self.shape[1] as i64 {
                        return;
                    }
                    let b = i as usize * self.shape[1] + j as usize;
                    for &k in &self.order[self.start[b]..self.start[b + 1]] {
                        let d = (nodes[k][0] - px).powi(2) + (nodes[k][1] - py).powi(2);
                        let nearer = match best {
                            None => true,
                            Some((e, l)) => d < e || (d == e && k < l),
                        };
                        if nearer {
                            best = Some((d, k));
                        }
                    }
                };
                if i == ci - r || i == ci + r {
                    for j in cj - r..=cj + r {
                        visit(j);
                    }
                } else {
                    visit(cj - r);
                    if r > 0 {
                        visit(cj + r);
                    }
                }
            }
            // Every bin of ring r + 1 or beyond is at least r widths away.
            if let Some((d, _)) = best {
                let reach = r as f64 * self.width;
                if d < reach * reach {
                    break;
                }
            }
        }
        best.map(|(_, k)| k)
    }
}

impl Frame {
    /// Through the nodes `points` (first and last on the axis, `y ≥ 0`).
    pub fn new(points: &[[f64; 2]]) -> Self {
        let n = points.len();
        let mut knots = vec![0.0; n];
        for k in 1..n {
            let (p, q) = (points[k - 1], points[k]);
            knots[k] = knots[k - 1] + (q[0] - p[0]).hypot(q[1] - p[1]);
        }
        let xs: Vec<f64> = points.iter().map(|p| p[0]).collect();
        let ys: Vec<f64> = points.iter().map(|p| p[1]).collect();
        let x = Spline::new(&knots, &xs, End::Slope(0.0), End::Slope(0.0));
        let y = Spline::new(&knots, &ys, End::Natural, End::Natural);
        // Signed area of the half ring closed along the axis.
        let area: f64 = (0..n)
            .map(|k| {
                let (p, q) = (points[k], points[(k + 1) % n]);
                0.5 * (p[0] * q[1] - q[0] * p[1])
            })
            .sum();
        Frame {
            x,
            y,
            length: knots[n - 1],
            knots,
            orient: area.signum(),
            nodes: points.to_vec(),
            grid: NodeGrid::new(points),
        }
    }

    /// `x` and `y` with their first three derivatives at any `t` in `[−T, 2T]`, the curve
    /// continued by reflection across the axis.
    pub fn eval(&self, t: f64) -> ([f64; 4], [f64; 4]) {
        let (s, mirrored) = if t < 0.0 {
            (-t, true)
        } else if t > self.length {
            (2.0 * self.length - t, true)
        } else {
            (t, false)
        };
        // x and y share their knots: one search for both.
        let k = self.x.interval(s);
        let (x, y) = (self.x.eval_in(k, s), self.y.eval_in(k, s));
        if !mirrored {
            return (x, y);
        }
        // x(t) = x(s), y(t) = −y(s) with ds/dt = −1.
        ([x[0], -x[1], x[2], -x[3]], [-y[0], y[1], -y[2], y[3]])
    }

    /// The foot point's parameter `t` and the signed distance `d` (m, positive outside) of
    /// `(px, py)`, by Newton's method from the nearest node. `None` if Newton's method does not
    /// settle.
    pub fn project(&self, px: f64, py: f64) -> Option<(f64, f64)> {
        let k = self.grid.nearest(&self.nodes, px, py)?;
        let (lo, hi) = (
            if k == 0 {
                -self.knots[1]
            } else {
                self.knots[k - 1]
            },
            if k + 1 == self.knots.len() {
                2.0 * self.length - self.knots[k - 1]
            } else {
                self.knots[k + 1]
            },
        );
        let t = foot_parameter(
            &|t| self.eval(t),
            px,
            py,
            self.knots[k],
            lo,
            hi,
            self.length,
        )?;
        let (x, y) = self.eval(t);
        let speed = x[1].hypot(y[1]);
        let d = self.orient * ((px - x[0]) * y[1] - (py - y[0]) * x[1]) / speed;
        Some((t, d))
    }

    /// `t` and `d` of the point `(px, py)` as jets of `(x, y)` (from its foot point `t0`,
    /// [`Frame::project`]): two Newton steps in jet arithmetic on `(X(t) − x)·X'(t) = 0`, each
    /// more than doubling the orders that are right.
    pub fn project_jet(&self, px: f64, py: f64, t0: f64) -> (Jet, Jet) {
        let (xj, yj) = (Jet::variable(px, 0), Jet::variable(py, 1));
        let (x, y) = self.eval(t0);
        let t = foot_jet(&x, &y, px, py, t0);
        let at = |t: &Jet, f: [f64; 4]| t.compose(f);
        // The compositions above expand about t0 with the cubic's derivatives there, exact
        // within the knot interval of t0.
        let cx = at(&t, x);
        let cy = at(&t, y);
        let dx = at(&t, [x[1], x[2], x[3], 0.0]);
        let dy = at(&t, [y[1], y[2], y[3], 0.0]);
        let speed = dx.mul(&dx).add_scaled(1.0, &dy.mul(&dy)).sqrt();
        let cross = xj
            .add_scaled(-1.0, &cx)
            .mul(&dy)
            .add_scaled(-1.0, &yj.add_scaled(-1.0, &cy).mul(&dx));
        (t, cross.mul(&speed.recip()).scale(self.orient))
    }

    /// The nodes (m).
    pub fn nodes(&self) -> &[[f64; 2]] {
        &self.nodes
    }
}

/// The foot point's parameter on the curve `eval` (values and three derivatives of x and y)
/// of `(px, py)`, by Newton's method on `(X(t) − x)·X'(t) = 0` from `start` within
/// `[lo, hi]`; `scale` the curve's parameter length. `None` if it does not settle inside.
pub(super) fn foot_parameter(
    eval: &dyn Fn(f64) -> ([f64; 4], [f64; 4]),
    px: f64,
    py: f64,
    start: f64,
    lo: f64,
    hi: f64,
    scale: f64,
) -> Option<f64> {
    let mut t = start;
    for _ in 0..50 {
        let (x, y) = eval(t);
        let (ex, ey) = (x[0] - px, y[0] - py);
        let g = ex * x[1] + ey * y[1];
        let gt = x[1] * x[1] + y[1] * y[1] + ex * x[2] + ey * y[2];
        let step = if gt > 0.0 {
            g / gt
        } else {
            g / (x[1] * x[1] + y[1] * y[1])
        };
        let next = (t - step).clamp(lo, hi);
        // Quadratic convergence: a step below 1e-12·T leaves the next below round-off.
        if (next - t).abs() <= 1e-12 * scale && next > lo && next < hi {
            return Some(next);
        }
        t = next;
    }
    None
}

/// The foot point's parameter as a jet of `(x, y)`, from its value `t0` and the curve's
/// values and derivatives `x`, `y` there (as many as given, up to the fifth; the missing ones
/// zero, as for a cubic piece): two Newton steps in jet arithmetic on
/// `(X(t) − x)·X'(t) = 0`, each more than doubling the orders that are right.
pub(super) fn foot_jet(x: &[f64], y: &[f64], px: f64, py: f64, t0: f64) -> Jet {
    let derivative = |f: &[f64], p: usize| -> [f64; 4] {
        let g = |k: usize| f.get(k).copied().unwrap_or(0.0);
        [g(p), g(p + 1), g(p + 2), g(p + 3)]
    };
    let (xj, yj) = (Jet::variable(px, 0), Jet::variable(py, 1));
    let mut t = Jet::constant(t0);
    for _ in 0..2 {
        let cx = t.compose(derivative(x, 0));
        let cy = t.compose(derivative(y, 0));
        let dx = t.compose(derivative(x, 1));
        let dy = t.compose(derivative(y, 1));
        let ddx = t.compose(derivative(x, 2));
        let ddy = t.compose(derivative(y, 2));
        let ex = cx.add_scaled(-1.0, &xj);
        let ey = cy.add_scaled(-1.0, &yj);
        let g = ex.mul(&dx).add_scaled(1.0, &ey.mul(&dy));
        let gt = dx
            .mul(&dx)
            .add_scaled(1.0, &dy.mul(&dy))
            .add_scaled(1.0, &ex.mul(&ddx))
            .add_scaled(1.0, &ey.mul(&ddy));
        t = t.add_scaled(-1.0, &g.mul(&gt.recip()));
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The binned search finds the node a scan of all nodes finds, for points near and far
    /// from a ring of unequal chords.
    #[test]
    fn the_binned_nearest_node_is_the_scanned_one() {
        let n = 97;
        let nodes: Vec<[f64; 2]> = (0..n)
            .map(|i| {
                let t = std::f64::consts::PI * (i as f64 / (n - 1) as f64).powf(1.3);
                let r = 1.0 + 0.3 * (3.0 * t).cos();
                [2.0 + r * t.cos(), 0.6 * r * t.sin()]
            })
            .collect();
        let grid = NodeGrid::new(&nodes);
        let scan = |px: f64, py: f64| {
            (0..n).min_by(|&a, &b| {
                let da = (nodes[a][0] - px).powi(2) + (nodes[a][1] - py).powi(2);
                let db = (nodes[b][0] - px).powi(2) + (nodes[b][1] - py).powi(2);
                da.total_cmp(&db)
            })
        };
        let mut checked = 0;
        for i in 0..=120 {
            for j in 0..=60 {
                let (px, py) = (-3.0 + 10.0 * i as f64 / 120.0, -2.0 + 5.0 * j as f64 / 60.0);
                assert_eq!(
                    grid.nearest(&nodes, px, py),
                    scan(px, py),
                    "at ({px}, {py})"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 121 * 61);
    }
}
