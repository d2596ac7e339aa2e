//! The constricted channel: its wall `y = H(x)` and the lubrication estimate of the
//! single-phase inlet pressure used as a sanity check.
//!
//! The simulated domain is the upper half `0 ≤ y ≤ H(x)`, `0 ≤ x ≤ L`, with `y = 0` the
//! symmetry plane, or the full channel `−H(x) ≤ y ≤ H(x)` ([`Domain`], `channel.domain`).
//! The wall is one of ([`Profile`]):
//! - the paper's cosine (Eq. 1), `H(x) = Hs/2 [(1+β) + (1−β) cos(2πx/ℓ)]`, `β = H0/Hs`,
//!   repeated `throats` times over the channel (period `ℓ = L/throats`; one throat, `ℓ = L`,
//!   is Eq. 1 itself): a periodic series of pore throats;
//! - a table of `(x, H)` (a measured pore profile, `channel.profile_file`), interpolated by
//!   the monotone piecewise-cubic Hermite interpolant of Fritsch & Carlson
//!   ([`WallTable`]): C¹, through every row, and without overshoot between rows, so `H`
//!   stays between its neighbouring data and a throat of the data is a throat of the wall.
//!
//! `hs` is the inlet half height `H(0)` (the inflow of Eq. 12 is the Poiseuille profile of
//! that height) and `h0` the narrowest half height, for every profile.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

mod domain;
mod wall_table;

pub use domain::Domain;
pub use wall_table::{WallTable, WallTableError};

/// Geometry of the half channel (lengths in metres).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Channel {
    /// Half height at the inlet, `Hs = H(0)` (m); for the cosine also at the outlet.
    pub hs: f64,
    /// Narrowest half height, `H0 = min H` (m): the throat of Eq. 1.
    pub h0: f64,
    /// Channel length `L` (m).
    pub length: f64,
    /// The shape of the wall.
    pub profile: Profile,
    /// The simulated part: the half channel (the constructors' choice) or the full one.
    #[serde(default)]
    pub domain: Domain,
}

/// The shape of the wall `H(x)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Profile {
    /// Eq. 1 repeated `throats` times over `L`.
    Cosine { throats: usize },
    /// A table of the wall, interpolated monotonically (C¹).
    Table(WallTable),
}

impl Channel {
    /// The cosine wall of Eq. 1 with `throats` periods over `length` (`throats = 1`: Eq. 1).
    pub const fn cosine(hs: f64, h0: f64, length: f64, throats: usize) -> Self {
        Channel {
            hs,
            h0,
            length,
            profile: Profile::Cosine { throats },
            domain: Domain::Half,
        }
    }

    /// A wall given as a table over `[0, length]` (the table must cover it); `hs` and `h0`
    /// follow from the interpolant.
    pub fn table(table: WallTable, length: f64) -> Result<Self, WallTableError> {
        table.covers(length)?;
        let hs = table.height(0.0);
        let h0 = table.min_height(length);
        Ok(Channel {
            hs,
            h0,
            length,
            profile: Profile::Table(table),
            domain: Domain::Half,
        })
    }

    /// The same wall with `domain`.
    pub fn with_domain(mut self, domain: Domain) -> Self {
        self.domain = domain;
        self
    }

    /// Constriction ratio `β = H0/Hs`.
    pub fn beta(&self) -> f64 {
        self.h0 / self.hs
    }

    /// The length of one period of the cosine, `ℓ = L/throats` (the whole length for a
    /// table).
    pub fn period(&self) -> f64 {
        match &self.profile {
            Profile::Cosine { throats } => self.length / *throats as f64,
            Profile::Table(_) => self.length,
        }
    }

    /// Wall height `H(x)` (m).
    pub fn height(&self, x: f64) -> f64 {
        match &self.profile {
            Profile::Cosine { .. } => {
                let b = self.beta();
                0.5 * self.hs * ((1.0 + b) + (1.0 - b) * (2.0 * PI * x / self.period()).cos())
            }
            Profile::Table(t) => t.height(x),
        }
    }

