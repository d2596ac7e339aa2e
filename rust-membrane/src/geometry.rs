//! Geometry of the capsule from its simulated half membrane, and the optional
//! area-conserving correction.
//!
//! Every quantity here is of the **whole** capsule, which is the half membrane and its mirror
//! image in `y = 0`: the area is twice the area between the half polyline and the axis, the
//! perimeter twice the length of the half polyline, the centroid lies on the axis.
//!
//! The area between the polyline and the axis is the sum of the trapezoids under its
//! segments, `A_half = ½ Σ_j (x_j − x_{j+1})(y_j + y_{j+1})` (positive for nodes running
//! counter-clockwise from the front through the upper half): the shoelace formula of the
//! polygon closed by the axis, exact for any polyline, and equal to half the shoelace area of
//! the mirrored full ring when the end nodes are on the axis.

use super::{Membrane, MembraneError};
use nalgebra::Vector2;

/// Area of the WHOLE capsule, m²: twice the area of the half polygon closed along `y = 0`,
/// `Σ_j (x_j − x_{j+1})(y_j + y_{j+1})`.
pub fn enclosed_area(x: &[Vector2<f64>]) -> f64 {
    x.windows(2)
        .map(|w| (w[0].x - w[1].x) * (w[0].y + w[1].y))
        .sum()
}

/// Perimeter of the WHOLE capsule, m: twice the length of the half polyline.
pub fn perimeter(x: &[Vector2<f64>]) -> f64 {
    2.0 * x.windows(2).map(|w| (w[1] - w[0]).norm()).sum::<f64>()
}

/// Area centroid of the WHOLE capsule, m: `(x̄, 0)` with `x̄` the centroid of the half
/// polygon closed along the axis (the mirror image has the same `x̄`).
pub fn centroid(x: &[Vector2<f64>]) -> Vector2<f64> {
    // Shoelace centroid of the polygon X_0 … X_{N−1}, (x_{N−1}, 0), (x_0, 0).
    let mut polygon = x.to_vec();
    if let (Some(first), Some(last)) = (x.first(), x.last()) {
        polygon.push(Vector2::new(last.x, 0.0));
        polygon.push(Vector2::new(first.x, 0.0));
    }
    let n = polygon.len();
    let (mut twice_area, mut moment) = (0.0, 0.0);
    for i in 0..n {
        let (p, q) = (polygon[i], polygon[(i + 1) % n]);
        let c = p.x * q.y - q.x * p.y;
        twice_area += c;
        moment += (p.x + q.x) * c;
    }
    Vector2::new(moment / (3.0 * twice_area), 0.0)
}

/// Largest x of the membrane (the front; not necessarily node 0 once it deforms), m.
pub fn front_x(x: &[Vector2<f64>]) -> f64 {
    x.iter().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max)
}

/// Smallest x of the membrane (the rear), m.
pub fn rear_x(x: &[Vector2<f64>]) -> f64 {
    x.iter().map(|p| p.x).fold(f64::INFINITY, f64::min)
}

/// Largest segment tension `max_j T_j`, Pa.
pub fn max_tension(m: &Membrane, x: &[Vector2<f64>]) -> f64 {
    m.tensions(x).into_iter().fold(f64::NEG_INFINITY, f64::max)
}

/// Largest absolute discrete curvature `max_i |c_i|` of the half membrane
/// ([`Membrane::curvatures`]), 1/m.
pub fn max_curvature(x: &[Vector2<f64>]) -> f64 {
    super::bending::curvatures(x, false)
        .into_iter()
        .fold(0.0, |m, c| m.max(c.abs()))
}

