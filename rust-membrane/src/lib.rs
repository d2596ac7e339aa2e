//! The capsule membrane: Hookean tension (Eqs. 8–10) or another law behind one trait
//! ([`TensionLaw`]: line neo-Hooke, line Skalak), an optional bending energy, the point forces
//! it puts on the fluid (Eq. 18 with the symmetry constraint Eq. 15), and its advection
//! (Eq. 11).
//!
//! # Discretisation
//!
//! The simulated half membrane is a polyline of `N` nodes `X_0 … X_{N−1}`; segment `j` joins
//! `X_j` to `X_{j+1}` and has length `ℓ_j`, unit tangent `t_j = (X_{j+1} − X_j)/ℓ_j` and an
//! unstressed length `ℓ0_j`. Node 0 is the front of the capsule, node `N−1` its rear; both lie
//! on the symmetry plane `y = 0` and the nodes run counter-clockwise through the upper half.
//! The lower half is the mirror image (`FullRing` builds it explicitly: the membrane of the
//! full channel, and the reference of the tests).
//!
//! # Tension (Eqs. 8–10)
//!
//! Hooke's law, Eq. 8, `T = E/(1−ν²) ε` with the strain from the unstressed state
//! `ε = |∂X/∂s0| − 1`, is on a linear segment `T_j = E/(1−ν²) (ℓ_j/ℓ0_j − 1)`. Eq. 9 writes the
//! same tension from the initial state: `T = E/(1−ν²) (s(t) − s(0))/s0 + T0` with
//! `T0 = α E/(1−ν²)` (Eq. 10). The pre-inflated initial shape has `s(0) = (1+α) s0`, so
//! `(s(t) − s(0))/s0 + α = s(t)/s0 − 1`: the two forms are identical, and the code uses the
//! first with `ℓ0_j = ℓ_j(t=0)/(1+α)`. `T` is a stress (Pa); `T·h` is the line tension (N/m).
//!
//! The other laws ([`law`]: `T = G(λ − λ⁻³)` neo-Hooke, `T = G(1+C)λ(λ² − 1)` Skalak, `G =
//! G_s/h`, line versions at `λ2 = 1`) replace `T_j` by `T(λ_j)` of the stretch
//! `λ_j = ℓ_j/ℓ0_j` and keep the same `ℓ0_j = ℓ_j(t=0)/(1+α)`: the pre-inflation stays
//! geometric, the initial stretch is `1+α` and the pre-stress is the law's `T0 = T(1+α)`
//! (Eq. 10's `αE/(1−ν²)` for Hooke). The Hookean law computes `E/(1−ν²)(ℓ/ℓ0 − 1)` by the
//! expression of the paper's kernel, so the default path is unchanged bit for bit.
//!
//! # Point forces (Eqs. 7, 16–18)
//!
//! The membrane puts the force density `f = ∂(T t)/∂s` (Eq. 7) on the fluid, i.e. the line
//! force `h ∂(T t)/∂s` per unit length of membrane and unit depth. Its weighted residual for a
//! fluid test function `W_i` (Eqs. 16–17), integrated by parts (Eq. 18), is
//!
//! ```text
//! ∫_0^{ls} h ∂(T t)/∂s · W_i(X(s)) ds = [h T t · W_i(X)]_0^{ls} − ∫_0^{ls} h T t · dW_i(X(s)).
//! ```
//!
//! *Boundary term.* Eq. 15 makes the membrane tangent vertical at both ends, so `T t` there
//! is along `y`; the ends lie on the symmetry plane, where every test function has a zero
//! `y`-component (`v = 0`, Eq. 14). The boundary term vanishes.
//!
//! *Line integral.* On linear segments `T t = T_j t_j` is constant on segment `j`, and the
//! test functions are evaluated at the membrane nodes (linear along each segment between
//! `W_i(X_j)` and `W_i(X_{j+1})`), so `∫_{seg j} dW_i = W_i(X_{j+1}) − W_i(X_j)` and
//!
//! ```text
//! −Σ_j h T_j t_j · (W_i(X_{j+1}) − W_i(X_j)) = Σ_k F_k · W_i(X_k),
//! F_k = h (T_k t_k − T_{k−1} t_{k−1})     (interior node k),
//! F_0 = h T_0 t_0,   F_{N−1} = −h T_{N−2} t_{N−2}   (end nodes).
//! ```
//!
//! At the end nodes `W_i` has no `y`-component, so only the `x`-component of `F_0`, `F_{N−1}`
//! acts: the end nodes carry `(F_x, 0)`. For the mirrored full ring the node on the axis gets
//! `h T_0 (t_0 − t_{−1})` with `t_{−1}` the mirror of `t_0`, i.e. `2 h T_0 t_{0,x} e_x`: the
//! half membrane puts **half** the full-ring force on a node of the symmetry plane, as the
//! half-domain weak form (half the full-domain one for symmetric test functions) requires.
//!
//! These forces are exactly minus the gradient of the discrete elastic energy
//! `W = Σ_j ½ (E/(1−ν²)) h ℓ0_j (ℓ_j/ℓ0_j − 1)²` (since `∂W/∂ℓ_j = h T_j` and
//! `∂ℓ_j/∂X_{j+1} = −∂ℓ_j/∂X_j = t_j`), with the end nodes constrained to `y = 0`. Both the
//! half membrane and the full ring use one kernel (`membrane::elastic`): the open polyline
//! for the half, the closed loop for the ring.
//!
//! # Bending
//!
//! With a bending modulus κ (N·m) the membrane also holds the discrete Euler–Bernoulli /
//! Helfrich energy (zero spontaneous curvature) `E_b = (κ/2) Σ_i c_i² ℓ_i
//! = κ Σ_i θ_i²/(ℓ_{i−1} + ℓ_i)`, `θ_i` the turning angle at node `i` and `ℓ_i` its dual length
//! (`c_i = θ_i/ℓ_i`); πκ/R on a circle, reached at second order in 1/N. On the half membrane
//! an end node's missing neighbour is the mirror image of its one neighbour and its energy
//! counts half, so that the half holds half the mirrored ring's energy, as for the elastic
//! energy; [`Membrane::nodal_forces`] adds `−∇E_b`, [`Membrane::force_jacobian`] its Jacobian
//! (module `bending` has the formulas).
//!
//! # Several capsules
//!
//! [`MembraneSet`] holds the membranes of several capsules as one structure (each a half ring
//! on the axis in the half channel, a closed [`FullRing`] in the full channel: [`Ring`]), with
//! the short-range repulsion of [`contact`] between them and the wall (docs/PHYSICS.md §10).
//!
//! # The full channel
//!
//! In the full channel `−H(x) ≤ y ≤ H(x)` there is no symmetry plane: the membrane is the
//! closed ring [`FullRing`] (both halves, `2(N − 1)` nodes for a case's `points = N`), the
//! forces are Eq. 18 on the closed loop (no boundary term: the loop has no ends), and Eq. 15
//! does not apply — every node moves with the fluid (Eq. 11).
//!
//! # Advection (Eq. 11)
//!
//! `∂X/∂t = u(X, t)`: [`Membrane::advect`] is the update `X = B + dt·U` with `U` the fluid
//! velocity sampled at the nodes and `B` the base of the time scheme (`Xⁿ` for backward
//! Euler, the BDF2 combination of `Xⁿ` and `Xⁿ⁻¹` otherwise: the coupling driver, crate
//! `capsule-coupling`, chooses); the end nodes are put back on `y = 0` (Eq. 15 / symmetry).

