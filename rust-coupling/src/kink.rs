//! The membrane's tangential self-mobility: a local correction of the sampled membrane
//! velocity for the kink a tangential load puts in the velocity (`coupling.kink_correction =
//! "local"`; docs/PHYSICS.md §7, docs/STUDIES.md §3, "A local correction of the kink").
//!
//! **Why.** Across a membrane carrying the line load `f` (Eq. 18's nodal forces over their
//! lengths) the Stokes jump conditions are `[p] = f_n` and `μ[∂u/∂n] = −f_τ τ`: the normal part
//! makes the pressure jump and leaves the velocity C¹, the tangential part puts a kink in the
//! tangential velocity, whose peak is on the membrane. The immersed boundary (the adjoint pair
//! of the stream-function sampling, Eq. 11's `U = u(X)`) spreads the load over a few cells and
//! samples the velocity over the same width, so it sees the kinked profile averaged over that
//! width: in the 1-D picture `u_τ(s) = U − (f_τ/2μ)|s|` near the membrane (s the normal
//! distance), the sample is low by `(f_τ/2μ)·E|s|`, E the mean over the transfer's kernel. The
//! membrane's velocity is first order wrong in the cell size under a tangential load, while a
//! normal load gives second order (docs/STUDIES.md §3, "Where the first order comes from").
//!
//! **The correction** adds that missing local part, a positive tangential self-mobility:
//!
//! ```text
//! U_k += τ_k · (W D W g)_k,   g_k = F_k·τ_k,   D_k = c·h_n,k / (μ·Δs_k),
//! ```
//!
//! - `τ_k` the unit central chord `(X_{k+1} − X_{k−1})/|…|`, `Δs_k` the mean of the node's two
//!   segment lengths (so `g_k/Δs_k` is the load density `f_τ`);
//! - `h_n,k = √((n_x Δx)² + (n_y Δy)²)` the cell size along the membrane's normal `n`, with
//!   `Δx = L/nx` and `Δy = H(x)/ny` the local cell (the stream function's own map,
//!   `x = ξL/nx`, `y = ηH(x)/ny`);
//! - `c` = [`coefficient`]`(spline, Δx/Δy)`, measured once on a fixed circle under a smooth
//!   tangential load against a kink-free reference, on cells of five shapes, `Δx/Δy` = 0.58 …
//!   3.5 (`rust-fluid/examples/tangential_mobility.rs`; independent of every coupled run it
//!   corrects), for each spline of the stream function (`coupling.stream_spline`). Through the
//!   interpolating spline ([`ASPECT_CALIBRATION`]) it is least near square cells (0.079) and
//!   9 % more on cells as flat as the throat's (`Δx/Δy` = 2.33 on the paper's `nx = 9·ny`);
//!   through the quasi-interpolating one ([`QUASI_ASPECT_CALIBRATION`]) it is 0.146–0.152 on
//!   every shape (its kernel is wider);
//! - `W` the symmetric binomial filter `(¼, ½, ¼)` along the ring (periodic on a closed ring;
//!   on a half ring the end nodes on the axis take no correction, their `f_τ` is zero by
//!   symmetry). `W` leaves the resolved modes alone (`1 − (kΔs)²/4`) and removes the
//!   node-to-node mode, which the fluid cannot resolve: without it the correction's flat
//!   response would dominate there and the coupling would need more iterations the finer the
//!   mesh (docs/STUDIES.md §3).
//!
//! **What it keeps.** The added velocity is along the chord, so the polygon's area rate
//! `dA/dt = ½ Σ_k U_k × (X_{k+1} − X_{k−1})` is unchanged exactly: the stream function's area
//! conservation stands. The operator `M = T W D W Tᵀ` is symmetric positive semi-definite, so
//! the membrane's power is `Σ F·U = b·u + gᵀWDWg ≥ b·u`: the correction only dissipates, and
//! implicit coupling stays energy-stable. It lives here, in the coupling, so both fluids get
//! the same membrane velocity and `capsule cross-check` still compares like with like.
//!
//! **What it is not.** A local model with one calibrated coefficient per cell shape: per
//! node, the fixed circle's first-order error scatters by ±25 % around `c` through the
//! interpolating spline (it depends on the normal's angle to the grid and on where the node
//! sits in its cell; ±7 % through the quasi-interpolating one, whose kernel is the same in
//! every cell), so the correction removes the mean of the first-order term, not all of it. A `c` resolved in the normal's
//! angle as well, calibrated the same way, made the coupled runs worse, and a factor on `c`
//! that helps one scene hurts another (docs/STUDIES.md §3, "The normal's angle, coupled, and
//! a frozen shape"). It is calibrated for the stream-function sampling with adjoint
//! spreading only; the case validation refuses other transfers.

