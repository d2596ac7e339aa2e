//! The full closed ring: the whole capsule, both halves, with the same elastic segments and
//! bending energy as the half membrane (one kernel each, `membrane::elastic` and
//! `membrane::bending`, on a closed loop).
//!
//! It is the membrane of a capsule in the **full channel** (`channel.domain = "full"`, or
//! `"auto"` with a capsule off the axis): no node is on a symmetry plane, so Eq. 15 does not
//! apply and every node moves freely (Eq. 11) under the Eq. 18 forces
//! `F_k = h (T_k t_k − T_{k−1} t_{k−1})` of the closed loop. It is also the reference the
//! half-domain treatment of the symmetry plane (Eq. 15) is checked against, and the natural
//! object for the invariance tests (zero net force and torque, translation and rotation).
//!
//! **Points.** A case's `capsule.points` is the node count of the half ring (`N` nodes over
//! the half circle, `N − 1` segments of the angle `π/(N−1)`); the closed ring of the same
//! capsule keeps that spacing and has `2(N − 1)` nodes ([`FullRing::from_capsule`]): the half
//! circle's nodes and their mirror images, so that a capsule on the axis is, at t = 0, exactly
//! the mirrored half ring.

use super::bending;
use super::elastic::{self, Topology};
use super::{positive, Membrane, MembraneError, MembraneParams};
use nalgebra::{DMatrix, Vector2};
use std::f64::consts::PI;

/// A closed membrane of `N` nodes and `N` segments; segment `j` joins node `j` to node
/// `(j+1) mod N`.
#[derive(Clone, Debug, PartialEq)]
pub struct FullRing {
    /// Unstressed length ℓ0 of each segment, m.
    pub rest_lengths: Vec<f64>,
    pub params: MembraneParams,
}

impl FullRing {
    /// Checked constructor: at least 3 segments, every rest length finite and positive.
    pub fn new(rest_lengths: Vec<f64>, params: MembraneParams) -> Result<Self, MembraneError> {
        if rest_lengths.len() < 3 {
            return Err(MembraneError::PointCount {
                what: "full ring",
                got: rest_lengths.len(),
                expected: "at least 3".into(),
            });
        }
        for &l0 in &rest_lengths {
            positive("rest length", l0)?;
        }
        let params = MembraneParams::new(params.stiffness, params.thickness)?
            .with_law(params.law)?
            .with_bending(params.bending_modulus)?;
        Ok(Self {
            rest_lengths,
            params,
        })
    }

    /// The pre-stressed circle of radius `a = radius` centred at `centre`, `points` nodes at
    /// `θ_k = 2πk/N` counter-clockwise from `θ = 0`, with `ℓ0 = ℓ/(1+α)`.
    pub fn pre_stressed_circle(
        centre: Vector2<f64>,
        radius: f64,
        pre_inflation: f64,
        points: usize,
        params: MembraneParams,
    ) -> Result<(FullRing, Vec<Vector2<f64>>), MembraneError> {
        positive("radius", radius)?;
        if !(pre_inflation >= 0.0 && pre_inflation.is_finite()) {
            return Err(MembraneError::InvalidParameter {
                name: "pre_inflation",
                value: pre_inflation,
                expected: "α ≥ 0",
            });
        }
        let x: Vec<Vector2<f64>> = (0..points)
            .map(|k| {
                let (s, c) = (2.0 * PI * k as f64 / points as f64).sin_cos();
                centre + Vector2::new(c, s) * radius
            })
            .collect();
        let rest = elastic::lengths(&x, Topology::Closed)
            .into_iter()
            .map(|l| l / (1.0 + pre_inflation))
            .collect();
        Ok((FullRing::new(rest, params)?, x))
    }

    /// The whole capsule of which `(half, x_half)` is the upper half: the half's nodes
    /// `0 … N−1`, then the mirror images `(x, −y)` of nodes `N−2 … 1`; `2(N−1)` nodes. Ring
    /// node `k < N` is half node `k`. The rest lengths are mirrored likewise.
    pub fn mirror(half: &Membrane, x_half: &[Vector2<f64>]) -> (FullRing, Vec<Vector2<f64>>) {
        let n = half.points();
        assert_eq!(
            x_half.len(),
            n,
            "mirror: {n} points, {} given",
            x_half.len()
        );
        let mut x = x_half.to_vec();
        x.extend(
            x_half[1..n - 1]
                .iter()
                .rev()
                .map(|p| Vector2::new(p.x, -p.y)),
        );
        let mut rest = half.rest_lengths.clone();
        rest.extend(half.rest_lengths.iter().rev());
        (
            FullRing {
                rest_lengths: rest,
                params: half.params,
            },
            x,
        )
    }

