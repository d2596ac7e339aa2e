//! The membrane laws: the tension `T(λ)` of a segment as a function of its stretch
//! `λ = ℓ/ℓ0`, behind one trait ([`TensionLaw`]), from an energy density `W(λ)` with
//! `T = dW/dλ`.
//!
//! All three are **line versions** of 2-D membrane laws: the capsule of the 2-D channel is a
//! cylinder, infinitely long in the depth direction `z`, whose membrane is stretched along the
//! ring (`λ1 = λ`) and not along `z` (`λ2 = 1`, plane strain). Of the 2-D tension `T1` this
//! leaves a function of `λ` alone; `T2` (along `z`) does not act in the plane. The Hookean law
//! of the paper is the 2-D Hooke law under the same assumption (`T = E/(1−ν²)·ε`: the
//! plane-strain modulus), so the three laws are compared at the same `G_s` and the same
//! geometry. `T` is a stress (Pa) as in the paper; `T·h` the line tension (N/m); `W` is an
//! energy per unit reference length, unit depth and unit thickness (Pa), so that a segment
//! holds `h ℓ0 W(λ)`. `G = G_s/h` is the shear modulus as a stress.
//!
//! | law | `W(λ)` | `T(λ) = W′` | `dT/dλ` | `dT/dλ` at `λ = 1` |
//! |---|---|---|---|---|
//! | Hookean (Eqs. 8–10) | `½ S (λ−1)²`, `S = E/(1−ν²)` | `S (λ−1)` | `S` | `S` |
//! | neo-Hookean | `(G/2)(λ − 1/λ)²` | `G (λ − λ⁻³)` | `G (1 + 3λ⁻⁴)` | `4G` |
//! | Skalak | `(G/4)(1+C)(λ²−1)²` | `G (1+C) λ (λ²−1)` | `G (1+C)(3λ² − 1)` | `2G(1+C)` |
//!
//! The neo-Hookean line law is the 2-D `W = (G_s/2)(λ1² + λ2² + λ1⁻²λ2⁻² − 3)`,
//! `T1 = G_s/(λ1λ2)·(λ1² − (λ1λ2)⁻²)` at `λ2 = 1`; the Skalak one is Skalak et al. (1973)'s
//! `W = (G_s/4)(I1² + 2I1 − 2I2 + C I2²)`, `I1 = λ1² + λ2² − 2`, `I2 = λ1²λ2² − 1`,
//! `T1 = G_s λ1/λ2 (λ1² − 1 + C λ2²(λ1²λ2² − 1))` at `λ2 = 1` (Barthès-Biesel, Diaz & Dhenin
//! 2002 use the same names). Skalak needs `C > −1/2` (a positive area-dilation modulus
//! `K_s = G_s(1+2C)`).
//!
//! **Small-strain limit.** At `λ = 1 + ε`, `T = (K_s + G_s)/h · ε + O(ε²)` for every law,
//! with the 2-D area-dilation modulus `K_s` of the law (`E h/(2(1−ν))` for Hooke, `3G_s` for
//! neo-Hooke, `G_s(1+2C)` for Skalak): the Hookean plane-strain modulus
//! `E h/(1−ν²) = 2G_s/(1−ν)` at the law's own surface Poisson ratio `ν_s = (K_s − G_s)/(K_s + G_s)`
//! (`1/2` for neo-Hooke, `C/(1+C)` for Skalak, 1/2 at the default `C = 1`). With the case's
//! `G_s` (from `Ca_s`) and `ν = 0.499` the three agree to 0.2 % at small strain.
//!
//! **Pre-stress.** The paper's pre-inflation is geometric: the initial circle of radius `a`
//! is the unstressed one of radius `a0 = a/(1+α)` stretched, `ℓ0 = ℓ(t=0)/(1+α)`. Every law
//! keeps that, so the initial stretch is `1+α` and the pre-stress is the law's
//! `T0 = T(1+α)` (for Hooke `α E/(1−ν²)`, Eq. 10; for neo-Hooke `G((1+α) − (1+α)⁻³)`; for
//! Skalak `G(1+C)(1+α)((1+α)² − 1)`).

/// A tension law of a segment: `T(λ) = W′(λ)` (Pa) of the stretch `λ = ℓ/ℓ0`.
pub trait TensionLaw {
    /// `T(λ)`, Pa.
    fn tension(&self, stretch: f64) -> f64;
    /// `dT/dλ`, Pa: the axial stiffness (the force Jacobian and the stability estimate).
    fn tension_slope(&self, stretch: f64) -> f64;
    /// `W(λ) = ∫_1^λ T`, Pa per unit reference length (and unit depth, unit thickness).
    fn energy_density(&self, stretch: f64) -> f64;
    /// `dT/dλ` at `λ = 1`, Pa: `(K_s + G_s)/h`, the Hookean plane-strain modulus of the law.
    fn small_strain_modulus(&self) -> f64 {
        self.tension_slope(1.0)
    }
}