use capsule_case::case::StreamSpline;
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_membrane::RingKind;
use nalgebra::Vector2;
use std::ops::Range;

/// `c` on square cells, the tangential self-mobility of the stream-function transfer in units
/// of `h_n·f_τ/μ`: the least-squares fit of the fixed circle's tangential errors on its two
/// finest levels, ny = 36 and 72 (0.0783 and 0.0789; 0.0803 and 0.0786 on ny = 9 and 18; the
/// per-node ratios scatter by ±0.021 around a mean of 0.085–0.088),
/// `cargo run --release -p capsule-fluid --example tangential_mobility`.
pub const COEFFICIENT: f64 = 0.079;

/// `c` against the cells' aspect `r = Δx/Δy` at the circle's centre: `(r, c)`, each the mean of
/// the least-squares fits on ny = 36 and 72 of the same circle on a mesh of `nx = k·ny` cells,
/// `tangential_mobility -- --nx-per-ny k` for k = 18, 9, 6, 4, 3 (2026-12-22), so
/// `r = (L/k)/H(x₀) = 10.50/k` (the circle sits at x₀ = 0.75 mm, where H = 0.4288 mm). The
/// coarser levels ny = 9 and 18 agree within 3 %, except ny = 9 at the flattest (27×9 cells,
/// 28 % low). The transfer's kernel is a tensor product in the cells' index coordinates, so
/// its width along the normal is not `h_n` alone once the cells are not square: `c` grows
/// with `|ln r|` either way from its least near square cells.
pub const ASPECT_CALIBRATION: [(f64, f64); 5] = [
    (0.583, 0.0836),
    (1.166, COEFFICIENT),
    (1.749, 0.0825),
    (2.624, 0.0875),
    (3.499, 0.0885),
];

/// `c` of the quasi-interpolating spline (`coupling.stream_spline = "quasi-interpolating"`)
/// against the cells' aspect, measured as [`ASPECT_CALIBRATION`] is,
/// `tangential_mobility -- --spline quasi-interpolating --nx-per-ny k` for k = 18, 9, 6, 4, 3
/// (2026-12-22; the mean of ny = 36 and 72, which agree within 0.3 %; ny = 9 and 18 within
/// 3 % except the flattest two at ny = 9, 13 and 27 % low). Nearly twice the interpolating
/// spline's (its kernel is wider: the B-spline's support is four cells) and nearly the same on
/// every shape, 0.146–0.152; per node the ratio scatters by ±7 % on the finest level, against
/// ±25 % for the interpolating spline, whose kernel changes shape with a node's position in
/// its cell.
pub const QUASI_ASPECT_CALIBRATION: [(f64, f64); 5] = [
    (0.583, 0.1491),
    (1.166, 0.1461),
    (1.749, 0.1482),
    (2.624, 0.1512),
    (3.499, 0.1518),
];

/// `c` for cells of aspect `Δx/Δy` under the stream function's spline `spline`: its table
/// ([`ASPECT_CALIBRATION`], [`QUASI_ASPECT_CALIBRATION`]) interpolated linearly in
/// `ln(Δx/Δy)`, held at its end values outside 0.58 … 3.5 (not measured there).
pub fn coefficient(spline: StreamSpline, aspect: f64) -> f64 {
    let table = match spline {
        StreamSpline::Interpolating => &ASPECT_CALIBRATION,
        StreamSpline::QuasiInterpolating => &QUASI_ASPECT_CALIBRATION,
    };
    let r = aspect.clamp(table[0].0, table[table.len() - 1].0);
    for pair in table.windows(2) {
        let ((r0, c0), (r1, c1)) = (pair[0], pair[1]);
        if r <= r1 {
            let t = (r / r0).ln() / (r1 / r0).ln();
            return c0 + t * (c1 - c0);
        }
    }
    table[table.len() - 1].1
}

/// The correction for one case: its mesh, viscosity and rings.
#[derive(Clone, Debug)]
pub struct KinkCorrection {
    viscosity: f64,
    /// The stream function's spline, whose `c` the correction uses.
    spline: StreamSpline,
    /// `Δx = L/nx`.
    dx: f64,
    /// The mesh's channel (for `H(x)`) and its cells across, `ny` (`Δy = H(x)/ny`).
    channel: Channel,
    ny: usize,
    /// Each ring's slice of the concatenated nodes, and whether it is closed.
    rings: Vec<(Range<usize>, RingKind)>,
}

