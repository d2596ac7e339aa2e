//! The kink of the tangential load taken into the transfer (docs/STUDIES.md §3, "The kink in
//! the transfer: a first prototype").
//!
//! Across the membrane a tangential line load `f_τ` kinks the velocity, `μ[∂u/∂n] = −f_τ τ`,
//! and a regularised transfer (the adjoint pair of Eq. 11 and Eq. 18) smears the kink over
//! its width: the membrane velocity is first order wrong in h. Here the kink is taken out of
//! the unknown: `u = u_R + u_J`, with a known divergence-free field `u_J = curl ψ_J`,
//!
//! ```text
//! ψ_J = J(θ) · ½ e² · χ(ρ),   e = r − R(θ),   ρ = r / R(θ),
//! ```
//!
//! in polar coordinates `(r, θ)` about the membrane's centroid on the axis, `r = R(θ)` the
//! membrane (a cubic spline through the nodes, even about the axis), `χ` a C³ step from 0 at
//! `ρ = 1/4` to 1 at `ρ = 3/4` by default ([`KinkSettings`]), and `ψ_J = 0` outside
//! (`ρ ≥ 1`). `u_J` and `∇ψ_J` vanish on
//! the membrane; near it `u_J = −J e |∇e| τ`, so `μ(∂u_J/∂n)_in = f_τ τ` when
//! `J = −f_τ / (μ |∇e|²)`, `|∇e|² = 1 + (R'/R)²` (a spline through the nodal values, odd about
//! the axis). Then `−μΔu_J = −μ(Δu_J)_in + f_τ τ δ_Γ` and the smooth part solves the same
//! equations with the **normal** nodal forces spread as before and the bulk load
//! `μ(Δu_J)_in = μ curl(Δψ_J)` inside the membrane in place of the tangential ones:
//!
//! ```text
//! −μΔu_R + ∇p = f_n n δ_Γ + μ(Δu_J)_in,   div u_R = 0,
//! ```
//!
//! with the same pressure (`u_J` has none) and the membrane velocity `U = S u_R` (`u_J = 0`
//! there). The bulk load is bounded (of the order `μJ/a`, a the capsule's size) and jumps
//! only at the membrane; [`load_vector`] integrates it on sub-cell triangles clipped at the
//! membrane, so that the load is continuous in the nodes' positions.
//!
//! The tangential nodal loads can be smoothed along the membrane first
//! ([`KinkSettings::smoothing`]); what the smoothing leaves stays a point force. With
//! [`KinkSettings::levels`] > 1 the smoothed load is split into Gaussian band-passes, each
//! carried in a band whose depth follows its width, so that a mode decays into the capsule
//! over a depth of the order of its wavelength.
//!
//! **Status: a case key of the Rust fluid**, `coupling.kink_correction = "field"`, which sets
//! `ChannelFlow::kink_transfer` to [`KinkSettings::membrane_frame`]. On a fixed circle the
//! polar frame removes the tangential load's first order, with order 3.3 and the analytic
//! field's limit (`examples/interface_order.rs`, `tests/interface_order.rs`), but on coupled
//! runs it is wrong: it carries every mode of `J` across the whole band, and the modes the
//! mesh resolves poorly give negative mobilities and spurious inlet pressures
//! (`examples/kink_mobility.rs`). On the throat's deformed shapes its bands are thin where the
//! membrane runs along the ray (`rust-app/examples/frozen_shape.rs --kink-field`;
//! docs/STUDIES.md §3, "The kink in the transfer: a first prototype"). [`KinkFrame::Normal`]
//! builds the field in the membrane's own frame instead (`normal`'s module doc). It is right on
//! the frozen shapes, and coupled its peak ΔP converges at an observed order of 2.8 to the
//! sharp fluid's limit (docs/STUDIES.md §3, "The kink in the transfer: the membrane's frame"
//! and "The normal field's cost, and two more levels").
//! Quasi-steady Stokes only: in unsteady Stokes `ρ∂u_J/∂t` is not small (the
//! capsule's Reynolds number is 0.35 on the paper case) and would have to enter the step's
//! load.