    /// Slope `dH/dx` of the wall.
    pub fn slope(&self, x: f64) -> f64 {
        match &self.profile {
            Profile::Cosine { .. } => {
                let k = 2.0 * PI / self.period();
                -0.5 * self.hs * (1.0 - self.beta()) * k * (k * x).sin()
            }
            Profile::Table(t) => t.slope(x),
        }
    }

    /// The largest half height over `[0, L]` (m).
    pub fn max_height(&self) -> f64 {
        match &self.profile {
            Profile::Cosine { .. } => self.hs,
            Profile::Table(t) => t.max_height(self.length),
        }
    }

    /// Where the throats are: the local minima of `H` inside `(0, L)`, in increasing `x`
    /// (the cosine's at `(k + ½)ℓ`, none when it is straight, `H0 = Hs`; a table's at the
    /// rows that are lower than the row before and not higher than the row after).
    pub fn throats(&self) -> Vec<f64> {
        match &self.profile {
            Profile::Cosine { .. } if self.h0 >= self.hs => Vec::new(),
            Profile::Cosine { throats } => (0..*throats)
                .map(|k| (k as f64 + 0.5) * self.period())
                .collect(),
            Profile::Table(t) => t.local_minima(self.length),
        }
    }

    /// Position of the first throat (`L/2` for Eq. 1).
    pub fn throat_x(&self) -> f64 {
        self.throats().first().copied().unwrap_or(0.5 * self.length)
    }

    /// `∫0^L dx/H³` (1/m²): for the cosine in closed form, `L(2A²+B²)/(2(A²−B²)^{5/2})`
    /// with `A = Hs(1+β)/2`, `B = Hs(1−β)/2` (any whole number of periods has the mean of
    /// one); for a table by Gauss–Legendre quadrature between its rows.
    pub fn inverse_cube_integral(&self) -> f64 {
        match &self.profile {
            Profile::Cosine { .. } => {
                let b = self.beta();
                let a = 0.5 * self.hs * (1.0 + b);
                let bb = 0.5 * self.hs * (1.0 - b);
                self.length * (2.0 * a * a + bb * bb) / (2.0 * (a * a - bb * bb).powf(2.5))
            }
            Profile::Table(t) => t.integrate(self.length, |h| h.powi(-3)),
        }
    }

    /// Lubrication estimate of the single-phase pressure drop over the channel:
    /// `ΔP = 3 μ q ∫0^L dx/H³` with `q = Hs·V̄` the half-channel flow rate.
    pub fn lubrication_pressure_drop(&self, viscosity: f64, mean_velocity: f64) -> f64 {
        3.0 * viscosity * self.hs * mean_velocity * self.inverse_cube_integral()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed() -> Channel {
        Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1)
    }

    #[test]
    fn wall_is_hs_at_the_ends_and_h0_at_the_throat() {
        let c = seed();
        assert!((c.height(0.0) - c.hs).abs() < 1e-18);
        assert!((c.height(c.length) - c.hs).abs() < 1e-15);
        assert!((c.height(c.throat_x()) - c.h0).abs() < 1e-18);
        assert_eq!(c.throats(), vec![0.5 * c.length]);
    }

    #[test]
    fn slope_matches_finite_differences() {
        for c in [seed(), Channel::cosine(0.5e-3, 0.215e-3, 9e-3, 3)] {
            for &x in &[0.3e-3, 1.1e-3, 3.7e-3, 8.2e-3] {
                let e = 1e-9;
                let fd = (c.height(x + e) - c.height(x - e)) / (2.0 * e);
                assert!((fd - c.slope(x)).abs() < 1e-6 * c.slope(x).abs().max(1e-3));
            }
        }
    }

