//! The simulated domain of a case, `channel.domain` resolved (docs/CASE_FORMAT.md
//! `[channel]`).
//!
//! `"half"` and `"full"` are used as written. `"auto"` picks the half channel
//! `0 ≤ y ≤ H(x)` (symmetry plane `y = 0`, Eq. 14) only when the scene is symmetric about the
//! axis — the wall is (one profile `H(x)` gives both walls `y = ±H(x)`) and every capsule's
//! centre is on the axis (`centre_y = 0`; another `centre_y` is refused until the closed ring
//! of the full channel exists) — and the full channel otherwise. The half domain then gives the same ΔP(t) and
//! positions as the full one (tests/full_channel) for about half the cost (docs/BENCHMARKS.md).
//! Today every scene is symmetric, so `"auto"` is always half.

use super::Case;
use crate::channel::Domain;

impl Case {
    /// The domain the solvers use (`Half` or `Full`), and why.
    pub fn resolved_domain(&self) -> (Domain, String) {
        let set = self.channel.domain;
        if set != Domain::Auto {
            return (set, "as set in the case file".to_string());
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