mod frame;
mod jet;
mod normal;
mod smooth;
mod spline;

pub use frame::Frame;
pub use jet::Jet;
pub use normal::NormalField;
pub use spline::{End, Spline};

use crate::assembly::Assembler;
use crate::FluidError;
use jet::polar;

/// The C³ step `S(t)` (0 below 0, 1 above 1) and its first three derivatives.
pub fn step(t: f64) -> [f64; 4] {
    if t <= 0.0 {
        return [0.0; 4];
    }
    if t >= 1.0 {
        return [1.0, 0.0, 0.0, 0.0];
    }
    let (t2, t3) = (t * t, t * t * t);
    [
        35.0 * t2 * t2 - 84.0 * t2 * t3 + 70.0 * t3 * t3 - 20.0 * t3 * t3 * t,
        140.0 * t3 - 420.0 * t2 * t2 + 420.0 * t2 * t3 - 140.0 * t3 * t3,
        420.0 * t2 - 1680.0 * t3 + 2100.0 * t2 * t2 - 840.0 * t2 * t3,
        840.0 * t - 5040.0 * t2 + 8400.0 * t3 - 4200.0 * t2 * t2,
    ]
}

/// The kink field of one membrane iterate (module doc).
#[derive(Clone, Debug)]
pub struct KinkField {
    /// The centroid's x (m); the centroid is on the axis.
    pub xc: f64,
    radius: Spline,
    levels: Vec<Level>,
    viscosity: f64,
    /// The largest `R` (m), for the bounding test.
    pub r_max: f64,
    /// The deepest level's inner edge: `ψ_J = 0` below it.
    inner: f64,
}

/// One level of the field: its strength `J_ℓ(θ)` and its band, `χ_ℓ` from 0 at
/// `ρ = inner` to 1 at `inner + band`.
#[derive(Clone, Debug)]
struct Level {
    strength: Spline,
    inner: f64,
    band: f64,
}

/// The density `f` (at arclengths `arc`, odd about both ends) smoothed by a Gaussian of width
/// `sigma(i)` (m) at node `i`, normalised by the kernel's mass with its images.
fn gaussian(f: &[f64], arc: &[f64], sigma: &dyn Fn(usize) -> f64) -> Vec<f64> {
    let n = f.len();
    let total = arc[n - 1];
    let weight: Vec<f64> = (0..n)
        .map(|i| match i {
            0 => 0.5 * (arc[1] - arc[0]),
            _ if i == n - 1 => 0.5 * (arc[n - 1] - arc[n - 2]),
            _ => 0.5 * (arc[i + 1] - arc[i - 1]),
        })
        .collect();
    (0..n)
        .map(|i| {
            let s = sigma(i);
            if i == 0 || i == n - 1 || s <= 0.0 {
                return if i == 0 || i == n - 1 { 0.0 } else { f[i] };
            }
            let kernel = |d: f64| (-0.5 * (d / s).powi(2)).exp();
            let (mut num, mut mass) = (0.0, 0.0);
            for j in 0..n {
                let (direct, left, right) = (
                    kernel(arc[i] - arc[j]),
                    kernel(arc[i] + arc[j]),
                    kernel(arc[i] - (2.0 * total - arc[j])),
                );
                num += weight[j] * f[j] * (direct - left - right);
                mass += weight[j] * (direct + left + right);
            }
            num / mass
        })
        .collect()
}

/// The field's free choices (module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinkSettings {
    /// `χ` is 0 below `ρ = inner` …
    pub inner: f64,
    /// … and 1 above `ρ = inner + width`.
    pub width: f64,
    /// The Gaussian that smooths the tangential load along the membrane before it enters the
    /// field, in cells (`σ = smoothing · max(Δx, Δy)` at the node); 0: none.
    pub smoothing: f64,
    /// Sub-cells a side of the composite rule.
    pub subcells: usize,
    /// Levels of smoothing (module doc): 1 carries the smoothed load in one band.
    pub levels: usize,
    /// A level's band depth in units of its Gaussian's width (levels after the first).
    pub depth: f64,
    /// The coordinates the field is built in.
    pub frame: KinkFrame,
}

