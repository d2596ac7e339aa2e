//! The kink field in the membrane's own frame (docs/STUDIES.md §3, "The kink in the
//! transfer: the membrane's frame"):
//!
//! ```text
//! ψ_J = ½ d² · χ(d) · F(u, d),   F(u, d) = w(u) Σ_m c_m e^{−k_m²(σ² + d²)/2} sin(m u),
//! ```
//!
//! - `d` the signed distance of `x` to the membrane, the cubic spline through the nodes
//!   ([`super::frame::Frame`], positive outside);
//! - `u` the label of `x`: its foot parameter on a smooth curve near the membrane
//!   ([`super::smooth::SmoothCurve`], the nodes at `u_i = iπ/N`). The spline's own foot
//!   parameter will not do: its Hessian jumps across every knot's normal ray, and a profile in
//!   it puts on each ray a layer of load no quadrature sees (on the circle the velocity then
//!   converged, at order 3, to a limit that moved with the band's depth);
//! - `c_m` the sine series in `u` of the tangential nodal loads (odd about the axis), `w = 1/|X̃'(u)|`
//!   making it a load per unit length, and `k_m = mπ/T` (`T` the half ring's length) the
//!   mode's wavenumber along the membrane. At `d = 0` the profile is the nodal load smoothed
//!   by a Gaussian of width `σ`; below it the mode of wavenumber `k` decays as `e^{−k²d²/2}`
//!   (a heat kernel of width `|d|`), so each mode reaches into the capsule about as far as its
//!   wavelength and no farther. The polar prototype (`super`) carried every mode through its
//!   whole band, and the modes the mesh resolves poorly came back as spurious pressure;
//! - `χ` the envelope ([`envelope`]) of `s = −d/δ(u)`, from 1 on the membrane to 0 at the
//!   depth `δ(u)`: a fraction of the capsule's equivalent radius, kept below the curve's
//!   reach so that the projection is unique where `ψ_J ≠ 0` (0.7 over the largest convex
//!   curvature nearby, 0.45 of the way to the axis along the inward normal, a third of the
//!   capsule's length along the axis), as a short cosine series of `1/δ` in the label. One
//!   depth for the whole ring, the least of these, left the squeezed capsule's sides with a
//!   band of 3 cells on 162×18 and ΔP moving by 2e-4 with it.
//!
//! Since `∇d = n` and `d = 0` on the membrane, `u_J = curl ψ_J` vanishes there and its
//! normal derivative inside is `−orient·F τ`; with `F = −orient·f_τ/μ` it carries the kink
//! `μ(∂u_J/∂n)_in = f_τ τ` of the smoothed tangential load exactly (no `|∇e|` factor as in
//! the polar frame). What the Gaussian smooths away stays a point force.
//!
//! **Status: the case key `coupling.kink_correction = "field"`** (`KinkFrame::Normal` with
//! `KinkSettings::membrane_frame`). On the circle it removes the tangential first order
//! (`examples/interface_order.rs`). On frozen shapes of the throat its tangential velocity
//! error falls at order 1.6–1.8 from 162×18 to 324×36, 14–19 times below the point forces'
//! there. Coupled, on scene A, the peak's error against the sharp limit is −0.193 / −0.068 /
//! −0.024 / −0.012 / −0.0055 % on 81×9 … 486×54. That is an observed order of 2.8 from the
//! runs alone, with a Richardson limit 0.0024 % from the sharp fluid's, and a GCI of 0.0038 %
//! on 486×54. A run costs about 36 times the local correction's CPU time on 81×9
//! (docs/STUDIES.md §3, "The normal field's cost, and two more levels").

use super::frame::{foot_jet, foot_parameter, Frame};
use super::jet::Jet;
use super::smooth::SmoothCurve;
use crate::FluidError;

