//! The discrete bending energy (Euler–Bernoulli / Helfrich with zero spontaneous curvature)
//! and its forces and Jacobian, for the closed ring and for the half membrane.
//!
//! The continuous energy per unit depth is `(κ/2)∮ c² ds` (κ in N·m, the energy in J/m); a
//! circle of radius `R` holds `πκ/R`. At node `i` with chords `a = X_i − X_{i−1}`,
//! `b = X_{i+1} − X_i`, the turning angle is `θ_i = atan2(a × b, a · b)`, the dual length
//! `ℓ_i = (|a| + |b|)/2` and the curvature `c_i = θ_i/ℓ_i`; the discrete energy is
//!
//! ```text
//! E_b = (κ/2) Σ_i c_i² ℓ_i = κ Σ_i θ_i² / (|a_i| + |b_i|).
//! ```
//!
//! On the regular `N`-gon inscribed in the circle it is `(πκ/R)·(π/N)/sin(π/N)
//! = πκ/R·(1 + π²/(6N²) + …)`: second order in `1/N`. It depends on the positions only through
//! lengths and angles, so its forces `F = −∇E_b` have zero sum and zero torque.
//!
//! **Half membrane.** The half's energy is half the energy of the mirrored full ring: every
//! interior node counts once (its mirror image holds the same energy) and each end node on
//! the axis half, with its missing neighbour the mirror image `(x, −y)` of its one
//! neighbour. The derivatives follow the mirror through the chain rule, so the half's forces
//! are the full ring's at interior nodes and half of them at the end nodes, as for the
//! elastic forces (module doc of the crate); the end nodes' `y` is constrained as there.
//!
//! The Hessian of a node's energy `e = κθ²/L` (`L = |a| + |b|`) in the chords `u = (a, b)`:
//! with `∇θ = (−J a/|a|², J b/|b|²)` (`J` the rotation by +90°) and `∇L = (â, b̂)`,
//!
//! ```text
//! ∇e = κ (2θ/L ∇θ − θ²/L² ∇L),
//! H_e = κ [2/L ∇θ∇θᵀ − 2θ/L² (∇θ∇Lᵀ + ∇L∇θᵀ) + 2θ²/L³ ∇L∇Lᵀ + 2θ/L H_θ − θ²/L² H_L],
//! ```
//!
//! `H_θ = diag(−H_φ(a), H_φ(b))` with `H_φ(v) = [[2v_x v_y, v_y² − v_x²], [v_y² − v_x², −2v_x v_y]]/|v|⁴`
//! (the Hessian of the polar angle) and `H_L = diag((I − ââᵀ)/|a|, (I − b̂b̂ᵀ)/|b|)`.

use nalgebra::{DMatrix, Matrix2, SMatrix, SVector, Vector2};

/// One node's stencil: the three nodes (previous, centre, next), each as an index into the
/// positions and whether it is the mirror image `(x, −y)` of that node, and the weight of
/// the node's energy (1, or ½ for an end node of the half membrane).
#[derive(Clone, Copy, Debug)]
struct Stencil {
    nodes: [(usize, bool); 3],
    weight: f64,
}

/// The stencils of a closed ring of `n` nodes.
fn ring_stencils(n: usize) -> Vec<Stencil> {
    (0..n)
        .map(|i| Stencil {
            nodes: [((i + n - 1) % n, false), (i, false), ((i + 1) % n, false)],
            weight: 1.0,
        })
        .collect()
}

/// The stencils of the half membrane of `n ≥ 3` nodes (ends on the axis, mirrored).
fn half_stencils(n: usize) -> Vec<Stencil> {
    let mut s = vec![Stencil {
        nodes: [(1, true), (0, false), (1, false)],
        weight: 0.5,
    }];
    s.extend((1..n - 1).map(|i| Stencil {
        nodes: [(i - 1, false), (i, false), (i + 1, false)],
        weight: 1.0,
    }));
    s.push(Stencil {
        nodes: [(n - 2, false), (n - 1, false), (n - 2, true)],
        weight: 0.5,
    });
    s
}

fn stencils(n: usize, closed: bool) -> Vec<Stencil> {
    if closed {
        ring_stencils(n)
    } else {
        half_stencils(n)
    }
}

fn position(x: &[Vector2<f64>], (k, mirrored): (usize, bool)) -> Vector2<f64> {
    if mirrored {
        Vector2::new(x[k].x, -x[k].y)
    } else {
        x[k]
    }
}

fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// `J v`, the rotation by +90°.
fn perp(v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(-v.y, v.x)
}

/// Turning angle at the centre of chords `a`, `b`.
fn turning_angle(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    cross(a, b).atan2(a.dot(&b))
}

/// Curvature `c_i = 2θ_i/(|a| + |b|)` at every node (closed ring or half membrane), 1/m.
pub(crate) fn curvatures(x: &[Vector2<f64>], closed: bool) -> Vec<f64> {
    stencils(x.len(), closed)
        .iter()
        .map(|s| {
            let [p, c, n] = s.nodes.map(|k| position(x, k));
            let (a, b) = (c - p, n - c);
            2.0 * turning_angle(a, b) / (a.norm() + b.norm())
        })
        .collect()
}

/// `E_b = κ Σ_i w_i θ_i²/(|a_i| + |b_i|)`, J/m.
pub(crate) fn energy(x: &[Vector2<f64>], kappa: f64, closed: bool) -> f64 {
    if kappa == 0.0 {
        return 0.0;
    }
    stencils(x.len(), closed)
        .iter()
        .map(|s| {
            let [p, c, n] = s.nodes.map(|k| position(x, k));
            let (a, b) = (c - p, n - c);
            let theta = turning_angle(a, b);
            s.weight * kappa * theta * theta / (a.norm() + b.norm())
        })
        .sum()
}