/// Unit outward normals at the nodes of the half membrane: at an interior node, the normal of
/// the chord `X_{j+1} − X_{j−1}` rotated clockwise, `(t_y, −t_x)/|t|`; at an end node, the
/// same with its mirror neighbour, which is `(±1, 0)`: along the axis, so the end nodes stay
/// on it.
fn node_normals(x: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
    let n = x.len();
    let perp = |t: Vector2<f64>| Vector2::new(t.y, -t.x).normalize();
    (0..n)
        .map(|j| match j {
            // Chord from the mirror of X_1 to X_1 is (0, 2 y_1).
            0 => Vector2::new(x[1].y.signum(), 0.0),
            // Chord from X_{N−2} to its mirror is (0, −2 y_{N−2}).
            j if j == n - 1 => Vector2::new(-x[n - 2].y.signum(), 0.0),
            j => perp(x[j + 1] - x[j - 1]),
        })
        .collect()
}

/// Optional area-conserving correction: move the points along their discrete normals by one
/// uniform distance (Newton on the area, end nodes stay on the axis) so that the enclosed
/// area equals `target`, m².
///
/// If the correction is impossible (fewer than 3 points, `target` not positive, no shift
/// reaches it) the positions come back unchanged; [`try_correct_area`] says why.
pub fn correct_area(x: &[Vector2<f64>], target: f64) -> Vec<Vector2<f64>> {
    try_correct_area(x, target).unwrap_or_else(|_| x.to_vec())
}

/// [`correct_area`] that reports failure. With unit normals `n_j` fixed at the current
/// shape, the area of `X + δ n` is exactly the quadratic
/// `A(δ) = Σ_j (dx_j + δ dn_j)(sy_j + δ sn_j)` (`dx_j = x_j − x_{j+1}`, `sy_j = y_j + y_{j+1}`,
/// `dn_j`, `sn_j` likewise of the normals); Newton from `δ = 0` converges to the root nearest
/// the current shape to rounding (residual ≤ 1e-13 relative).
pub fn try_correct_area(
    x: &[Vector2<f64>],
    target: f64,
) -> Result<Vec<Vector2<f64>>, MembraneError> {
    let fail = |reason: String| MembraneError::AreaCorrection { target, reason };
    if x.len() < 3 {
        return Err(MembraneError::PointCount {
            what: "area correction",
            got: x.len(),
            expected: "at least 3".into(),
        });
    }
    if !(target > 0.0 && target.is_finite()) {
        return Err(fail("the target area must be finite and > 0".into()));
    }
    let normals = node_normals(x);
    // A(δ) = a0 + a1 δ + a2 δ².
    let (mut a1, mut a2) = (0.0, 0.0);
    for j in 0..x.len() - 1 {
        let (dx, sy) = (x[j].x - x[j + 1].x, x[j].y + x[j + 1].y);
        let (dn, sn) = (
            normals[j].x - normals[j + 1].x,
            normals[j].y + normals[j + 1].y,
        );
        a1 += dx * sn + dn * sy;
        a2 += dn * sn;
    }
    shift_to_area(x, &normals, (a1, a2), target, enclosed_area)
}

/// Newton from `δ = 0` on `area(X + δ n) = target`, the area being exactly
/// `A(0) + a1 δ + a2 δ²` along the fixed normals (the half ring's [`try_correct_area`] and the
/// closed ring's [`try_correct_ring_area`], each with its own polygon's area).
fn shift_to_area(
    x: &[Vector2<f64>],
    normals: &[Vector2<f64>],
    (a1, a2): (f64, f64),
    target: f64,
    area: fn(&[Vector2<f64>]) -> f64,
) -> Result<Vec<Vector2<f64>>, MembraneError> {
    let fail = |reason: String| MembraneError::AreaCorrection { target, reason };
    let shifted = |delta: f64| -> Vec<Vector2<f64>> {
        x.iter().zip(normals).map(|(p, n)| p + n * delta).collect()
    };
    let mut delta = 0.0;
    for _ in 0..60 {
        let residual = area(&shifted(delta)) - target;
        if residual.abs() <= 1e-13 * target {
            return Ok(shifted(delta));
        }
        let slope = a1 + 2.0 * a2 * delta;
        if slope == 0.0 || !slope.is_finite() {
            return Err(fail(format!(
                "the area does not change along the normals at shift {delta:e} m"
            )));
        }
        delta -= residual / slope;
        if !delta.is_finite() {
            break;
        }
    }
    Err(fail(format!(
        "Newton on the normal shift did not converge (area {:e} m²)",
        area(x)
    )))
}