impl KinkCorrection {
    /// The correction with the calibrated [`coefficient`] of the stream function's spline
    /// `spline` on `mesh`, for a fluid of viscosity `viscosity` (Pa·s) and membranes laid out
    /// as `rings`.
    pub fn new(
        mesh: &QuadMesh,
        viscosity: f64,
        spline: StreamSpline,
        rings: Vec<(Range<usize>, RingKind)>,
    ) -> Self {
        KinkCorrection {
            viscosity,
            spline,
            dx: mesh.channel.length / mesh.nx as f64,
            channel: mesh.channel.clone(),
            ny: mesh.ny,
            rings,
        }
    }

    /// The local cell at `x`: `(Δx, Δy)` (m).
    fn cell(&self, x: &Vector2<f64>) -> (f64, f64) {
        (self.dx, self.channel.height(x.x) / self.ny as f64)
    }

    /// The cell size along the unit normal `n` at `x` (m).
    fn normal_cell_size(&self, x: &Vector2<f64>, n: &Vector2<f64>) -> f64 {
        let (dx, dy) = self.cell(x);
        (n.x * dx).hypot(n.y * dy)
    }

    /// `c·h_n` at `x` for the normal `n` (m): the local mobility's length.
    fn mobility_length(&self, x: &Vector2<f64>, n: &Vector2<f64>) -> f64 {
        let (dx, dy) = self.cell(x);
        coefficient(self.spline, dx / dy) * self.normal_cell_size(x, n)
    }

    /// The velocity the correction adds at positions `x` under nodal forces `f` (N/m).
    pub fn velocity(&self, x: &[Vector2<f64>], f: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
        let mut du = vec![Vector2::zeros(); x.len()];
        for (range, kind) in &self.rings {
            let (xs, fs) = (&x[range.clone()], &f[range.clone()]);
            let closed = *kind == RingKind::Closed;
            let n = xs.len();
            // Nodes that take a correction and their neighbours (periodic when closed).
            let active: Vec<usize> = if closed {
                (0..n).collect()
            } else {
                (1..n.saturating_sub(1)).collect()
            };
            let prev = |k: usize| if k == 0 { n - 1 } else { k - 1 };
            let next = |k: usize| if k + 1 == n { 0 } else { k + 1 };
            let mut tau = vec![Vector2::zeros(); n];
            let mut d = vec![0.0; n];
            let mut g = vec![0.0; n];
            for &k in &active {
                let (a, b) = (xs[prev(k)], xs[next(k)]);
                let chord = b - a;
                let length = chord.norm();
                if length == 0.0 {
                    continue;
                }
                tau[k] = chord / length;
                let ds = 0.5 * ((xs[k] - a).norm() + (b - xs[k]).norm());
                let normal = Vector2::new(-tau[k].y, tau[k].x);
                d[k] = self.mobility_length(&xs[k], &normal) / (self.viscosity * ds);
                g[k] = fs[k].dot(&tau[k]);
            }
            let g = filter(
                &filter(&g, closed)
                    .iter()
                    .zip(&d)
                    .map(|(g, d)| g * d)
                    .collect::<Vec<_>>(),
                closed,
            );
            for &k in &active {
                du[range.start + k] = tau[k] * g[k];
            }
        }
        du
    }

    /// `u += ` [`KinkCorrection::velocity`].
    pub fn correct(&self, x: &[Vector2<f64>], f: &[Vector2<f64>], u: &mut [Vector2<f64>]) {
        for (u, du) in u.iter_mut().zip(self.velocity(x, f)) {
            *u += du;
        }
    }
}