/// The coordinates of the kink field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KinkFrame {
    /// Polar about the centroid, the band `inner … inner + width` in `ρ = r/R(θ)`, the
    /// `levels` (this module's doc).
    Polar,
    /// The membrane's own frame (`normal`'s module doc): the band's depth `band` times the
    /// equivalent radius, the modes decaying by a heat kernel if `decay`; `smoothing` as in
    /// the polar frame (its largest cell width along the membrane), `inner`, `width`,
    /// `levels` and `depth` unused.
    Normal { band: f64, decay: bool },
}

/// What [`load_vector`] needs of a kink field.
pub trait KinkLoad {
    /// The viscosity (Pa s) the field was built with.
    fn viscosity(&self) -> f64;
    /// A centre on the axis and a radius (m) that bound the membrane.
    fn bounds(&self) -> (f64, f64);
    /// A level function of the membrane, positive inside (its linear interpolant on a
    /// sub-cell triangle is the membrane there).
    fn inside(&self, x: f64, y: f64) -> f64;
    /// Where `inside` reaches this value, the field is zero (the band's core).
    fn core(&self) -> f64;
    /// The bulk load's formula continued across the membrane (N/m³).
    fn bulk_load_continued(&self, x: f64, y: f64) -> [f64; 2];
}

impl KinkLoad for KinkField {
    fn viscosity(&self) -> f64 {
        self.viscosity
    }
    fn bounds(&self) -> (f64, f64) {
        (self.xc, self.r_max)
    }
    fn inside(&self, x: f64, y: f64) -> f64 {
        1.0 - self.relative_radius(x, y)
    }
    fn core(&self) -> f64 {
        1.0 - self.inner
    }
    fn bulk_load_continued(&self, x: f64, y: f64) -> [f64; 2] {
        KinkField::bulk_load_continued(self, x, y)
    }
}

impl KinkLoad for NormalField {
    fn viscosity(&self) -> f64 {
        self.viscosity_of()
    }
    fn bounds(&self) -> (f64, f64) {
        (self.centre, self.radius)
    }
    fn inside(&self, x: f64, y: f64) -> f64 {
        self.foot(x, y).map_or(-1.0, |f| -f.1)
    }
    fn core(&self) -> f64 {
        self.depth
    }
    fn bulk_load_continued(&self, x: f64, y: f64) -> [f64; 2] {
        NormalField::bulk_load_continued(self, x, y)
    }
}

/// A kink field and the nodal forces it leaves to be spread as point forces.
pub type Split = (Box<dyn KinkLoad>, Vec<[f64; 2]>);

/// The kink field of `settings.frame` from the half ring's nodes and nodal forces, and the
/// nodal forces it leaves to be spread as point forces (`width(x)` the cell width (m) at `x`).
pub fn build(
    points: &[[f64; 2]],
    forces: &[[f64; 2]],
    viscosity: f64,
    settings: KinkSettings,
    width: &dyn Fn(f64) -> f64,
) -> Result<Split, FluidError> {
    match settings.frame {
        KinkFrame::Polar => {
            let (f, normal) = KinkField::from_membrane(points, forces, viscosity, settings, width)?;
            Ok((Box::new(f), normal))
        }
        KinkFrame::Normal { band, decay } => {
            let widest = points.iter().map(|p| width(p[0])).fold(0.0, f64::max);
            let (f, normal) = NormalField::from_membrane(
                points,
                forces,
                viscosity,
                settings.smoothing * widest,
                band,
                decay,
            )?;
            Ok((Box::new(f), normal))
        }
    }
}