    /// The initial closed ring of a validated case's capsule: the pre-inflated half circle of
    /// [`Membrane::pre_inflated_half_circle`] (`capsule.points` nodes, front at node 0)
    /// mirrored ([`FullRing::mirror`]: `2(points − 1)` nodes, the same spacing, the mirrored
    /// rest lengths) and moved to `y = centre_y`. On the axis the ring is the mirror image of
    /// the half ring bit for bit.
    pub fn from_capsule(c: &capsule_case::case::Capsule) -> (FullRing, Vec<Vector2<f64>>) {
        let (half, x_half) = Membrane::from_capsule(c);
        let (ring, mut x) = FullRing::mirror(&half, &x_half);
        if c.centre_y != 0.0 {
            for p in &mut x {
                p.y += c.centre_y;
            }
        }
        (ring, x)
    }

    /// Number of ring nodes of a capsule of `half_points` nodes on the half ring,
    /// `2(half_points − 1)` (module doc, "Points").
    pub fn points_of(half_points: usize) -> usize {
        2 * (half_points - 1)
    }

    /// Segment lengths `ℓ_j` (segment `j` joins node `j` to `(j+1) mod N`), m.
    pub fn segment_lengths(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        self.check(x);
        elastic::lengths(x, Topology::Closed)
    }

    /// Tension at each node (for output): the mean of its two segments' tensions, Pa.
    pub fn nodal_tensions(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        let t = self.tensions(x);
        let n = self.points();
        (0..n).map(|k| 0.5 * (t[(k + n - 1) % n] + t[k])).collect()
    }

    /// Advection, Eq. 11: `B + dt·U` at every node (no node is constrained).
    pub fn advect(&self, x_n: &[Vector2<f64>], u: &[Vector2<f64>], dt: f64) -> Vec<Vector2<f64>> {
        self.check(x_n);
        self.check(u);
        x_n.iter().zip(u).map(|(x, u)| x + u * dt).collect()
    }

    /// Number of nodes (= number of segments).
    pub fn points(&self) -> usize {
        self.rest_lengths.len()
    }

    /// Segment tensions `T_j = T(ℓ_j/ℓ0_j)` of the law (Hooke: `E/(1−ν²)(ℓ_j/ℓ0_j − 1)`), Pa.
    pub fn tensions(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        self.check(x);
        elastic::tensions(x, &self.rest_lengths, &self.params, Topology::Closed)
    }

    /// Curvature `c_i = 2θ_i/(ℓ_{i−1} + ℓ_i)` at every node, 1/m.
    pub fn curvatures(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        self.check(x);
        bending::curvatures(x, true)
    }

    /// Point forces on the fluid `F_k = h (T_k t_k − T_{k−1} t_{k−1})` at every node, plus
    /// the bending forces with a bending modulus, N/m.
    pub fn nodal_forces(&self, x: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
        self.check(x);
        let mut f = elastic::forces(x, &self.rest_lengths, &self.params, Topology::Closed);
        if self.params.bending_modulus != 0.0 {
            let fb = bending::forces(x, self.params.bending_modulus, true);
            for (f, fb) in f.iter_mut().zip(fb) {
                *f += fb;
            }
        }
        f
    }

    /// Jacobian `∂F/∂X` of [`FullRing::nodal_forces`], `2N × 2N` (row/column `2k + c`), N/m² (force per depth per displacement).
    pub fn force_jacobian(&self, x: &[Vector2<f64>]) -> DMatrix<f64> {
        self.check(x);
        let mut jac =
            elastic::force_jacobian(x, &self.rest_lengths, &self.params, Topology::Closed);
        if self.params.bending_modulus != 0.0 {
            jac += bending::force_jacobian(x, self.params.bending_modulus, true);
        }
        jac
    }

    /// `W = Σ_j h ℓ0_j W(ℓ_j/ℓ0_j)` over the whole ring (Hooke:
    /// `Σ_j ½ E/(1−ν²) h ℓ0_j (ℓ_j/ℓ0_j − 1)²`), J/m.
    pub fn elastic_energy(&self, x: &[Vector2<f64>]) -> f64 {
        self.check(x);
        elastic::energy(x, &self.rest_lengths, &self.params, Topology::Closed)
    }

    /// `E_b = κ Σ_i θ_i²/(ℓ_{i−1} + ℓ_i)` over the whole ring, J/m.
    pub fn bending_energy(&self, x: &[Vector2<f64>]) -> f64 {
        self.check(x);
        bending::energy(x, self.params.bending_modulus, true)
    }

    /// Elastic + bending energy, J/m (minus the potential of [`FullRing::nodal_forces`]).
    pub fn energy(&self, x: &[Vector2<f64>]) -> f64 {
        self.elastic_energy(x) + self.bending_energy(x)
    }

    fn check(&self, x: &[Vector2<f64>]) {
        assert_eq!(
            x.len(),
            self.points(),
            "ring of {} points given {} positions",
            self.points(),
            x.len()
        );
    }
}