/// The normal-frame kink field of one membrane iterate (module doc).
#[derive(Clone, Debug)]
pub struct NormalField {
    frame: Frame,
    smooth: SmoothCurve,
    /// `(m, k_m, c_m e^{−k_m²σ²/2})`: the mode `c_m sin(m u)` of the load per unit label `u`
    /// (m/s), its wavenumber along the membrane `k_m = mπ/T` (1/m), smoothed on the membrane.
    modes: Vec<(f64, f64, f64)>,
    /// The band's depth `δ` (m): the largest, if it varies along the membrane.
    pub depth: f64,
    /// `1/δ(u)` as a cosine series in the label (1/m).
    inverse_depth: Vec<f64>,
    decay: bool,
    viscosity: f64,
    /// A centre on the axis and a radius that bound the membrane (m).
    pub centre: f64,
    pub radius: f64,
}

impl NormalField {
    /// From the half ring's nodes and nodal forces (N/m, Eq. 18): the field and the nodal
    /// forces with the carried tangential parts taken off. `sigma` the Gaussian's width along
    /// the membrane (m), `band` the depth over the equivalent radius, `decay` the heat-kernel
    /// decay of the modes (else each mode is carried unchanged down to `δ`).
    pub fn from_membrane(
        points: &[[f64; 2]],
        forces: &[[f64; 2]],
        viscosity: f64,
        sigma: f64,
        band: f64,
        decay: bool,
    ) -> Result<(Self, Vec<[f64; 2]>), FluidError> {
        let n = points.len();
        if n < 4 || points[0][1].abs() > 1e-12 || points[n - 1][1].abs() > 1e-12 {
            return Err(FluidError::InvalidSetting {
                key: "kink field (ChannelFlow::kink_transfer)",
                value: "a ring that does not end on the axis".into(),
                expected: "a half ring from the axis to the axis",
            });
        }
        let frame = Frame::new(points);
        let total = frame.length;
        let knots = frame.knots.clone();
        let tangents: Vec<[f64; 2]> = knots
            .iter()
            .map(|&t| {
                let (x, y) = frame.eval(t);
                let s = x[1].hypot(y[1]);
                [x[1] / s, y[1] / s]
            })
            .collect();
        // J_i ds_i at the inner nodes (the ends' tangential loads vanish by symmetry).
        let carried_weight: Vec<f64> = (0..n)
            .map(|k| {
                if k == 0 || k == n - 1 {
                    return 0.0;
                }
                let tau = tangents[k];
                let g = forces[k][0] * tau[0] + forces[k][1] * tau[1];
                -frame.orient * g / viscosity
            })
            .collect();
        let most = if sigma > 0.0 {
            ((8.5 * total / (std::f64::consts::PI * sigma)) as usize).min(n - 2)
        } else {
            n - 2
        }
        .max(1);
        let smooth = SmoothCurve::through(points, ((n - 1) / 4).max(8));
        // Each node's label: its foot on the smooth curve.
        let step_u = std::f64::consts::PI / (n - 1) as f64;
        let labels: Vec<f64> = (0..n)
            .map(|i| {
                let start = i as f64 * step_u;
                foot_parameter(
                    &|u| smooth.eval_first::<4>(u),
                    points[i][0],
                    points[i][1],
                    start,
                    start - 3.0 * step_u,
                    start + 3.0 * step_u,
                    std::f64::consts::PI,
                )
                .unwrap_or(start)
            })
            .collect();
        let modes: Vec<(f64, f64, f64)> = (1..=most)
            .map(|m| {
                let mf = m as f64;
                let c: f64 = (1..n - 1)
                    .map(|i| carried_weight[i] * (mf * labels[i]).sin())
                    .sum::<f64>()
                    * 2.0
                    / std::f64::consts::PI;
                let k = mf * std::f64::consts::PI / total;
                (mf, k, c * (-0.5 * k * k * sigma * sigma).exp())
            })
            .collect();
        // Depth: a fraction of the equivalent radius, within the curve's reach.
        let area: f64 = (0..n)
            .map(|k| {
                let (p, q) = (points[k], points[(k + 1) % n]);
                0.5 * (p[0] * q[1] - q[0] * p[1])
            })
            .sum::<f64>()
            .abs();
        let equivalent = (2.0 * area / std::f64::consts::PI).sqrt();
        let axis_length = (points[n - 1][0] - points[0][0]).abs();
        // The depth along the membrane: each node's admissible depth is 0.7 over the largest
        // convex curvature within the full depth's arclength and 0.45 of the way to the axis
        // along its inward normal (where the mirror image's band begins); 1/δ is a short
        // cosine series of it in the label.
        let inverse_depth = {
            let full = (band * equivalent).min(axis_length / 3.0);
            // Per node: the convex curvature and the distance to the axis along the inward
            // normal, y/|n_y| (where the mirror image's band begins).
            let (curv, axis): (Vec<f64>, Vec<f64>) = (0..n)
                .map(|i| {
                    let (x, y) = smooth.eval(labels[i]);
                    let speed = x[1].hypot(y[1]);
                    let ny = (x[1] / speed).abs();
                    (
                        frame.orient * (x[1] * y[2] - y[1] * x[2]) / speed.powi(3),
                        if ny > 1e-3 {
                            points[i][1] / ny
                        } else {
                            f64::INFINITY
                        },
                    )
                })
                .unzip();
            let inv: Vec<f64> = (0..n)
                .map(|i| {
                    let near = (0..n).filter(|&j| (knots[j] - knots[i]).abs() <= full);
                    let k = near.map(|j| curv[j]).fold(0.0f64, f64::max);
                    (k / 0.7).max(1.0 / full).max(1.0 / (0.45 * axis[i]))
                })
                .collect();
            let modes = 8usize;
            let nn = (n - 1) as f64;
            (0..=modes)
                .map(|m| {
                    let mut a =
                        0.5 * (inv[0] + inv[n - 1] * (m as f64 * std::f64::consts::PI).cos());
                    for (i, v) in inv.iter().enumerate().take(n - 1).skip(1) {
                        a += v * (m as f64 * std::f64::consts::PI * i as f64 / nn).cos();
                    }
                    let filter = (-(m as f64 / modes as f64).powi(4)).exp();
                    a * 2.0 / nn * filter * if m == 0 { 0.5 } else { 1.0 }
                })
                .collect::<Vec<f64>>()
        };
        // The largest depth, for the cells the band's core covers.
        let depth = 1.0
            / (0..=400)
                .map(|k| {
                    let u = std::f64::consts::PI * k as f64 / 400.0;
                    inverse_depth
                        .iter()
                        .enumerate()
                        .map(|(m, a)| a * (m as f64 * u).cos())
                        .sum::<f64>()
                })
                .fold(f64::INFINITY, f64::min);
        let centre = 0.5 * (points[0][0] + points[n - 1][0]);
        let radius = points
            .iter()
            .map(|p| (p[0] - centre).hypot(p[1]))
            .fold(0.0, f64::max);
        let field = NormalField {
            frame,
            smooth,
            modes,
            depth,
            inverse_depth,
            decay,
            viscosity,
            centre,
            radius,
        };
        let mut normal = forces.to_vec();
        for k in 1..n - 1 {
            let tau = tangents[k];
            // The carried tangential load at node k: −orient·μ·F(t_k, 0)·ds_k.
            let ds = 0.5 * (field.frame.knots[k + 1] - field.frame.knots[k - 1]);
            let g = -field.frame.orient * viscosity * field.profile(labels[k], 0.0).v * ds;
            normal[k] = [forces[k][0] - g * tau[0], forces[k][1] - g * tau[1]];
        }
        Ok((field, normal))
    }