impl Default for KinkSettings {
    /// The fixed circle's choices (`examples/interface_order.rs`): the band from R/4 to 3R/4,
    /// no smoothing, 4 × 4 sub-cells.
    fn default() -> Self {
        KinkSettings {
            inner: 0.25,
            width: 0.5,
            smoothing: 0.0,
            subcells: 4,
            levels: 1,
            depth: 3.0,
            frame: KinkFrame::Polar,
        }
    }
}

impl KinkSettings {
    /// The membrane-frame field of `coupling.kink_correction = "field"`: the load smoothed
    /// over σ = 2 cells, the band half the equivalent radius deep (capped along the membrane,
    /// `normal`'s module doc), the modes decaying below the membrane; the settings of the
    /// coupled runs in docs/STUDIES.md §3, "The kink in the transfer: the membrane's frame".
    pub fn membrane_frame() -> Self {
        KinkSettings {
            smoothing: 2.0,
            frame: KinkFrame::Normal {
                band: 0.5,
                decay: true,
            },
            ..KinkSettings::default()
        }
    }
}

impl KinkField {
    /// From the half ring's nodes `points` (m; the first and the last on the axis) and its
    /// nodal forces `forces` (N/m, Eq. 18): the field, and the nodal forces with their
    /// tangential parts taken off (what is still spread as point forces).
    pub fn from_membrane(
        points: &[[f64; 2]],
        forces: &[[f64; 2]],
        viscosity: f64,
        settings: KinkSettings,
        width: &dyn Fn(f64) -> f64,
    ) -> Result<(Self, Vec<[f64; 2]>), FluidError> {
        let n = points.len();
        let refuse = |what: &str| FluidError::InvalidSetting {
            key: "kink field (ChannelFlow::kink_transfer)",
            value: what.to_string(),
            expected: "a half ring from the axis to the axis, star-shaped about its centroid",
        };
        if n < 4 || points[0][1].abs() > 1e-12 || points[n - 1][1].abs() > 1e-12 {
            return Err(refuse("a ring that does not end on the axis"));
        }
        // Centroid of the half ring closed along the axis.
        let (mut area, mut mx) = (0.0, 0.0);
        for k in 0..n {
            let (p, q) = (points[k], points[(k + 1) % n]);
            let cr = p[0] * q[1] - q[0] * p[1];
            area += 0.5 * cr;
            mx += (p[0] + q[0]) * cr / 6.0;
        }
        let xc = mx / area;
        let polar_of = |p: [f64; 2]| (p[1].max(0.0).atan2(p[0] - xc), (p[0] - xc).hypot(p[1]));
        // Order by increasing θ.
        let order: Vec<usize> = if polar_of(points[0]).0 < polar_of(points[n - 1]).0 {
            (0..n).collect()
        } else {
            (0..n).rev().collect()
        };
        let (theta, r): (Vec<f64>, Vec<f64>) = order.iter().map(|&k| polar_of(points[k])).unzip();
        if theta.windows(2).any(|w| w[1] <= w[0]) {
            return Err(refuse("a ring that is not star-shaped about its centroid"));
        }
        let radius = Spline::new(&theta, &r, End::Slope(0.0), End::Slope(0.0));
        // The tangential nodal loads g along increasing θ (central chords).
        let mut tau = vec![[0.0; 2]; n];
        let mut ds = vec![0.0; n];
        let mut g = vec![0.0; n];
        for i in 1..n - 1 {
            let (a, k, b) = (order[i - 1], order[i], order[i + 1]);
            let chord = [points[b][0] - points[a][0], points[b][1] - points[a][1]];
            let len = chord[0].hypot(chord[1]);
            tau[i] = [chord[0] / len, chord[1] / len];
            let seg = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).hypot(p[1] - q[1]);
            ds[i] = 0.5 * (seg(points[a], points[k]) + seg(points[k], points[b]));
            g[i] = forces[k][0] * tau[i][0] + forces[k][1] * tau[i][1];
        }
        let mut arc = vec![0.0; n];
        for i in 1..n {
            let (p, q) = (points[order[i - 1]], points[order[i]]);
            arc[i] = arc[i - 1] + (q[0] - p[0]).hypot(q[1] - p[1]);
        }
        let density: Vec<f64> = (0..n)
            .map(|i| if ds[i] > 0.0 { g[i] / ds[i] } else { 0.0 })
            .collect();
        // The levels, coarsest first: level ℓ carries G_ℓ f − G_{ℓ−1} f (G_ℓ the Gaussian of
        // width σ_ℓ = smoothing·2^(L−1−ℓ)·h, G_{−1} = 0) in a band of depth
        // min(3/4, depth·σ_ℓ/R̄) below the membrane (the coarsest level the whole band), so that
        // each mode decays into the capsule over a depth of the order of its wavelength. One
        // level without smoothing carries f itself.
        let mean_radius = r.iter().sum::<f64>() / n as f64;
        let levels = settings.levels.max(1);
        let mut previous = vec![0.0; n];
        let mut carried = vec![0.0; n];
        let mut field_levels = Vec::with_capacity(levels);
        for l in 0..levels {
            let scale = settings.smoothing * 2f64.powi((levels - 1 - l) as i32);
            let smooth: Vec<f64> = if scale > 0.0 {
                gaussian(&density, &arc, &|i| scale * width(points[order[i]][0]))
            } else {
                density.clone()
            };
            let part: Vec<f64> = (0..n).map(|i| smooth[i] - previous[i]).collect();
            let (inner, band) = if l == 0 || scale <= 0.0 {
                (settings.inner, settings.width)
            } else {
                let sigma = scale * width(points[order[n / 2]][0]);
                let depth = (settings.depth * sigma / mean_radius).min(1.0 - settings.inner);
                (1.0 - depth, depth * 2.0 / 3.0)
            };
            let strength: Vec<f64> = (0..n)
                .map(|i| {
                    if i == 0 || i == n - 1 {
                        return 0.0;
                    }
                    let rr = radius.eval(theta[i]);
                    -part[i] / (viscosity * (1.0 + (rr[1] / rr[0]).powi(2)))
                })
                .collect();
            field_levels.push(Level {
                strength: Spline::new(&theta, &strength, End::Natural, End::Natural),
                inner,
                band,
            });
            for i in 0..n {
                carried[i] += part[i];
            }
            previous = smooth;
        }
        let mut normal = forces.to_vec();
        for i in 1..n - 1 {
            let k = order[i];
            let gi = carried[i] * ds[i];
            normal[k] = [forces[k][0] - gi * tau[i][0], forces[k][1] - gi * tau[i][1]];
        }
        let r_max = r.iter().cloned().fold(0.0, f64::max);
        let inner = field_levels.iter().map(|l| l.inner).fold(1.0, f64::min);
        Ok((
            KinkField {
                xc,
                radius,
                levels: field_levels,
                viscosity,
                r_max,
                inner,
            },
            normal,
        ))
    }

    /// `ρ = r/R(θ)` at `(x, y)` (m).
    pub fn relative_radius(&self, x: f64, y: f64) -> f64 {
        let (a, b) = (x - self.xc, y.max(0.0));
        a.hypot(b) / self.radius.eval(b.atan2(a))[0]
    }

    /// `ψ_J` at `(x, y)` as a jet (zero outside the band).
    pub fn stream_jet(&self, x: f64, y: f64) -> Jet {
        if self.relative_radius(x, y) >= 1.0 {
            return Jet::constant(0.0);
        }
        self.stream_jet_continued(x, y)
    }

    /// `ψ_J`'s formula, continued across the membrane (zero only inside the band's core).
    fn stream_jet_continued(&self, x: f64, y: f64) -> Jet {
        if self.relative_radius(x, y) <= self.inner {
            return Jet::constant(0.0);
        }
        let (r, th) = polar(x, y.max(0.0), self.xc);
        let big_r = th.compose(self.radius.eval(th.v));
        let rv = big_r.v;
        let inv_r = big_r.compose([
            1.0 / rv,
            -1.0 / (rv * rv),
            2.0 / rv.powi(3),
            -6.0 / rv.powi(4),
        ]);
        let rho = r.mul(&inv_r);
        let e = r.add_scaled(-1.0, &big_r);
        let e2 = e.mul(&e);
        let half_e2 = e2.compose([0.5 * e2.v, 0.5, 0.0, 0.0]);
        let mut psi = Jet::constant(0.0);
        for level in &self.levels {
            if rho.v <= level.inner {
                continue;
            }
            let w = level.band;
            let s = step((rho.v - level.inner) / w);
            let chi = rho.compose([s[0], s[1] / w, s[2] / (w * w), s[3] / (w * w * w)]);
            let j = th.compose(level.strength.eval(th.v));
            psi = psi.add_scaled(1.0, &j.mul(&chi));
        }
        psi.mul(&half_e2)
    }

    /// `u_J = curl ψ_J = (∂_yψ, −∂_xψ)` (m/s).
    pub fn velocity(&self, x: f64, y: f64) -> [f64; 2] {
        let p = self.stream_jet(x, y);
        [p.d[1], -p.d[0]]
    }

    /// The bulk load `μ(Δu_J)_in = μ curl(Δψ_J)` (N/m³), zero outside the membrane.
    pub fn bulk_load(&self, x: f64, y: f64) -> [f64; 2] {
        if self.relative_radius(x, y) >= 1.0 {
            return [0.0; 2];
        }
        self.bulk_load_continued(x, y)
    }

    /// The bulk load's formula continued across the membrane.
    pub fn bulk_load_continued(&self, x: f64, y: f64) -> [f64; 2] {
        let p = self.stream_jet_continued(x, y);
        let lap_x = p.t[0][0][0] + p.t[0][1][1];
        let lap_y = p.t[1][0][0] + p.t[1][1][1];
        [self.viscosity * lap_y, -self.viscosity * lap_x]
    }

    /// The tangential load density `f_τ(θ)` (N/m²) the field carries, along increasing θ.
    pub fn tangential_density(&self, theta: f64) -> f64 {
        let rr = self.radius.eval(theta);
        let j: f64 = self.levels.iter().map(|l| l.strength.eval(theta)[0]).sum();
        -self.viscosity * j * (1.0 + (rr[1] / rr[0]).powi(2))
    }

    /// The membrane point `x(θ)` (m).
    pub fn membrane_point(&self, theta: f64) -> [f64; 2] {
        let r = self.radius.eval(theta)[0];
        [self.xc + r * theta.cos(), r * theta.sin()]
    }
}