mod bending;
mod capsule_ring;
pub mod contact;
mod elastic;
mod geometry;
pub mod law;
mod ring;
mod set;

pub use capsule_ring::{Ring, RingKind};
pub use geometry::{
    centroid, correct_area, enclosed_area, front_x, max_curvature, max_tension, perimeter, rear_x,
    ring_area, ring_centroid, ring_max_curvature, ring_perimeter, try_correct_area,
    try_correct_ring_area,
};
pub use law::{Hookean, Law, NeoHookean, Skalak, TensionLaw};
pub use ring::FullRing;
pub use set::MembraneSet;

use elastic::Topology;
use nalgebra::{DMatrix, Vector2};
use std::f64::consts::PI;

/// Errors of the membrane model (bad parameters, mismatched sizes, a failed area correction).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MembraneError {
    #[error("membrane parameter `{name}` = {value:e} is invalid: expected {expected}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("{what}: got {got} points, expected {expected}")]
    PointCount {
        what: &'static str,
        got: usize,
        expected: String,
    },
    #[error("area correction to {target:e} m² failed: {reason}")]
    AreaCorrection { target: f64, reason: String },
}

/// Material constants of the membrane: its tension law ([`Law`], Hookean by default) and its
/// bending modulus.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MembraneParams {
    /// `E/(1−ν²)`, Pa: the Hookean modulus of the case (and of [`Law::Hookean`]); the forces
    /// use [`MembraneParams::law`].
    pub stiffness: f64,
    /// `h`, m.
    pub thickness: f64,
    /// The tension law `T(λ)`.
    pub law: Law,
    /// Bending modulus `κ`, N·m (0: no bending energy).
    pub bending_modulus: f64,
}

