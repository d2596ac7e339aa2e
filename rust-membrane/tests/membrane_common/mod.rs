//! Shared fixtures of the membrane tests: the paper's capsule (docs/PHYSICS.md §2, CASE_FORMAT
//! defaults), a deterministic random generator, and perturbed shapes.

#![allow(dead_code)]

use capsule_case::case::Capsule;
use capsule_membrane::{FullRing, Membrane, MembraneParams};
use nalgebra::{DMatrix, Vector2};
use std::f64::consts::PI;

/// The paper's capsule at Re = 1, Ca_s = 0.06, ā = 1.63, α = 0.1, ν = 0.499, h = 10 µm,
/// 238 points, in the seed channel (Hs = 0.5 mm, H0 = 0.215 mm), water (μ = 1 mPa·s,
/// ρ = 1000 kg/m³). Derived exactly as `docs/CASE_FORMAT.md` says.
pub fn paper_capsule() -> Capsule {
    let (rho, mu, hs, h0) = (1000.0, 1.0e-3, 0.5e-3, 0.215e-3);
    let reynolds = 1.0;
    let mean_velocity = reynolds * mu / (rho * 2.0 * hs);
    let capillary_number = 0.06;
    let shear_modulus = mu * mean_velocity / capillary_number;
    let (nu, h, alpha) = (0.499, 1.0e-5, 0.1);
    let youngs_modulus = 2.0 * (1.0 + nu) * shear_modulus / h;
    let radius = 1.63 * h0;
    Capsule {
        radius_ratio: 1.63,
        radius,
        unstressed_radius: radius / (1.0 + alpha),
        capillary_number,
        shear_modulus,
        youngs_modulus,
        poisson_ratio: nu,
        thickness: h,
        pre_inflation: alpha,
        pre_stress: alpha * youngs_modulus / (1.0 - nu * nu),
        line_stiffness: youngs_modulus * h / (1.0 - nu * nu),
        points: 238,
        centre_x: 0.75e-3,
        centre_y: 0.0,
        area_correction: false,
        law: capsule_case::case::MembraneLaw::Hookean,
        skalak_c: 1.0,
        bending_modulus: 0.0,
    }
}

pub fn paper_params() -> MembraneParams {
    MembraneParams::from_capsule(&paper_capsule())
}

/// SplitMix64: a small deterministic generator, so that failures reproduce.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [−1, 1).
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// The paper's pre-inflated half circle with `points` nodes, every node moved by up to
/// `amplitude` × the segment length in x and y (the end nodes in x only, staying on the axis).
pub fn perturbed_half(points: usize, amplitude: f64, seed: u64) -> (Membrane, Vec<Vector2<f64>>) {
    let c = paper_capsule();
    let (m, mut x) = Membrane::pre_inflated_half_circle(
        c.centre_x,
        c.radius,
        c.pre_inflation,
        points,
        paper_params(),
    );
    let l = m.rest_lengths[0] * (1.0 + c.pre_inflation);
    let mut rng = Rng::new(seed);
    let last = points - 1;
    for (k, p) in x.iter_mut().enumerate() {
        p.x += amplitude * l * rng.symmetric();
        if k != 0 && k != last {
            p.y += amplitude * l * rng.symmetric();
        }
    }
    (m, x)
}

/// Largest |F_j| of a force set.
pub fn max_norm(f: &[Vector2<f64>]) -> f64 {
    f.iter().map(|v| v.norm()).fold(0.0, f64::max)
}

/// A closed ring around `centre` with random radii and angles jittered, random rest lengths
/// between 0.8 and 1.2 of the current ones (some segments stretched, some compressed).
pub fn random_ring(points: usize, seed: u64, p: MembraneParams) -> (FullRing, Vec<Vector2<f64>>) {
    let mut rng = Rng::new(seed);
    let a = paper_capsule().radius;
    let centre = Vector2::new(1.0e-3, 0.2e-3);
    let x: Vec<Vector2<f64>> = (0..points)
        .map(|k| {
            let theta = 2.0 * PI * (k as f64 + 0.3 * rng.symmetric()) / points as f64;
            let r = a * (1.0 + 0.2 * rng.symmetric());
            centre + Vector2::new(theta.cos(), theta.sin()) * r
        })
        .collect();
    let rest = (0..points)
        .map(|j| (x[(j + 1) % points] - x[j]).norm() * (1.0 + 0.2 * rng.symmetric()))
        .collect();
    (FullRing::new(rest, p).unwrap(), x)
}

/// The z-component of a × b.
pub fn cross(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Central differences of the energy, step `eps` × the shape's scale.
pub fn energy_gradient(
    energy: impl Fn(&[Vector2<f64>]) -> f64,
    x: &[Vector2<f64>],
    eps: f64,
) -> Vec<Vector2<f64>> {
    let mut y = x.to_vec();
    (0..x.len())
        .map(|k| {
            let mut g = Vector2::zeros();
            for c in 0..2 {
                let x0 = y[k][c];
                y[k][c] = x0 + eps;
                let wp = energy(&y);
                y[k][c] = x0 - eps;
                let wm = energy(&y);
                y[k][c] = x0;
                g[c] = (wp - wm) / (2.0 * eps);
            }
            g
        })
        .collect()
}

/// Central differences of the forces, column `2k + c`.
pub fn force_differences(
    forces: impl Fn(&[Vector2<f64>]) -> Vec<Vector2<f64>>,
    x: &[Vector2<f64>],
    eps: f64,
) -> DMatrix<f64> {
    let n = x.len();
    let mut jac = DMatrix::zeros(2 * n, 2 * n);
    let mut y = x.to_vec();
    for k in 0..n {
        for c in 0..2 {
            let x0 = y[k][c];
            y[k][c] = x0 + eps;
            let fp = forces(&y);
            y[k][c] = x0 - eps;
            let fm = forces(&y);
            y[k][c] = x0;
            for i in 0..n {
                for d in 0..2 {
                    jac[(2 * i + d, 2 * k + c)] = (fp[i][d] - fm[i][d]) / (2.0 * eps);
                }
            }
        }
    }
    jac
}
