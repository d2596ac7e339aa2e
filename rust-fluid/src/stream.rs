//! The membrane velocity from a C¹ stream function (`coupling.sampling = "stream-function"`;
//! docs/ARCHITECTURE.md, "Membrane velocity and force spreading").
//!
//! Point-force immersed boundaries sample the fluid velocity at the membrane nodes with the
//! velocity basis (`points`). A Q2 velocity is continuous but not divergence-free pointwise,
//! and its derivative jumps at cell edges: the polygon of the membrane, whose area changes
//! with the normal component of its node velocities, then loses area at first order in the
//! mesh size (−3.7 % over the paper's Fig. 3). Here the nodes move with a velocity that is
//! divergence-free at every point and C¹:
//!
//! 1. **ψ at the mesh vertices.** In 2-D a divergence-free velocity is the curl of a stream
//!    function, `u = ∂ψ/∂y`, `v = −∂ψ/∂x`, and `ψ(x, y) − ψ(x, y_b(x))` is the flux of `u`
//!    through the vertical segment from the bottom of the domain `y_b` to `(x, y)`. The bottom
//!    is the symmetry plane of the half channel (`y_b = 0`) or the lower wall of the full one
//!    (`y_b = −H(x)`); no fluid crosses either, so `ψ = 0` there is one constant for every
//!    column. Vertex `(i, j)` gets the sum of the fluxes through the vertical cell edges below
//!    it in column `i` (the caller computes those fluxes exactly from its velocity, e.g.
//!    Simpson's rule on the Q2 trace). For a velocity with zero net flux out of every cell
//!    (Q2–P1disc) these nodal values are the discrete stream function of the discrete
//!    velocity: the flux through any edge is the difference of ψ at its ends. In the full
//!    channel the reference is the lower wall, not the axis: an asymmetric flow crosses the
//!    axis, so ψ is not constant there, while a no-slip wall is a streamline (ψ on the axis is
//!    half the flow rate for a symmetric flow; the velocity does not depend on the constant).
//! 2. **A tensor-product cubic spline** `Ψ(ξ, η)` through the nodal values, in the mesh's
//!    index coordinates `ξ = x·nx/L`, `η = y·ny/H(x) + j_a` (node `(i, j)` at `(ξ, η) = (i, j)`;
//!    `j_a` the row of the axis, 0 in the half channel and `ny` in the full one), with `H` the
//!    wall itself (not its chords): the map is smooth, so `ψ(x, y) = Ψ(ξ(x), η(x, y))` is C²
//!    wherever `Ψ` is. End conditions (`spline`): not-a-knot at the inlet and the outlet,
//!    natural on the axis of the half channel (ψ is odd in y about the symmetry plane), zero
//!    slope at a wall (`∂ψ/∂η ∝ u = 0`, no slip) — at both ends of a column of the full
//!    channel. For data odd about the axis the full channel's clamped spline is odd too, so its
//!    second derivative vanishes on the axis: it is the half channel's spline and its mirror.
//!    The spline is built in Hermite form: the nodal slopes `Ψ_ξ`, `Ψ_η` and the cross slope
//!    `Ψ_ξη` from the 1-D spline systems, then the bicubic Hermite patch of each cell (the
//!    bicubic spline, de Boor's construction).
//!
//!    With `coupling.stream_spline = "quasi-interpolating"`
//!    ([`StreamFunction::quasi_interpolating`], [`quasi`]) the Hermite data are instead those
//!    of the quasi-interpolating cubic B-spline in each direction: it does not pass through
//!    the nodal values (it is exact for cubics, C² and its kernel is the same at every point),
//!    so the immersed boundary's error no longer changes with a node's position in its cell as
//!    the interpolating spline's does (docs/STUDIES.md §3, "The error's grid-position part").
//!    Its ends: linear continuation at the inlet and the outlet, odd about the axis, and at a
//!    wall zero slope with the wall's own value (no slip, and the wall a streamline).
//! 3. **The velocity at a point** is the curl through the map:
//!
//!    ```text
//!    u = Ψ_η · ny/H(x),     v = −Ψ_ξ · nx/L + Ψ_η · (η − j_a) H′(x)/H(x),
//!    ```
//!
//!    divergence-free pointwise (the curl of a C² function), zero normal component on the
//!    axis of the half channel (`Ψ = 0` there) and zero tangential one at a wall.
//!
//! Every step is linear in the fluxes, so the whole sampling is one linear map `S` from the
//! fluxes to the point velocities. [`StreamFunction::spread`] applies its transpose: forces
//! `F_j` become loads on the fluxes, `f̄ = Sᵀ F`, which the fluid turns into loads on its
//! velocity unknowns with the transpose of its flux rule. With that spreading
//! (`coupling.spreading = "adjoint"`) the power balance `Σ F·U = b·u` holds to round-off, as
//! it does for the basis pair.
//!
//! Layouts, with `ny` here the rows of the mesh (`QuadMesh::rows`: `2·ny` in the full
//! channel): fluxes `flux[i·ny + k]` through the edge of column `i ∈ 0..=nx` between vertex
//! rows `k` and `k+1` (positive along +x); nodal values `ψ[i·(ny+1) + j]`.