impl MembraneParams {
    /// Checked constructor: both constants finite and positive; the Hookean law of modulus
    /// `stiffness`, no bending.
    pub fn new(stiffness: f64, thickness: f64) -> Result<Self, MembraneError> {
        positive("stiffness", stiffness)?;
        positive("thickness", thickness)?;
        Ok(Self {
            stiffness,
            thickness,
            law: Law::Hookean(Hookean { modulus: stiffness }),
            bending_modulus: 0.0,
        })
    }

    /// The same constants with another tension law (its parameters checked: positive
    /// moduli, Skalak's `C > −1/2`).
    pub fn with_law(self, law: Law) -> Result<Self, MembraneError> {
        match law {
            Law::Hookean(l) => positive("Hookean modulus", l.modulus)?,
            Law::NeoHookean(l) => positive("neo-Hookean shear modulus", l.shear_modulus)?,
            Law::Skalak(l) => {
                positive("Skalak shear modulus", l.shear_modulus)?;
                if !(l.c > -0.5 && l.c.is_finite()) {
                    return Err(MembraneError::InvalidParameter {
                        name: "Skalak C",
                        value: l.c,
                        expected: "C > −1/2 (a positive area-dilation modulus G_s(1+2C))",
                    });
                }
            }
        }
        Ok(Self { law, ..self })
    }

    /// The same constants with bending modulus `κ ≥ 0` (N·m).
    pub fn with_bending(self, bending_modulus: f64) -> Result<Self, MembraneError> {
        if !(bending_modulus >= 0.0 && bending_modulus.is_finite()) {
            return Err(MembraneError::InvalidParameter {
                name: "bending modulus",
                value: bending_modulus,
                expected: "κ ≥ 0",
            });
        }
        Ok(Self {
            bending_modulus,
            ..self
        })
    }

    /// From a validated capsule: `E/(1−ν²)`, `h`, `capsule.law` (with `G_s/h` and
    /// `capsule.skalak_c`) and `capsule.bending_modulus`.
    pub fn from_capsule(c: &capsule_case::case::Capsule) -> Self {
        Self {
            stiffness: c.youngs_modulus / (1.0 - c.poisson_ratio * c.poisson_ratio),
            thickness: c.thickness,
            law: Law::from_capsule(c),
            bending_modulus: c.bending_modulus,
        }
    }

    /// Line stiffness `K = E h/(1−ν²)`, N/m.
    pub fn line_stiffness(&self) -> f64 {
        self.stiffness * self.thickness
    }

    /// Pre-stress `T0 = α E/(1−ν²)` (Eq. 10), Pa: the Hookean one, whatever the law (the
    /// law's is [`MembraneParams::law_pre_stress`]).
    pub fn pre_stress(&self, pre_inflation: f64) -> f64 {
        pre_inflation * self.stiffness
    }

    /// The law's pre-stress `T0 = T(1+α)`, Pa (the initial stretch of every law is `1+α`;
    /// [`law`] module doc).
    pub fn law_pre_stress(&self, pre_inflation: f64) -> f64 {
        self.law.tension(1.0 + pre_inflation)
    }
}

/// The simulated half membrane (upper half, both ends on the symmetry plane).
///
/// The methods take the node positions (and velocities) as slices of length
/// [`Membrane::points`]; another length is a programming error and panics with both counts.
#[derive(Clone, Debug, PartialEq)]
pub struct Membrane {
    /// Unstressed length ℓ0 of each segment j (joins node j to j+1), m.
    pub rest_lengths: Vec<f64>,
    pub params: MembraneParams,
}