/// Hooke, Eqs. 8–10: `T = S(λ − 1)`, `S = E/(1−ν²)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hookean {
    /// `S = E/(1−ν²)`, Pa.
    pub modulus: f64,
}

/// Line neo-Hooke: `T = G(λ − λ⁻³)`, `G = G_s/h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NeoHookean {
    /// `G = G_s/h`, Pa.
    pub shear_modulus: f64,
}

/// Line Skalak: `T = G(1+C) λ(λ² − 1)`, `G = G_s/h`, `C > −1/2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Skalak {
    /// `G = G_s/h`, Pa.
    pub shear_modulus: f64,
    /// Skalak's `C` (area-dilation modulus `G_s(1+2C)`).
    pub c: f64,
}

impl TensionLaw for Hookean {
    fn tension(&self, stretch: f64) -> f64 {
        // The expression of the paper's kernel, so that the Hookean path is bit-identical.
        self.modulus * (stretch - 1.0)
    }
    fn tension_slope(&self, _stretch: f64) -> f64 {
        self.modulus
    }
    fn energy_density(&self, stretch: f64) -> f64 {
        let e = stretch - 1.0;
        0.5 * self.modulus * e * e
    }
}

impl TensionLaw for NeoHookean {
    fn tension(&self, stretch: f64) -> f64 {
        self.shear_modulus * (stretch - stretch.powi(-3))
    }
    fn tension_slope(&self, stretch: f64) -> f64 {
        self.shear_modulus * (1.0 + 3.0 * stretch.powi(-4))
    }
    fn energy_density(&self, stretch: f64) -> f64 {
        // (λ − 1/λ)² = (λ − 1)²(λ + 1)²/λ²: no cancellation near λ = 1.
        let q = (stretch - 1.0) * (stretch + 1.0) / stretch;
        0.5 * self.shear_modulus * q * q
    }
}

impl TensionLaw for Skalak {
    fn tension(&self, stretch: f64) -> f64 {
        self.shear_modulus * (1.0 + self.c) * stretch * (stretch - 1.0) * (stretch + 1.0)
    }
    fn tension_slope(&self, stretch: f64) -> f64 {
        self.shear_modulus * (1.0 + self.c) * (3.0 * stretch * stretch - 1.0)
    }
    fn energy_density(&self, stretch: f64) -> f64 {
        let q = (stretch - 1.0) * (stretch + 1.0);
        0.25 * self.shear_modulus * (1.0 + self.c) * q * q
    }
}

/// The law of a membrane (what `capsule.law` chooses), with its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    Hookean(Hookean),
    NeoHookean(NeoHookean),
    Skalak(Skalak),
}

impl Law {
    /// The name as the case file spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Law::Hookean(_) => "hookean",
            Law::NeoHookean(_) => "neo-hookean",
            Law::Skalak(_) => "skalak",
        }
    }

    /// The law of a validated capsule: `S = E/(1−ν²)` for Hooke, `G = G_s/h` (and `C`) for
    /// the others.
    pub fn from_capsule(c: &capsule_case::case::Capsule) -> Law {
        use capsule_case::case::MembraneLaw;
        let g = c.shear_modulus / c.thickness;
        match c.law {
            MembraneLaw::Hookean => Law::Hookean(Hookean {
                modulus: c.youngs_modulus / (1.0 - c.poisson_ratio * c.poisson_ratio),
            }),
            MembraneLaw::NeoHookean => Law::NeoHookean(NeoHookean { shear_modulus: g }),
            MembraneLaw::Skalak => Law::Skalak(Skalak {
                shear_modulus: g,
                c: c.skalak_c,
            }),
        }
    }
}

impl TensionLaw for Law {
    fn tension(&self, stretch: f64) -> f64 {
        match self {
            Law::Hookean(l) => l.tension(stretch),
            Law::NeoHookean(l) => l.tension(stretch),
            Law::Skalak(l) => l.tension(stretch),
        }
    }
    fn tension_slope(&self, stretch: f64) -> f64 {
        match self {
            Law::Hookean(l) => l.tension_slope(stretch),
            Law::NeoHookean(l) => l.tension_slope(stretch),
            Law::Skalak(l) => l.tension_slope(stretch),
        }
    }
    fn energy_density(&self, stretch: f64) -> f64 {
        match self {
            Law::Hookean(l) => l.energy_density(stretch),
            Law::NeoHookean(l) => l.energy_density(stretch),
            Law::Skalak(l) => l.energy_density(stretch),
        }
    }
}