// ---------------------------------------------------------------------------------------
// The closed ring of the full channel (`FullRing`): the polygon is the ring itself, no mirror.
// ---------------------------------------------------------------------------------------

/// Area of a closed ring (its shoelace area, positive counter-clockwise), m²:
/// `½ Σ_j (x_j y_{j+1} − x_{j+1} y_j)`, indices mod N. For the mirror image of a half ring
/// it equals [`enclosed_area`] of the half to rounding.
pub fn ring_area(x: &[Vector2<f64>]) -> f64 {
    let n = x.len();
    0.5 * (0..n)
        .map(|j| {
            let (p, q) = (x[j], x[(j + 1) % n]);
            p.x * q.y - q.x * p.y
        })
        .sum::<f64>()
}

/// Perimeter of a closed ring (closing segment included), m.
pub fn ring_perimeter(x: &[Vector2<f64>]) -> f64 {
    let n = x.len();
    (0..n).map(|j| (x[(j + 1) % n] - x[j]).norm()).sum()
}

/// Area centroid `(x̄, ȳ)` of the polygon of a closed ring, m.
pub fn ring_centroid(x: &[Vector2<f64>]) -> Vector2<f64> {
    let n = x.len();
    let (mut twice_area, mut mx, mut my) = (0.0, 0.0, 0.0);
    for j in 0..n {
        let (p, q) = (x[j], x[(j + 1) % n]);
        let c = p.x * q.y - q.x * p.y;
        twice_area += c;
        mx += (p.x + q.x) * c;
        my += (p.y + q.y) * c;
    }
    Vector2::new(mx / (3.0 * twice_area), my / (3.0 * twice_area))
}

/// Largest absolute discrete curvature `max_i |c_i|` of a closed ring, 1/m.
pub fn ring_max_curvature(x: &[Vector2<f64>]) -> f64 {
    super::bending::curvatures(x, true)
        .into_iter()
        .fold(0.0, |m, c| m.max(c.abs()))
}

/// [`try_correct_area`] for a closed ring: every node moves along its outward chord normal
/// `(t_y, −t_x)/|t|`, `t = X_{j+1} − X_{j−1}` (indices mod N), by one uniform distance δ
/// found by Newton on the exact quadratic `A(δ)` of the shoelace area.
pub fn try_correct_ring_area(
    x: &[Vector2<f64>],
    target: f64,
) -> Result<Vec<Vector2<f64>>, MembraneError> {
    let fail = |reason: String| MembraneError::AreaCorrection { target, reason };
    let n = x.len();
    if n < 3 {
        return Err(MembraneError::PointCount {
            what: "area correction",
            got: n,
            expected: "at least 3".into(),
        });
    }
    if !(target > 0.0 && target.is_finite()) {
        return Err(fail("the target area must be finite and > 0".into()));
    }
    let normals: Vec<Vector2<f64>> = (0..n)
        .map(|j| {
            let t = x[(j + 1) % n] - x[(j + n - 1) % n];
            Vector2::new(t.y, -t.x).normalize()
        })
        .collect();
    // A(δ) = A(0) + a1 δ + a2 δ² with the shoelace of X + δ n.
    let cross = |p: Vector2<f64>, q: Vector2<f64>| p.x * q.y - q.x * p.y;
    let (mut a1, mut a2) = (0.0, 0.0);
    for j in 0..n {
        let k = (j + 1) % n;
        a1 += 0.5 * (cross(x[j], normals[k]) + cross(normals[j], x[k]));
        a2 += 0.5 * cross(normals[j], normals[k]);
    }
    shift_to_area(x, &normals, (a1, a2), target, ring_area)
}