pub mod quasi;
pub mod spline;

use capsule_case::channel::Domain;
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use quasi::{Ghost, QuasiSpline};
use spline::{hermite, SlopeOperator, SplineEnd};

/// The nodal data of the bicubic Hermite spline: values and the three slopes in index
/// coordinates, each `ψ[i·(ny+1) + j]`-indexed.
#[derive(Clone, Debug, PartialEq)]
pub struct Hermite {
    pub value: Vec<f64>,
    pub d_xi: Vec<f64>,
    pub d_eta: Vec<f64>,
    pub d_xi_eta: Vec<f64>,
}

impl Hermite {
    fn zeros(n: usize) -> Self {
        Hermite {
            value: vec![0.0; n],
            d_xi: vec![0.0; n],
            d_eta: vec![0.0; n],
            d_xi_eta: vec![0.0; n],
        }
    }

    fn data(&self) -> [&Vec<f64>; 4] {
        [&self.value, &self.d_xi, &self.d_eta, &self.d_xi_eta]
    }

    fn data_mut(&mut self) -> [&mut Vec<f64>; 4] {
        [
            &mut self.value,
            &mut self.d_xi,
            &mut self.d_eta,
            &mut self.d_xi_eta,
        ]
    }
}

/// How a point velocity depends on the Hermite data of its cell: the 4 corner nodes and,
/// per corner and datum (value, ξ-slope, η-slope, cross slope), the weights of `Ψ_ξ` and
/// `Ψ_η` at the point; and the curl's factors `u = a_ξ Ψ_ξ + a_η Ψ_η`.
struct PointStencil {
    corners: [usize; 4],
    w_xi: [[f64; 4]; 4],
    w_eta: [[f64; 4]; 4],
    a_xi: [f64; 2],
    a_eta: [f64; 2],
}

/// The stream-function sampling of one mesh.
#[derive(Clone, Debug)]
pub struct StreamFunction {
    nx: usize,
    /// Rows of the mesh.
    ny: usize,
    /// Cells between the axis and the wall, `ny/H(x)` the map's `∂η/∂y`.
    half_rows: usize,
    /// The row of the axis, `j_a`.
    axis_row: usize,
    channel: Channel,
    /// Height of every vertical edge, `[i·ny + k]` (m).
    edge_heights: Vec<f64>,
    along: SlopeOperator,
    across: SlopeOperator,
    /// The quasi-interpolating B-spline along and across instead of the interpolating one
    /// ([`StreamFunction::quasi_interpolating`]).
    quasi: Option<(QuasiSpline, QuasiSpline)>,
}

impl StreamFunction {
    /// The sampling of `mesh` (half channel: natural end on the axis, clamped at the wall;
    /// full channel: clamped at both walls).
    ///
    /// # Panics
    /// With fewer than 3 cells along the channel (the not-a-knot ends need 4 nodes).
    pub fn new(mesh: &QuadMesh) -> Self {
        let (nx, ny) = (mesh.nx, mesh.rows());
        let bottom = match mesh.domain() {
            Domain::Full => SplineEnd::Clamped,
            _ => SplineEnd::Natural,
        };
        let node = |i: usize, j: usize| mesh.nodes[j * (nx + 1) + i];
        let mut edge_heights = Vec::with_capacity((nx + 1) * ny);
        for i in 0..=nx {
            for k in 0..ny {
                edge_heights.push(node(i, k + 1)[1] - node(i, k)[1]);
            }
        }
        StreamFunction {
            nx,
            ny,
            half_rows: mesh.ny,
            axis_row: mesh.axis_row(),
            channel: mesh.channel.clone(),
            edge_heights,
            along: SlopeOperator::new(nx + 1, SplineEnd::NotAKnot, SplineEnd::NotAKnot),
            across: SlopeOperator::new(ny + 1, bottom, SplineEnd::Clamped),
            quasi: None,
        }
    }

