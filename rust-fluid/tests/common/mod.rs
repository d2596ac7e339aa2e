//! Shared helpers of the integration tests: channels, meshes and settings built directly
//! (not through the case parser).
#![allow(dead_code)]

use capsule_case::case::{Inertia, MeshSpec, Sampling, Spreading, TimeScheme, ViscousForm};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::{FluidSettings, NewtonSettings, PressureSpace};

/// The seed channel (Hs = 0.5 mm, H0 = 0.215 mm, L = 4.5 mm).
pub fn seed_channel() -> Channel {
    Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1)
}

pub fn straight_channel(hs: f64, length: f64) -> Channel {
    Channel::cosine(hs, hs, length, 1)
}

pub fn mesh(channel: &Channel, nx: usize, ny: usize) -> QuadMesh {
    QuadMesh::channel(channel, &MeshSpec { nx, ny })
}

/// Seed fluid: ρ = 1000, μ = 1e-3, V̄ = 1e-3 m/s (Re = 1).
pub fn settings(pressure: PressureSpace, viscous: ViscousForm, inertia: Inertia) -> FluidSettings {
    FluidSettings {
        density: 1000.0,
        viscosity: 1e-3,
        pressure,
        viscous_form: viscous,
        inertia,
        time_scheme: TimeScheme::Bdf1,
        mean_velocity: 1e-3,
        newton: NewtonSettings::default(),
        sampling: Sampling::Basis,
        stream_spline: capsule_case::case::StreamSpline::Interpolating,
        spreading: Spreading::Adjoint,
    }
}

/// log2 rates of successive errors on meshes refined by 2.
pub fn rates(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Kovasznay's exact Navier–Stokes solution on `[−0.5, 1.5] × [−0.5, 0.5]` (shifted onto the
/// channel `[0, 2] × [0, 1]`), unit velocity and length, `μ = 1/Re`, `ρ = 1`.
pub struct Kovasznay {
    pub re: f64,
    pub lambda: f64,
}

impl Kovasznay {
    pub fn new(re: f64) -> Self {
        let pi = std::f64::consts::PI;
        Kovasznay {
            re,
            lambda: 0.5 * re - (0.25 * re * re + 4.0 * pi * pi).sqrt(),
        }
    }
    pub fn u(&self, x: f64, y: f64) -> [f64; 2] {
        let (x, y) = (x - 0.5, y - 0.5);
        let tp = 2.0 * std::f64::consts::PI;
        let e = (self.lambda * x).exp();
        [
            1.0 - e * (tp * y).cos(),
            self.lambda / tp * e * (tp * y).sin(),
        ]
    }
    pub fn p(&self, x: f64) -> f64 {
        0.5 * (1.0 - (2.0 * self.lambda * (x - 0.5)).exp())
    }
    pub fn outlet_traction(&self, x: f64, y: f64) -> [f64; 2] {
        let (xs, ys) = (x - 0.5, y - 0.5);
        let tp = 2.0 * std::f64::consts::PI;
        let e = (self.lambda * xs).exp();
        let dudx = -self.lambda * e * (tp * ys).cos();
        let dvdx = self.lambda * self.lambda / tp * e * (tp * ys).sin();
        let mu = 1.0 / self.re;
        [mu * dudx - self.p(x), mu * dvdx]
    }
}

/// The Dirichlet facets of the verification problems (the outlet is natural).
pub const DIRICHLET: [capsule_case::mesh::FacetMarker; 3] = [
    capsule_case::mesh::FacetMarker::Inlet,
    capsule_case::mesh::FacetMarker::Wall,
    capsule_case::mesh::FacetMarker::Symmetry,
];

/// xorshift, for reproducible random data.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The exact fluxes through the vertical edges of a stream function `psi(x, y)`, indexed
/// `[i·rows + k]` (the edge of column `i` between vertex rows `k` and `k + 1`).
pub fn fluxes_of(mesh: &QuadMesh, psi: &dyn Fn(f64, f64) -> f64) -> Vec<f64> {
    let (nx, rows) = (mesh.nx, mesh.rows());
    let mut out = Vec::new();
    for i in 0..=nx {
        for k in 0..rows {
            let a = mesh.nodes[k * (nx + 1) + i];
            let b = mesh.nodes[(k + 1) * (nx + 1) + i];
            out.push(psi(b[0], b[1]) - psi(a[0], a[1]));
        }
    }
    out
}