/// Gradient (in the chords `a`, `b`) of `e = κθ²/L`, and its Hessian if asked.
fn node_derivatives(
    a: Vector2<f64>,
    b: Vector2<f64>,
    kappa: f64,
    hessian: bool,
) -> (SVector<f64, 4>, Option<SMatrix<f64, 4, 4>>) {
    let (la, lb) = (a.norm(), b.norm());
    let l = la + lb;
    let theta = turning_angle(a, b);
    let ga = -perp(a) / (la * la);
    let gb = perp(b) / (lb * lb);
    let grad_theta = SVector::<f64, 4>::new(ga.x, ga.y, gb.x, gb.y);
    let grad_l = SVector::<f64, 4>::new(a.x / la, a.y / la, b.x / lb, b.y / lb);
    let grad = (grad_theta * (2.0 * theta / l) - grad_l * (theta * theta / (l * l))) * kappa;
    if !hessian {
        return (grad, None);
    }
    let h_phi = |v: Vector2<f64>| {
        let r4 = v.norm_squared().powi(2);
        Matrix2::new(
            2.0 * v.x * v.y,
            v.y * v.y - v.x * v.x,
            v.y * v.y - v.x * v.x,
            -2.0 * v.x * v.y,
        ) / r4
    };
    let h_len = |v: Vector2<f64>, lv: f64| {
        let t = v / lv;
        (Matrix2::identity() - t * t.transpose()) / lv
    };
    let mut h_theta = SMatrix::<f64, 4, 4>::zeros();
    h_theta.fixed_view_mut::<2, 2>(0, 0).copy_from(&(-h_phi(a)));
    h_theta.fixed_view_mut::<2, 2>(2, 2).copy_from(&h_phi(b));
    let mut h_l = SMatrix::<f64, 4, 4>::zeros();
    h_l.fixed_view_mut::<2, 2>(0, 0).copy_from(&h_len(a, la));
    h_l.fixed_view_mut::<2, 2>(2, 2).copy_from(&h_len(b, lb));
    let tl = grad_theta * grad_l.transpose();
    let h = (grad_theta * grad_theta.transpose() * (2.0 / l)
        - (tl + tl.transpose()) * (2.0 * theta / (l * l))
        + grad_l * grad_l.transpose() * (2.0 * theta * theta / (l * l * l))
        + h_theta * (2.0 * theta / l)
        - h_l * (theta * theta / (l * l)))
        * kappa;
    (grad, Some(h))
}

/// `∂(a, b)/∂(X_prev, X_centre, X_next)`: `a = X_c − X_p`, `b = X_n − X_c`, per slot the
/// coefficient of the slot's position in `a` and in `b`.
const SLOT_COEFFICIENTS: [(f64, f64); 3] = [(-1.0, 0.0), (1.0, -1.0), (0.0, 1.0)];

/// `diag(1, ±1)`: how a slot's position depends on its node's (the mirror flips `y`).
fn mirror_sign(mirrored: bool) -> Vector2<f64> {
    Vector2::new(1.0, if mirrored { -1.0 } else { 1.0 })
}

/// Bending forces `−∂E_b/∂X_k`, N/m.
pub(crate) fn forces(x: &[Vector2<f64>], kappa: f64, closed: bool) -> Vec<Vector2<f64>> {
    let mut f = vec![Vector2::zeros(); x.len()];
    if kappa == 0.0 {
        return f;
    }
    for s in stencils(x.len(), closed) {
        let [p, c, n] = s.nodes.map(|k| position(x, k));
        let (g, _) = node_derivatives(c - p, n - c, kappa, false);
        let (ga, gb) = (Vector2::new(g[0], g[1]), Vector2::new(g[2], g[3]));
        for (slot, &(node, mirrored)) in s.nodes.iter().enumerate() {
            let (ca, cb) = SLOT_COEFFICIENTS[slot];
            let d = (ga * ca + gb * cb).component_mul(&mirror_sign(mirrored));
            f[node] -= d * s.weight;
        }
    }
    f
}

/// Jacobian `∂F/∂X = −∂²E_b/∂X²` of [`forces`], `2N × 2N` (row/column `2k + c`), N/m².
pub(crate) fn force_jacobian(x: &[Vector2<f64>], kappa: f64, closed: bool) -> DMatrix<f64> {
    let n = x.len();
    let mut jac = DMatrix::zeros(2 * n, 2 * n);
    if kappa == 0.0 {
        return jac;
    }
    for s in stencils(n, closed) {
        let [p, c, q] = s.nodes.map(|k| position(x, k));
        let (_, h) = node_derivatives(c - p, q - c, kappa, true);
        let h = h.expect("asked for the Hessian");
        // Hessian in the chords → in the slots: H_slots[i][j] = Σ coefficients.
        for (i, &(ni, mi)) in s.nodes.iter().enumerate() {
            for (j, &(nj, mj)) in s.nodes.iter().enumerate() {
                let (ai, bi) = SLOT_COEFFICIENTS[i];
                let (aj, bj) = SLOT_COEFFICIENTS[j];
                let block: Matrix2<f64> = h.fixed_view::<2, 2>(0, 0) * (ai * aj)
                    + h.fixed_view::<2, 2>(0, 2) * (ai * bj)
                    + h.fixed_view::<2, 2>(2, 0) * (bi * aj)
                    + h.fixed_view::<2, 2>(2, 2) * (bi * bj);
                let (si, sj) = (mirror_sign(mi), mirror_sign(mj));
                let block = Matrix2::from_diagonal(&si) * block * Matrix2::from_diagonal(&sj);
                let mut target = jac.fixed_view_mut::<2, 2>(2 * ni, 2 * nj);
                target -= block * s.weight;
            }
        }
    }
    jac
}