    /// The sampling of `mesh` through the quasi-interpolating cubic B-spline ([`quasi`]):
    /// linear continuation at the inlet and the outlet, odd about the axis of the half
    /// channel, and at a wall zero slope with the wall's own value (no slip, and the wall a
    /// streamline).
    pub fn quasi_interpolating(mesh: &QuadMesh) -> Self {
        let mut sf = StreamFunction::new(mesh);
        let bottom = match mesh.domain() {
            Domain::Full => Ghost::Wall,
            _ => Ghost::Odd,
        };
        sf.quasi = Some((
            QuasiSpline::new(sf.nx + 1, Ghost::Linear, Ghost::Linear),
            QuasiSpline::new(sf.ny + 1, bottom, Ghost::Wall),
        ));
        sf
    }

    /// Number of vertical edges, the length of a flux vector.
    pub fn edges(&self) -> usize {
        (self.nx + 1) * self.ny
    }

    /// Height of vertical edge `e = i·ny + k` (m).
    pub fn edge_height(&self, e: usize) -> f64 {
        self.edge_heights[e]
    }

    /// ψ at the vertices: the cumulative flux from the bottom (axis or lower wall) up each
    /// column.
    pub fn nodal_psi(&self, flux: &[f64]) -> Vec<f64> {
        assert_eq!(flux.len(), self.edges(), "one flux per vertical edge");
        let (nx, ny) = (self.nx, self.ny);
        let mut psi = vec![0.0; (nx + 1) * (ny + 1)];
        for i in 0..=nx {
            for k in 0..ny {
                psi[i * (ny + 1) + k + 1] = psi[i * (ny + 1) + k] + flux[i * ny + k];
            }
        }
        psi
    }

    /// The transpose of [`StreamFunction::nodal_psi`]: loads on the fluxes from loads on ψ.
    fn nodal_psi_transpose(&self, psi_bar: &[f64]) -> Vec<f64> {
        let (nx, ny) = (self.nx, self.ny);
        let mut flux_bar = vec![0.0; self.edges()];
        for i in 0..=nx {
            let mut above = 0.0;
            for k in (0..ny).rev() {
                above += psi_bar[i * (ny + 1) + k + 1];
                flux_bar[i * ny + k] = above;
            }
        }
        flux_bar
    }

    /// The Hermite data of the spline through the nodal values.
    pub fn hermite(&self, psi: &[f64]) -> Hermite {
        let (nx, ny) = (self.nx, self.ny);
        let m = ny + 1;
        let mut h = Hermite::zeros(psi.len());
        if let Some((along, across)) = &self.quasi {
            // Across every column: values and slopes in η; then along every row, in ξ.
            let (mut v_eta, mut d_eta) = (vec![0.0; psi.len()], vec![0.0; psi.len()]);
            for i in 0..=nx {
                let col = i * m..(i + 1) * m;
                v_eta[col.clone()].copy_from_slice(&across.values(&psi[col.clone()]));
                d_eta[col.clone()].copy_from_slice(&across.slopes(&psi[col]));
            }
            let mut row = vec![0.0; nx + 1];
            for j in 0..m {
                for (src, value, slope) in [
                    (&v_eta, &mut h.value, &mut h.d_xi),
                    (&d_eta, &mut h.d_eta, &mut h.d_xi_eta),
                ] {
                    for i in 0..=nx {
                        row[i] = src[i * m + j];
                    }
                    let (v, d) = (along.values(&row), along.slopes(&row));
                    for i in 0..=nx {
                        value[i * m + j] = v[i];
                        slope[i * m + j] = d[i];
                    }
                }
            }
            return h;
        }
        h.value.copy_from_slice(psi);
        // ξ-slopes along every row j.
        let mut row = vec![0.0; nx + 1];
        for j in 0..m {
            for i in 0..=nx {
                row[i] = psi[i * m + j];
            }
            for (i, s) in self.along.slopes(&row).into_iter().enumerate() {
                h.d_xi[i * m + j] = s;
            }
        }
        // η-slopes of the values and of the ξ-slopes along every column i.
        for i in 0..=nx {
            let col = i * m..(i + 1) * m;
            let d_eta = self.across.slopes(&psi[col.clone()]);
            let d_xi_eta = self.across.slopes(&h.d_xi[col.clone()]);
            h.d_eta[col.clone()].copy_from_slice(&d_eta);
            h.d_xi_eta[col].copy_from_slice(&d_xi_eta);
        }
        h
    }