/// The part of the triangle `p` (reference coordinates) where the linear interpolant of the
/// vertex values `phi` is positive, as a fan of triangles.
fn clip_positive(p: [[f64; 2]; 3], phi: [f64; 3]) -> Vec<[[f64; 2]; 3]> {
    if phi.iter().all(|&v| v >= 0.0) {
        return vec![p];
    }
    if phi.iter().all(|&v| v <= 0.0) {
        return Vec::new();
    }
    let mut poly: Vec<[f64; 2]> = Vec::with_capacity(4);
    for k in 0..3 {
        let (a, b) = (k, (k + 1) % 3);
        if phi[a] >= 0.0 {
            poly.push(p[a]);
        }
        if (phi[a] > 0.0) != (phi[b] > 0.0) && phi[a] != phi[b] {
            let t = phi[a] / (phi[a] - phi[b]);
            if t > 0.0 && t < 1.0 {
                poly.push([
                    p[a][0] + t * (p[b][0] - p[a][0]),
                    p[a][1] + t * (p[b][1] - p[a][1]),
                ]);
            }
        }
    }
    (1..poly.len().saturating_sub(1))
        .map(|k| [poly[0], poly[k], poly[k + 1]])
        .collect()
}

/// `∫ μ(Δu_J)_in · v dx` over the cells the band touches, in the solver's units (the
/// physical load over μ). Each cell is cut into `n × n` sub-squares and each of those into two
/// triangles (also the cells the membrane does not cut: the load varies within a cell there,
/// and a cell's own 4×4 Gauss rule moved ΔP of a frozen shape by up to 7e-4); on a triangle the membrane is the zero line of the linear interpolant of
/// `1 − ρ`, the inside part is integrated by the degree-4 rule with the field's formula
/// continued across the membrane. The rule is continuous in the membrane's position (no
/// point switches in or out), which the coupling's quasi-Newton iteration needs. `ell` the
/// solver's length scale (its geometry is in units of `ell`).
pub fn load_vector(assembler: &Assembler, field: &dyn KinkLoad, ell: f64, n: usize) -> Vec<f64> {
    let mut b = vec![0.0; assembler.dofs.len()];
    let geometry = &assembler.geometry;
    let (xc, r_max) = field.bounds();
    let reach = 1.05 * r_max;
    let viscosity = field.viscosity();
    let core = field.core();
    let step = 1.0 / n as f64;
    let mut phi = vec![0.0; (n + 1) * (n + 1)];
    for c in 0..assembler.cells() {
        let corners = geometry.corners[c].map(|p| [p[0] * ell, p[1] * ell]);
        let diameter = (corners[0][0] - corners[2][0])
            .hypot(corners[0][1] - corners[2][1])
            .max((corners[1][0] - corners[3][0]).hypot(corners[1][1] - corners[3][1]));
        let near = corners
            .iter()
            .any(|p| (p[0] - xc).hypot(p[1]) < reach + diameter);
        if !near {
            continue;
        }
        for i in 0..=n {
            for j in 0..=n {
                let x = geometry.map(c, i as f64 * step, j as f64 * step);
                phi[i * (n + 1) + j] = field.inside(x[0] * ell, x[1] * ell);
            }
        }
        if phi.iter().all(|&v| v <= 0.0) || phi.iter().all(|&v| v >= core) {
            continue; // outside the membrane, or inside the band's core
        }
        let nodes = assembler.dofs.cell_velocity_nodes(c);
        let mut add = |xi: f64, eta: f64, w: f64| {
            let m = geometry.eval(c, xi, eta);
            let f = field.bulk_load_continued(m.x[0] * ell, m.x[1] * ell);
            if f == [0.0; 2] {
                return;
            }
            let weight = w * m.det * ell * ell / viscosity;
            let (basis, _) = crate::space::basis::q2(xi, eta);
            for a in 0..9 {
                for d in 0..2 {
                    b[assembler.dofs.velocity_dof(nodes[a], d)] += weight * basis[a] * f[d];
                }
            }
        };
        for i in 0..n {
            for j in 0..n {
                let v = |a: usize, e: usize| {
                    (
                        [(i + a) as f64 * step, (j + e) as f64 * step],
                        phi[(i + a) * (n + 1) + j + e],
                    )
                };
                let q = [v(0, 0), v(1, 0), v(1, 1), v(0, 1)];
                for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                    let pts = [tri[0].0, tri[1].0, tri[2].0];
                    let vals = [tri[0].1, tri[1].1, tri[2].1];
                    for t in clip_positive(pts, vals) {
                        let area = 0.5
                            * ((t[1][0] - t[0][0]) * (t[2][1] - t[0][1])
                                - (t[2][0] - t[0][0]) * (t[1][1] - t[0][1]))
                                .abs();
                        for (l, w) in crate::quadrature::TRIANGLE_RULE {
                            let xi = l[0] * t[0][0] + l[1] * t[1][0] + l[2] * t[2][0];
                            let eta = l[0] * t[0][1] + l[1] * t[1][1] + l[2] * t[2][1];
                            add(xi, eta, w * area);
                        }
                    }
                }
            }
        }
    }
    b
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod normal_tests;