    /// `F(u, d) = w(u)·Σ_m c_m e^{−k_m²(σ² + d²)/2} sin(m u)` as a jet in its own variables
    /// `(u, d)`, `w = 1/|X̃'(u)|` turning the load per unit label into one per unit length.
    fn profile(&self, u: f64, d: f64) -> Jet {
        let mut f = Jet::constant(0.0);
        let (mut sum, mut st, mut sd, mut stt, mut std_, mut sdd) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut sttt, mut sttd, mut stdd, mut sddd) = (0.0, 0.0, 0.0, 0.0);
        // The decay e^{−k_m²d²/2} = r^{m²} with r = e^{−k_1²d²/2} (k_m = m·k_1), by the
        // recurrence r^{(m+1)²} = r^{m²}·r^{2m+1}; the modes' c_m carry e^{−k_m²σ²/2}.
        let r = match self.modes.first() {
            Some(&(_, k1, _)) if self.decay => (-0.5 * k1 * k1 * d * d).exp(),
            _ => 1.0,
        };
        let (mut decay, mut ratio) = (r, r * r * r);
        // sin mu and cos mu by the rotation recurrence (the modes are m = 1, 2, …).
        let (s1, c1) = u.sin_cos();
        let (mut s, mut co) = (0.0, 1.0);
        for &(m, k, c) in &self.modes {
            (s, co) = (s * c1 + co * s1, co * c1 - s * s1);
            let e = c * decay;
            decay *= ratio;
            ratio *= r * r;
            let (e1, e2, e3) = if self.decay {
                let k2 = k * k;
                (
                    -k2 * d * e,
                    (k2 * k2 * d * d - k2) * e,
                    (-k2 * k2 * k2 * d * d * d + 3.0 * k2 * k2 * d) * e,
                )
            } else {
                (0.0, 0.0, 0.0)
            };
            sum += e * s;
            st += e * m * co;
            sd += e1 * s;
            stt -= e * m * m * s;
            std_ += e1 * m * co;
            sdd += e2 * s;
            sttt -= e * m * m * m * co;
            sttd -= e1 * m * m * s;
            stdd += e2 * m * co;
            sddd += e3 * s;
        }
        f.v = sum;
        f.d = [st, sd];
        f.h = [[stt, std_], [std_, sdd]];
        f.t = [[[sttt, sttd], [sttd, stdd]], [[sttd, stdd], [stdd, sddd]]];
        let (x, y) = self.smooth.eval(u);
        let uj = Jet::variable(u, 0);
        let dx = uj.compose([x[1], x[2], x[3], x[4]]);
        let dy = uj.compose([y[1], y[2], y[3], y[4]]);
        let w = dx.mul(&dx).add_scaled(1.0, &dy.mul(&dy)).sqrt().recip();
        f.mul(&w)
    }

    /// The label `u` of `(x, y)` (its foot on the smooth curve), from its foot parameter `t`
    /// on the spline.
    fn label(&self, x: f64, y: f64, t: f64) -> f64 {
        let knots = &self.frame.knots;
        let n = knots.len() - 1;
        let step_u = std::f64::consts::PI / n as f64;
        // The spline's parameter mapped to the index linearly between knots (mirrored ends).
        let index = |t: f64| {
            let k = knots.partition_point(|&v| v <= t).clamp(1, n);
            (k - 1) as f64 + (t - knots[k - 1]) / (knots[k] - knots[k - 1])
        };
        let length = self.frame.length;
        let start = if t < 0.0 {
            -index(-t) * step_u
        } else if t > length {
            std::f64::consts::PI * 2.0 - index(2.0 * length - t) * step_u
        } else {
            index(t) * step_u
        };
        foot_parameter(
            &|u| self.smooth.eval_first::<4>(u),
            x,
            y,
            start,
            start - 4.0 * step_u,
            start + 4.0 * step_u,
            std::f64::consts::PI,
        )
        .unwrap_or(start)
    }

    /// The foot point's parameter and the signed distance (m, positive outside) of `(x, y)`,
    /// or `None` far from the membrane.
    pub fn foot(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        self.frame.project(x, y.max(0.0))
    }

    /// `ψ_J` continued across the membrane (zero below the depth `δ`), from the foot point.
    fn stream_continued(&self, x: f64, y: f64, foot: (f64, f64)) -> Jet {
        let (t0, d0) = foot;
        if -d0 >= self.depth {
            return Jet::constant(0.0);
        }
        let y = y.max(0.0);
        let (_, dj) = self.frame.project_jet(x, y, t0);
        let u0 = self.label(x, y, t0);
        let (cx, cy) = self.smooth.eval(u0);
        let uj = foot_jet(&cx, &cy, x, y, u0);
        let dv = Jet::variable(d0, 1);
        let mut g = [0.0; 4];
        // sin ku and cos ku by the rotation recurrence.
        let (s1, c1) = u0.sin_cos();
        let (mut sn, mut cs) = (-s1, c1);
        for (m, a) in self.inverse_depth.iter().enumerate() {
            let k = m as f64;
            (sn, cs) = (sn * c1 + cs * s1, cs * c1 - sn * s1);
            g[0] += a * cs;
            g[1] -= a * k * sn;
            g[2] -= a * k * k * cs;
            g[3] += a * k * k * k * sn;
        }
        // s = −d/δ(u) as a jet in (u, d), and the envelope of it.
        let sj = dv.mul(&Jet::variable(u0, 0).compose(g)).scale(-1.0);
        if sj.v >= 1.0 {
            return Jet::constant(0.0);
        }
        let chi = sj.compose(envelope(sj.v));
        let half_d2 = dv.mul(&dv).scale(0.5);
        let psi = self.profile(u0, d0).mul(&chi.mul(&half_d2));
        psi.chain(&uj, &dj)
    }

    /// `ψ_J` at `(x, y)` as a jet (zero outside the membrane and below the band).
    pub fn stream_jet(&self, x: f64, y: f64) -> Jet {
        match self.foot(x, y) {
            Some(foot) if foot.1 < 0.0 => self.stream_continued(x, y, foot),
            _ => Jet::constant(0.0),
        }
    }

    /// `u_J = curl ψ_J` (m/s).
    pub fn velocity(&self, x: f64, y: f64) -> [f64; 2] {
        let p = self.stream_jet(x, y);
        [p.d[1], -p.d[0]]
    }

    /// The bulk load `μ(Δu_J)` of the formula continued across the membrane (N/m³).
    pub fn bulk_load_continued(&self, x: f64, y: f64) -> [f64; 2] {
        let Some(foot) = self.foot(x, y) else {
            return [0.0; 2];
        };
        let p = self.stream_continued(x, y, foot);
        let lap_x = p.t[0][0][0] + p.t[0][1][1];
        let lap_y = p.t[1][0][0] + p.t[1][1][1];
        [self.viscosity * lap_y, -self.viscosity * lap_x]
    }

    /// The tangential load density the field carries at the membrane point of spline
    /// parameter `t` (N/m², along increasing `t`).
    pub fn tangential_density(&self, t: f64) -> f64 {
        let (x, y) = self.frame.eval(t);
        let u = self.label(x[0], y[0], t);
        -self.frame.orient * self.viscosity * self.profile(u, 0.0).v
    }

    pub(super) fn viscosity_of(&self) -> f64 {
        self.viscosity
    }

    /// The membrane curve.
    pub fn frame(&self) -> &Frame {
        &self.frame
    }
}

/// The envelope `χ = (1 − s²)⁴` of `s = −d/δ` and its first three derivatives in `s`: 1 with
/// zero slope on the membrane, zero with three derivatives at `s = 1` (so that the bulk load
/// is continuous there), the polynomial continued outside (`s < 0`). The third derivative
/// of the profile `½d²χ`, which the bulk load follows, stays below `7.5/δ`, while `1 − S(s)`
/// with the C³ step `S` (the polar frame's) reaches `60/δ`: a 3-cell band does not resolve
/// that peak at its inner edge (ΔP of a frozen shape moved by 3e-4 between bands of
/// 0.12 … 0.21 radii). `(1 − s)⁴(1 + 2s)` is gentler still (`6.7/δ`) but carries a third of
/// the field's depth less, and the circle's order fell to 2 with it.
fn envelope(s: f64) -> [f64; 4] {
    if s >= 1.0 {
        return [0.0; 4];
    }
    let q = 1.0 - s * s;
    let (q2, q3) = (q * q, q * q * q);
    [
        q2 * q2,
        -8.0 * s * q3,
        -8.0 * q3 + 48.0 * s * s * q2,
        144.0 * s * q2 - 192.0 * s * s * s * q,
    ]
}