    /// The transpose of [`StreamFunction::hermite`]: loads on ψ from loads on the data.
    fn hermite_transpose(&self, bar: &Hermite) -> Vec<f64> {
        let (nx, ny) = (self.nx, self.ny);
        let m = ny + 1;
        if let Some((along, across)) = &self.quasi {
            let n = bar.value.len();
            let (mut v_eta_bar, mut d_eta_bar) = (vec![0.0; n], vec![0.0; n]);
            let (mut row_v, mut row_d) = (vec![0.0; nx + 1], vec![0.0; nx + 1]);
            for j in 0..m {
                for (value, slope, out) in [
                    (&bar.value, &bar.d_xi, &mut v_eta_bar),
                    (&bar.d_eta, &bar.d_xi_eta, &mut d_eta_bar),
                ] {
                    for i in 0..=nx {
                        row_v[i] = value[i * m + j];
                        row_d[i] = slope[i * m + j];
                    }
                    let mut acc = vec![0.0; nx + 1];
                    along.add_values_transpose(&row_v, &mut acc);
                    along.add_slopes_transpose(&row_d, &mut acc);
                    for i in 0..=nx {
                        out[i * m + j] = acc[i];
                    }
                }
            }
            let mut psi_bar = vec![0.0; n];
            for i in 0..=nx {
                let col = i * m..(i + 1) * m;
                across.add_values_transpose(&v_eta_bar[col.clone()], &mut psi_bar[col.clone()]);
                across.add_slopes_transpose(&d_eta_bar[col.clone()], &mut psi_bar[col]);
            }
            return psi_bar;
        }
        let mut psi_bar = bar.value.clone();
        let mut d_xi_bar = bar.d_xi.clone();
        for i in 0..=nx {
            let col = i * m..(i + 1) * m;
            self.across
                .add_slopes_transpose(&bar.d_eta[col.clone()], &mut psi_bar[col.clone()]);
            self.across
                .add_slopes_transpose(&bar.d_xi_eta[col.clone()], &mut d_xi_bar[col]);
        }
        let (mut row_bar, mut out) = (vec![0.0; nx + 1], vec![0.0; nx + 1]);
        for j in 0..m {
            for i in 0..=nx {
                row_bar[i] = d_xi_bar[i * m + j];
            }
            out.fill(0.0);
            self.along.add_slopes_transpose(&row_bar, &mut out);
            for i in 0..=nx {
                psi_bar[i * m + j] += out[i];
            }
        }
        psi_bar
    }

    /// Index coordinates of `(x, y)`: `(ξ, η)` and the cell `(i, j)` (clamped to the mesh, so
    /// a point on the boundary or a hair outside it uses the nearest cell).
    fn index_coordinates(&self, x: f64, y: f64) -> (f64, f64, usize, usize) {
        let xi = x * self.nx as f64 / self.channel.length;
        let eta = y * self.half_rows as f64 / self.channel.height(x) + self.axis_row as f64;
        let i = (xi.floor().max(0.0) as usize).min(self.nx - 1);
        let j = (eta.floor().max(0.0) as usize).min(self.ny - 1);
        (xi, eta, i, j)
    }

