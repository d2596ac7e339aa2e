//! The simulated domain of a case, `channel.domain` resolved (docs/CASE_FORMAT.md
//! `[channel]`).
//!
//! `"half"` and `"full"` are used as written. `"auto"` picks the half channel
//! `0 ≤ y ≤ H(x)` (symmetry plane `y = 0`, Eq. 14) only when the scene is symmetric about the
//! axis — the wall is (one profile `H(x)` gives both walls `y = ±H(x)`: always, today) and
//! every capsule's centre is on the axis (`centre_y = 0`) — and the full channel
//! `−H(x) ≤ y ≤ H(x)` otherwise, where each capsule is a closed ring
//! (`capsule_membrane::FullRing`). The half domain gives the same ΔP(t) and positions as the
//! full one on a symmetric scene (rust-app/tests/full_ring.rs, to 1e-8) for about half the
//! cost (docs/SCENES.md "An off-axis capsule").

use super::Case;
use crate::channel::Domain;

impl Case {
    /// The domain the solvers use (`Half` or `Full`), and why.
    pub fn resolved_domain(&self) -> (Domain, String) {
        let set = self.channel.domain;
        if set != Domain::Auto {
            return (set, "as set in the case file".to_string());
        }
        let name = |k: usize| match self.capsules.len() {
            1 => "the capsule".to_string(),
            _ => super::capsules::prefix(k),
        };
        if let Some((k, c)) = self
            .capsules
            .iter()
            .enumerate()
            .find(|(_, c)| c.centre_y != 0.0)
        {
            return (
                Domain::Full,
                format!(
                    "auto: {} is off the axis (centre_y = {} m): the scene is not \
                     mirror-symmetric about y = 0, so the full channel −H(x) ≤ y ≤ H(x) with \
                     closed membrane rings",
                    name(k),
                    super::display::show(c.centre_y)
                ),
            );
        }
        let capsules = match self.capsules.len() {
            0 => "there is no capsule".to_string(),
            1 => "the capsule's centre is on the axis y = 0".to_string(),
            n => format!("the centres of all {n} capsules are on the axis y = 0"),
        };
        (
            Domain::Half,
            format!(
                "auto: the wall is symmetric about the axis (y = ±H(x)) and {capsules}: the \
                 flow is mirror-symmetric, so the half channel 0 ≤ y ≤ H(x) with the symmetry \
                 plane gives the full channel's answer at about half the cost"
            ),
        )
    }
}
