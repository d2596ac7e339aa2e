//! Which part of the channel is simulated (`channel.domain`, docs/CASE_FORMAT.md): the half
//! channel `0 ≤ y ≤ H(x)` with the symmetry plane `y = 0` (Eq. 14), or the full channel
//! `−H(x) ≤ y ≤ H(x)` with the wall on both sides.
//!
//! Both walls of the full channel are the mirror images `y = ±H(x)` of one profile, so the
//! full channel's flow is mirror-symmetric, `u(x, −y) = u(x, y)`, `v(x, −y) = −v(x, y)`,
//! whenever the scene in it is; the half domain then gives the same answer at about half the
//! cost. `"auto"` is resolved by the case (`Case::resolved_domain`); a mesh is always of a
//! resolved domain.

use serde::{Deserialize, Serialize};

/// `channel.domain`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Domain {
    /// The half channel when the scene is symmetric about `y = 0`, else the full one.
    #[default]
    Auto,
    /// `0 ≤ y ≤ H(x)`, symmetry plane at `y = 0`.
    Half,
    /// `−H(x) ≤ y ≤ H(x)`, the wall on both sides.
    Full,
}

impl Domain {
    /// The name as the case file spells it.
    pub fn name(self) -> &'static str {
        match self {
            Domain::Auto => "auto",
            Domain::Half => "half",
            Domain::Full => "full",
        }
    }

    /// The domain a mesh is built for: `Auto` taken as `Half` (what a channel meant before
    /// the key existed); a case resolves `Auto` itself before it meshes.
    pub fn meshed(self) -> Domain {
        match self {
            Domain::Auto | Domain::Half => Domain::Half,
            Domain::Full => Domain::Full,
        }
    }

    /// Rows of cells across the domain for `ny` cells between the axis and the wall:
    /// `ny` in the half channel, `2·ny` in the full one (its lower half the mirror image).
    pub fn rows(self, ny: usize) -> usize {
        match self.meshed() {
            Domain::Full => 2 * ny,
            _ => ny,
        }
    }
}