    fn stencil(&self, p: [f64; 2]) -> PointStencil {
        let (xi, eta, i, j) = self.index_coordinates(p[0], p[1]);
        let (t, s) = (xi - i as f64, eta - j as f64);
        let (ht, dht) = hermite(t);
        let (hs, dhs) = hermite(s);
        let m = self.ny + 1;
        let mut corners = [0; 4];
        let (mut w_xi, mut w_eta) = ([[0.0; 4]; 4], [[0.0; 4]; 4]);
        // Corner (a, b): value basis index 2a, slope basis index 2a + 1 in `hermite`.
        for (c, (a, b)) in [(0, 0), (1, 0), (0, 1), (1, 1)].into_iter().enumerate() {
            corners[c] = (i + a) * m + (j + b);
            let (vt, st, dvt, dst) = (ht[2 * a], ht[2 * a + 1], dht[2 * a], dht[2 * a + 1]);
            let (vs, ss, dvs, dss) = (hs[2 * b], hs[2 * b + 1], dhs[2 * b], dhs[2 * b + 1]);
            // data order: value, ξ-slope, η-slope, cross slope
            w_xi[c] = [dvt * vs, dst * vs, dvt * ss, dst * ss];
            w_eta[c] = [vt * dvs, st * dvs, vt * dss, st * dss];
        }
        let x = p[0];
        let (height, slope) = (self.channel.height(x), self.channel.slope(x));
        PointStencil {
            corners,
            w_xi,
            w_eta,
            a_xi: [0.0, -(self.nx as f64) / self.channel.length],
            a_eta: [
                self.half_rows as f64 / height,
                (eta - self.axis_row as f64) * slope / height,
            ],
        }
    }

    /// `(u, v)` at `p` from the Hermite data.
    pub fn velocity(&self, h: &Hermite, p: [f64; 2]) -> [f64; 2] {
        let st = self.stencil(p);
        let (mut d_xi, mut d_eta) = (0.0, 0.0);
        for (c, &n) in st.corners.iter().enumerate() {
            for (d, data) in h.data().into_iter().enumerate() {
                d_xi += st.w_xi[c][d] * data[n];
                d_eta += st.w_eta[c][d] * data[n];
            }
        }
        [
            st.a_xi[0] * d_xi + st.a_eta[0] * d_eta,
            st.a_xi[1] * d_xi + st.a_eta[1] * d_eta,
        ]
    }

    /// ψ at `p` (m²/s) from the Hermite data (for tests and output).
    pub fn value(&self, h: &Hermite, p: [f64; 2]) -> f64 {
        let (xi, eta, i, j) = self.index_coordinates(p[0], p[1]);
        let (ht, _) = hermite(xi - i as f64);
        let (hs, _) = hermite(eta - j as f64);
        let m = self.ny + 1;
        let mut psi = 0.0;
        for (a, b) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let n = (i + a) * m + (j + b);
            let w = [
                ht[2 * a] * hs[2 * b],
                ht[2 * a + 1] * hs[2 * b],
                ht[2 * a] * hs[2 * b + 1],
                ht[2 * a + 1] * hs[2 * b + 1],
            ];
            for (d, data) in h.data().into_iter().enumerate() {
                psi += w[d] * data[n];
            }
        }
        psi
    }

    /// The velocities at `points` of the divergence-free field with these edge fluxes.
    pub fn sample(&self, flux: &[f64], points: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let h = self.hermite(&self.nodal_psi(flux));
        points.iter().map(|&p| self.velocity(&h, p)).collect()
    }

    /// The transpose of [`StreamFunction::sample`]: the loads `Sᵀ F` on the edge fluxes of
    /// the forces `forces[j]` at `points[j]`, so that `Σ_j F_j·U_j = f̄·flux` for every flux
    /// vector.
    pub fn spread(&self, points: &[[f64; 2]], forces: &[[f64; 2]]) -> Vec<f64> {
        assert_eq!(points.len(), forces.len(), "one force per point");
        let mut bar = Hermite::zeros((self.nx + 1) * (self.ny + 1));
        for (&p, f) in points.iter().zip(forces) {
            let st = self.stencil(p);
            let g_xi = f[0] * st.a_xi[0] + f[1] * st.a_xi[1];
            let g_eta = f[0] * st.a_eta[0] + f[1] * st.a_eta[1];
            for (c, &n) in st.corners.iter().enumerate() {
                for (d, data) in bar.data_mut().into_iter().enumerate() {
                    data[n] += g_xi * st.w_xi[c][d] + g_eta * st.w_eta[c][d];
                }
            }
        }
        self.nodal_psi_transpose(&self.hermite_transpose(&bar))
    }
}