impl Membrane {
    /// Checked constructor: at least one segment, every rest length finite and positive.
    pub fn new(rest_lengths: Vec<f64>, params: MembraneParams) -> Result<Self, MembraneError> {
        if rest_lengths.is_empty() {
            return Err(MembraneError::PointCount {
                what: "half membrane",
                got: 1,
                expected: "at least 2 (one segment)".into(),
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

    /// The pre-inflated half circle of radius `a = radius` (the radius at t = 0, i.e.
    /// `(1+α)·a0`) centred at `(centre_x, 0)` with `points` nodes: node 0 at the front
    /// `(centre_x + a, 0)`, node `N−1` at the rear `(centre_x − a, 0)`, counter-clockwise
    /// through the upper half at equal angles `θ_k = πk/(N−1)`; `ℓ0 = ℓ(t=0)/(1+α)`.
    ///
    /// # Panics
    /// On arguments [`Membrane::try_pre_inflated_half_circle`] rejects (a validated case
    /// never has them); use that one for unchecked input.
    pub fn pre_inflated_half_circle(
        centre_x: f64,
        radius: f64,
        pre_inflation: f64,
        points: usize,
        params: MembraneParams,
    ) -> (Membrane, Vec<Vector2<f64>>) {
        Self::try_pre_inflated_half_circle(centre_x, radius, pre_inflation, points, params)
            .unwrap_or_else(|e| panic!("pre_inflated_half_circle: {e}"))
    }

    /// [`Membrane::pre_inflated_half_circle`] with its arguments checked: `points ≥ 3`,
    /// `radius > 0`, `pre_inflation ≥ 0`, `centre_x` finite, positive material constants.
    pub fn try_pre_inflated_half_circle(
        centre_x: f64,
        radius: f64,
        pre_inflation: f64,
        points: usize,
        params: MembraneParams,
    ) -> Result<(Membrane, Vec<Vector2<f64>>), MembraneError> {
        if points < 3 {
            return Err(MembraneError::PointCount {
                what: "pre-inflated half circle",
                got: points,
                expected: "at least 3".into(),
            });
        }
        if !centre_x.is_finite() {
            return Err(MembraneError::InvalidParameter {
                name: "centre_x",
                value: centre_x,
                expected: "a finite position",
            });
        }
        positive("radius", radius)?;
        if !(pre_inflation >= 0.0 && pre_inflation.is_finite()) {
            return Err(MembraneError::InvalidParameter {
                name: "pre_inflation",
                value: pre_inflation,
                expected: "α ≥ 0",
            });
        }
        let dtheta = PI / (points - 1) as f64;
        let x: Vec<Vector2<f64>> = (0..points)
            .map(|k| {
                let theta = dtheta * k as f64;
                let (s, c) = theta.sin_cos();
                // Exactly on the axis at both ends (sin π is not 0 in floating point).
                let y = if k == 0 || k == points - 1 { 0.0 } else { s };
                Vector2::new(centre_x + radius * c, radius * y)
            })
            .collect();
        let rest_lengths = elastic::lengths(&x, Topology::Open)
            .into_iter()
            .map(|l| l / (1.0 + pre_inflation))
            .collect();
        Ok((Membrane::new(rest_lengths, params)?, x))
    }

    /// The initial membrane of a validated case's capsule (radius `a`, α, N, centre, E, ν, h).
    pub fn from_capsule(c: &capsule_case::case::Capsule) -> (Membrane, Vec<Vector2<f64>>) {
        Self::pre_inflated_half_circle(
            c.centre_x,
            c.radius,
            c.pre_inflation,
            c.points,
            MembraneParams::from_capsule(c),
        )
    }

    /// Number of nodes `N` (segments + 1).
    pub fn points(&self) -> usize {
        self.rest_lengths.len() + 1
    }

    /// Segment lengths `ℓ_j`, m.
    pub fn segment_lengths(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        self.check(x);
        elastic::lengths(x, Topology::Open)
    }

    /// Segment tension `T_j = T(ℓ_j/ℓ0_j)` of the law; Hooke: `E/(1−ν²)(ℓ_j/ℓ0_j − 1)`
    /// (Eqs. 8–9, equal to Eq. 9's form with `T0` of Eq. 10), Pa.
    pub fn tensions(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        self.check(x);
        elastic::tensions(x, &self.rest_lengths, &self.params, Topology::Open)
    }

    /// Discrete curvature at each node `c_i = 2θ_i/(ℓ_{i−1} + ℓ_i)` (turning angle over the
    /// dual length; at an end node with its mirror neighbour), 1/m; positive where the
    /// membrane turns counter-clockwise (convex).
    pub fn curvatures(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        self.check(x);
        bending::curvatures(x, false)
    }

    /// Tension at each node (for output): the mean of its two segments' tensions, the one
    /// segment's at the ends, Pa.
    pub fn nodal_tensions(&self, x: &[Vector2<f64>]) -> Vec<f64> {
        let t = self.tensions(x);
        let n = self.points();
        (0..n)
            .map(|k| match k {
                0 => t[0],
                k if k == n - 1 => t[n - 2],
                k => 0.5 * (t[k - 1] + t[k]),
            })
            .collect()
    }

    /// Point forces on the fluid of the half membrane, Eq. 18 as docs/PHYSICS.md §3 reduces it, N/m:
    /// `F_j = h (T_j t_j − T_{j−1} t_{j−1})` inside; the end nodes on the symmetry plane carry
    /// only the x-component of half the full-ring force (Eq. 15), i.e. `(h T_0 t_{0,x}, 0)` and
    /// `(−h T_{N−2} t_{N−2,x}, 0)`. See the module doc for the derivation. With a bending
    /// modulus, plus the bending forces `−∇E_b` (module doc, "Bending").
    pub fn nodal_forces(&self, x: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
        self.check(x);
        let mut f = elastic::forces(x, &self.rest_lengths, &self.params, Topology::Open);
        if self.params.bending_modulus != 0.0 {
            let fb = bending::forces(x, self.params.bending_modulus, false);
            for (f, fb) in f.iter_mut().zip(fb) {
                *f += fb;
            }
        }
        let last = f.len() - 1;
        f[0].y = 0.0;
        f[last].y = 0.0;
        f
    }

    /// Jacobian `∂F/∂X` of [`Membrane::nodal_forces`], `2N × 2N`, row/column `2k + c` for
    /// component `c` (0: x, 1: y) of node `k`, N/m². The end nodes' `y` are constrained to 0
    /// (Eq. 15) and their `y`-forces vanish: those two rows and columns are zero. Symmetric
    /// (`F = −∇W`), negative semi-definite when no segment is compressed (every `T_j ≥ 0`).
    pub fn force_jacobian(&self, x: &[Vector2<f64>]) -> DMatrix<f64> {
        self.check(x);
        let mut jac = elastic::force_jacobian(x, &self.rest_lengths, &self.params, Topology::Open);
        if self.params.bending_modulus != 0.0 {
            jac += bending::force_jacobian(x, self.params.bending_modulus, false);
        }
        for constrained in [1, 2 * self.points() - 1] {
            jac.row_mut(constrained).fill(0.0);
            jac.column_mut(constrained).fill(0.0);
        }
        jac
    }

    /// Discrete elastic (tension) energy of the half membrane `W = Σ_j h ℓ0_j W(ℓ_j/ℓ0_j)`;
    /// Hooke: `Σ_j ½ (E/(1−ν²)) h ℓ0_j (ℓ_j/ℓ0_j − 1)²`, J/m (half the full capsule's). The
    /// bending energy is apart ([`Membrane::bending_energy`]).
    pub fn elastic_energy(&self, x: &[Vector2<f64>]) -> f64 {
        self.check(x);
        elastic::energy(x, &self.rest_lengths, &self.params, Topology::Open)
    }

    /// Discrete bending energy of the half membrane, half that of the mirrored ring:
    /// `κ Σ_i w_i θ_i²/(ℓ_{i−1} + ℓ_i)` with `w = ½` at the end nodes, J/m.
    pub fn bending_energy(&self, x: &[Vector2<f64>]) -> f64 {
        self.check(x);
        bending::energy(x, self.params.bending_modulus, false)
    }

    /// The energy whose minus gradient [`Membrane::nodal_forces`] is: elastic + bending, J/m.
    pub fn energy(&self, x: &[Vector2<f64>]) -> f64 {
        self.elastic_energy(x) + self.bending_energy(x)
    }

    /// Advection, Eq. 11, explicit Euler: `X^n + dt·U`, end nodes kept on `y = 0`.
    pub fn advect(&self, x_n: &[Vector2<f64>], u: &[Vector2<f64>], dt: f64) -> Vec<Vector2<f64>> {
        self.check(x_n);
        self.check(u);
        let mut x: Vec<Vector2<f64>> = x_n.iter().zip(u).map(|(x, u)| x + u * dt).collect();
        let last = x.len() - 1;
        x[0].y = 0.0;
        x[last].y = 0.0;
        x
    }

    fn check(&self, x: &[Vector2<f64>]) {
        assert_eq!(
            x.len(),
            self.points(),
            "membrane of {} points given {} positions/velocities",
            self.points(),
            x.len()
        );
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), MembraneError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(MembraneError::InvalidParameter {
            name,
            value,
            expected: "a finite value > 0",
        })
    }
}