/// The binomial filter `(¼, ½, ¼)` along a ring: periodic when closed; on a half ring the ends
/// are held at zero (values there are zero on entry), which keeps the filter symmetric.
fn filter(g: &[f64], closed: bool) -> Vec<f64> {
    let n = g.len();
    if n < 3 {
        return vec![0.0; n];
    }
    let mut out = vec![0.0; n];
    for k in 0..n {
        let (p, q) = match (k, closed) {
            (0, false) => continue,
            (k, false) if k + 1 == n => continue,
            (0, true) => (n - 1, 1),
            (k, true) if k + 1 == n => (k - 1, 0),
            (k, _) => (k - 1, k + 1),
        };
        out[k] = 0.25 * g[p] + 0.5 * g[k] + 0.25 * g[q];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use capsule_case::case::MeshSpec;
    use capsule_case::Channel;
    use std::f64::consts::PI;

    fn mesh() -> QuadMesh {
        let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
        QuadMesh::channel(&channel, &MeshSpec { nx: 81, ny: 9 })
    }

    /// A wobbly closed ring or half ring of `n` nodes and forces of both kinds on it.
    fn ring(n: usize, closed: bool) -> (Vec<Vector2<f64>>, Vec<Vector2<f64>>) {
        let span = if closed { 2.0 * PI } else { PI };
        let segments = if closed { n } else { n - 1 };
        let x: Vec<_> = (0..n)
            .map(|k| {
                let th = span * k as f64 / segments as f64;
                let r = 0.2e-3 * (1.0 + 0.1 * (3.0 * th).cos());
                Vector2::new(1.0e-3 + r * th.cos(), r * th.sin())
            })
            .collect();
        let f: Vec<_> = (0..n)
            .map(|k| {
                let s = k as f64;
                Vector2::new(1e-6 * (1.3 * s).sin(), 1e-6 * (0.7 * s + 0.4).cos())
            })
            .collect();
        (x, f)
    }

    fn correction(n: usize, closed: bool) -> KinkCorrection {
        let kind = if closed {
            RingKind::Closed
        } else {
            RingKind::Half
        };
        KinkCorrection::new(
            &mesh(),
            1e-3,
            StreamSpline::Interpolating,
            vec![(0..n, kind)],
        )
    }

    #[test]
    fn the_added_velocity_keeps_the_polygon_area_rate() {
        for closed in [true, false] {
            let n = 41;
            let (x, f) = ring(n, closed);
            let du = correction(n, closed).velocity(&x, &f);
            // dA/dt = ½ Σ U_k × (X_{k+1} − X_{k−1}); a half ring's ends move along the axis.
            let range = if closed { 0..n } else { 1..n - 1 };
            let mut rate = 0.0;
            let mut scale = 0.0;
            for k in range {
                let chord = x[(k + 1) % n] - x[(k + n - 1) % n];
                rate += 0.5 * (du[k].x * chord.y - du[k].y * chord.x);
                scale += 0.5 * du[k].norm() * chord.norm();
            }
            assert!(scale > 0.0);
            assert!(
                rate.abs() <= 1e-13 * scale,
                "closed {closed}: {rate:e} of {scale:e}"
            );
        }
    }

    #[test]
    fn the_correction_is_symmetric_and_dissipative() {
        for closed in [true, false] {
            let n = 41;
            let (x, f) = ring(n, closed);
            let c = correction(n, closed);
            let g: Vec<_> = f.iter().map(|v| Vector2::new(v.y, -0.5 * v.x)).collect();
            let dot = |a: &[Vector2<f64>], b: &[Vector2<f64>]| -> f64 {
                a.iter().zip(b).map(|(a, b)| a.dot(b)).sum()
            };
            let (mf, mg) = (c.velocity(&x, &f), c.velocity(&x, &g));
            let (fmg, gmf) = (dot(&f, &mg), dot(&g, &mf));
            assert!((fmg - gmf).abs() <= 1e-12 * fmg.abs().max(gmf.abs()));
            for h in [&f, &g] {
                assert!(dot(h, &c.velocity(&x, h)) > 0.0);
            }
            // A half ring's end nodes take nothing.
            if !closed {
                assert_eq!(mf[0], Vector2::zeros());
                assert_eq!(mf[n - 1], Vector2::zeros());
            }
        }
    }

    #[test]
    fn a_normal_load_takes_no_correction() {
        let n = 41;
        let (x, _) = ring(n, true);
        let f: Vec<_> = (0..n)
            .map(|k| {
                let chord = x[(k + 1) % n] - x[(k + n - 1) % n];
                Vector2::new(-chord.y, chord.x) * (k as f64).sin()
            })
            .collect();
        let c = correction(n, true);
        let du = c.velocity(&x, &f);
        // The same forces turned along the chord: the scale of the correction.
        let along: Vec<_> = f.iter().map(|v| Vector2::new(v.y, -v.x)).collect();
        let scale = c
            .velocity(&x, &along)
            .iter()
            .map(|v| v.norm())
            .fold(0.0, f64::max);
        let worst = du.iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert!(
            scale > 0.0 && worst <= 1e-13 * scale,
            "{worst:e} of {scale:e}"
        );
    }

    /// The node-to-node mode, which the fluid cannot resolve, takes no correction: the filter
    /// `W` removes it (without `W` it would get the full `c h_n f_τ/μ`).
    #[test]
    fn the_node_to_node_mode_takes_no_correction() {
        let n = 200;
        let theta = |k: usize| 2.0 * PI * k as f64 / n as f64;
        let x: Vec<_> = (0..n)
            .map(|k| Vector2::new(1.0e-3 + 0.2e-3 * theta(k).cos(), 0.2e-3 * theta(k).sin()))
            .collect();
        let tau = |k: usize| Vector2::new(-theta(k).sin(), theta(k).cos());
        let sign = |k: usize| [1.0, -1.0][k % 2];
        let zigzag: Vec<_> = (0..n).map(|k| tau(k) * (1e-9 * sign(k))).collect();
        let smooth: Vec<_> = (0..n).map(|k| tau(k) * 1e-9).collect();
        let c = correction(n, true);
        let peak = |f: &[Vector2<f64>]| {
            c.velocity(&x, f)
                .iter()
                .map(|v| v.norm())
                .fold(0.0, f64::max)
        };
        // W acts on g before D: the zigzag is gone before h_n can mix it into other modes.
        assert!(
            peak(&zigzag) < 1e-12 * peak(&smooth),
            "{:e} vs {:e}",
            peak(&zigzag),
            peak(&smooth)
        );
    }

    /// On a circle under the smooth load `f_τ = A sin 2θ` the added tangential velocity is
    /// `c·h_n·f_τ/μ` up to the filter's `(1 − (kΔs)²/4)²` on mode 2: sign, factor, units.
    #[test]
    fn a_smooth_tangential_load_gets_c_h_f_over_mu() {
        let n = 800;
        let (radius, amplitude, mu) = (0.2e-3, 1e-3, 1e-3);
        let ds = 2.0 * PI * radius / n as f64;
        let theta = |k: usize| 2.0 * PI * k as f64 / n as f64;
        let x: Vec<_> = (0..n)
            .map(|k| Vector2::new(1.0e-3 + radius * theta(k).cos(), radius * theta(k).sin()))
            .collect();
        let tau = |k: usize| Vector2::new(-theta(k).sin(), theta(k).cos());
        let f: Vec<_> = (0..n)
            .map(|k| tau(k) * amplitude * (2.0 * theta(k)).sin() * ds)
            .collect();
        let c = correction(n, true);
        let du = c.velocity(&x, &f);
        let mut worst = 0.0_f64;
        for k in 0..n {
            let normal = Vector2::new(theta(k).cos(), theta(k).sin());
            let (dx, dy) = c.cell(&x[k]);
            let h = c.normal_cell_size(&x[k], &normal);
            let expected = coefficient(StreamSpline::Interpolating, dx / dy)
                * h
                * amplitude
                * (2.0 * theta(k)).sin()
                / mu;
            worst = worst.max((du[k].dot(&tau(k)) - expected).abs());
        }
        let scale = COEFFICIENT * 0.2e-3 * amplitude / mu;
        assert!(worst < 2e-3 * scale, "worst {worst:e} of {scale:e}");
    }

    /// The table's values at its nodes, linear in `ln r` between them (the midpoint in `ln r`
    /// of two nodes is their geometric mean), the end values outside, and the throat's value.
    #[test]
    fn the_coefficient_follows_its_calibration_table() {
        for (spline, table) in [
            (StreamSpline::Interpolating, &ASPECT_CALIBRATION),
            (StreamSpline::QuasiInterpolating, &QUASI_ASPECT_CALIBRATION),
        ] {
            let coefficient = |r| coefficient(spline, r);
            for &(r, c) in table {
                assert!((coefficient(r) - c).abs() < 1e-15, "r = {r}");
            }
            for pair in table.windows(2) {
                let ((r0, c0), (r1, c1)) = (pair[0], pair[1]);
                let mid = coefficient((r0 * r1).sqrt());
                assert!((mid - 0.5 * (c0 + c1)).abs() < 1e-15, "{r0}–{r1}: {mid}");
            }
            assert_eq!(coefficient(0.1), table[0].1);
            assert_eq!(coefficient(10.0), table[4].1);
        }
        // The seed channel on nx = 9·ny: Δx/Δy = 2.33 in the throat, where c is 9 % above
        // the square cells'.
        let throat = coefficient(StreamSpline::Interpolating, 0.5 / 0.215);
        assert!(
            throat > 1.08 * COEFFICIENT && throat < 1.10 * COEFFICIENT,
            "{throat}"
        );
    }
}