    #[test]
    fn n_throats_repeat_one_throat_with_period_l_over_n() {
        let one = seed();
        let three = Channel::cosine(0.5e-3, 0.215e-3, 3.0 * 4.5e-3, 3);
        assert!((three.period() - one.length).abs() < 1e-18);
        let t = three.throats();
        assert_eq!(t.len(), 3);
        for (k, x) in t.iter().enumerate() {
            assert!((x - (k as f64 + 0.5) * one.length).abs() < 1e-15);
            assert!((three.height(*x) - three.h0).abs() < 1e-18);
        }
        for &x in &[0.1e-3, 1.7e-3, 4.0e-3] {
            for k in 0..3 {
                let xk = x + k as f64 * one.length;
                assert!((three.height(xk) - one.height(x)).abs() < 1e-15);
                assert!((three.slope(xk) - one.slope(x)).abs() < 1e-12);
            }
        }
        // Three times the length, three times the resistance.
        let r =
            three.lubrication_pressure_drop(1e-3, 1e-3) / one.lubrication_pressure_drop(1e-3, 1e-3);
        assert!((r - 3.0).abs() < 1e-12, "{r}");
    }

    #[test]
    fn lubrication_estimate_matches_design_value() {
        // docs/PHYSICS.md §5: at Re = 1 (V̄ = 1e-3 m/s, μ = 1e-3 Pa s) the closed form evaluates
        // to 0.2457728 Pa, which the midpoint quadrature below confirms to 1e-7.
        let dp = seed().lubrication_pressure_drop(1e-3, 1e-3);
        assert!((dp - 0.2457728).abs() < 1e-7, "{dp}");
    }

    #[test]
    fn lubrication_integral_matches_quadrature() {
        for c in [seed(), Channel::cosine(0.5e-3, 0.215e-3, 9e-3, 2)] {
            let n = 20000;
            let h = c.length / n as f64;
            let mut s = 0.0;
            for k in 0..n {
                let x = (k as f64 + 0.5) * h;
                s += h / c.height(x).powi(3);
            }
            let dp = 3.0 * 1e-3 * c.hs * 1e-3 * s;
            assert!((dp / c.lubrication_pressure_drop(1e-3, 1e-3) - 1.0).abs() < 1e-7);
        }
    }

    #[test]
    fn the_cosine_as_a_fine_table_gives_the_cosine() {
        let c = seed();
        let n = 4000;
        let x: Vec<f64> = (0..=n).map(|k| c.length * k as f64 / n as f64).collect();
        let h: Vec<f64> = x.iter().map(|&x| c.height(x)).collect();
        let t =
            Channel::table(WallTable::new("cosine.csv".into(), x, h).unwrap(), c.length).unwrap();
        assert!((t.hs - c.hs).abs() < 1e-18);
        assert!((t.h0 - c.h0).abs() < 1e-18, "{} {}", t.h0, c.h0);
        assert_eq!(t.throats().len(), 1);
        assert!((t.throat_x() - c.throat_x()).abs() < 1e-15);
        for &x in &[0.3e-3, 1.1e-3, 2.2e-3, 3.7e-3] {
            // PCHIP's error is O(Δx³) in H and O(Δx²) in the slope (Δx = L/4000; near the
            // throat 8e-7 against max |H'| = 0.2).
            assert!((t.height(x) - c.height(x)).abs() < 1e-12, "{x}");
            assert!((t.slope(x) - c.slope(x)).abs() < 2e-6, "{x}");
        }
        let r = t.lubrication_pressure_drop(1e-3, 1e-3) / c.lubrication_pressure_drop(1e-3, 1e-3);
        assert!((r - 1.0).abs() < 1e-9, "{r}");
    }

    #[test]
    fn the_cosine_channel_has_its_throat_at_half_length_and_the_straight_one_none() {
        let c = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
        let t = c.throats();
        assert_eq!(t.len(), 1);
        assert!((t[0] - 2.25e-3).abs() < 1e-15, "{t:?}");
        let straight = Channel::cosine(0.5e-3, 0.5e-3, 4.5e-3, 1);
        assert!(straight.throats().is_empty());
        let two = Channel::cosine(0.5e-3, 0.215e-3, 9e-3, 2);
        let t = two.throats();
        assert_eq!(t.len(), 2);
        assert!(
            (t[0] - 2.25e-3).abs() < 1e-15 && (t[1] - 6.75e-3).abs() < 1e-15,
            "{t:?}"
        );
    }
}
