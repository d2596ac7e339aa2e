//! Shared helpers of the integration tests: channels, meshes and settings built directly
//! (not through the case parser).
#![allow(dead_code)]

use capsule_case::case::{Inertia, MeshSpec, TimeScheme, ViscousForm};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::{FluidSettings, NewtonSettings, PressureSpace};

/// The seed channel (Hs = 0.5 mm, H0 = 0.215 mm, L = 4.5 mm).
pub fn seed_channel() -> Channel {
    Channel {
        hs: 0.5e-3,
        h0: 0.215e-3,
        length: 4.5e-3,
    }
}

pub fn straight_channel(hs: f64, length: f64) -> Channel {
    Channel { hs, h0: hs, length }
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
    }
}

/// log2 rates of successive errors on meshes refined by 2.
pub fn rates(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}
