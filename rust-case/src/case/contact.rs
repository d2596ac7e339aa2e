//! The contact model of a case (`[contact]`, docs/PHYSICS.md §10): the short-range repulsion
//! that keeps the membranes from crossing each other and the wall. The membrane crate
//! (`capsule_membrane::contact`) implements it; this module holds its validated keys and
//! their defaults, which are tied to the mesh: the range is the smallest fluid cell (the
//! immersed boundary does not resolve a gap thinner than a cell), the strength makes the force
//! at zero distance equal to the stiffest capsule's tangent line modulus `K_t` (N/m).

use super::display::{approx, show};
use super::error::CaseError;
use super::file::ContactFile;
use super::Capsule;
use serde::{Deserialize, Serialize};

/// The repulsion model (`contact.model`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactModel {
    /// The harmonic soft-sphere potential `φ(r) = (k/2)(d − r)²` for `r < d`, 0 beyond
    /// (Durian's bubble model; the DEM's linear spring): between nodes of different membranes
    /// and between a node and the wall (docs/PHYSICS.md §10).
    Harmonic,
    /// No repulsion: only the crossing check stops a run whose membranes cross.
    None,
}

impl ContactModel {
    /// The name as the case file spells it.
    pub fn name(self) -> &'static str {
        match self {
            ContactModel::Harmonic => "harmonic",
            ContactModel::None => "none",
        }
    }
}

/// The validated `[contact]` table (present in every case with a capsule, defaults filled in).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Contact {
    pub model: ContactModel,
    /// `d` (m): the repulsion vanishes at and beyond this distance.
    pub range: f64,
    /// `k` (N/m²): the force of a pair at distance `r < d` is `k(d − r)` (N/m).
    pub strength: f64,
}

/// `[contact]` with its defaults: `range` the smallest cell size `dx_min`, `strength`
/// `K_t/range` with `K_t` the largest tangent line modulus of the capsules.
pub(super) fn contact(
    invalid: &dyn Fn(&str, String, String) -> CaseError,
    f: Option<&ContactFile>,
    capsules: &[Capsule],
    dx_min: f64,
) -> Result<Option<Contact>, CaseError> {
    if capsules.is_empty() {
        if f.is_some() {
            return Err(invalid(
                "contact",
                "a [contact] table".into(),
                "no [contact] table in a case without a capsule (it sets the repulsion between \
                 membranes and the wall)"
                    .into(),
            ));
        }
        return Ok(None);
    }
    let f = f.cloned().unwrap_or_default();
    let range = f.range.unwrap_or(dx_min);
    let note = |given: bool, what: &str| {
        if given {
            String::new()
        } else {
            format!(" (the default, {what})")
        }
    };
    if !(range.is_finite() && range > 0.0) {
        return Err(invalid(
            "contact.range",
            format!(
                "{}{}",
                show(range),
                note(f.range.is_some(), "the smallest cell")
            ),
            "a repulsion range d in m > 0".into(),
        ));
    }
    let stiffest = capsules
        .iter()
        .map(Capsule::tangent_line_stiffness)
        .fold(0.0, f64::max);
    let strength = f.strength.unwrap_or(stiffest / range);
    if !(strength.is_finite() && strength > 0.0) {
        return Err(invalid(
            "contact.strength",
            format!(
                "{}{}",
                show(strength),
                note(f.strength.is_some(), "K_t/range")
            ),
            format!(
                "a repulsion strength k in N/m² > 0 (the force of a pair at distance r < d is \
                 k(d − r) N/m; the default K_t/d = {} N/m²)",
                approx(stiffest / range)
            ),
        ));
    }
    Ok(Some(Contact {
        model: f.model.unwrap_or(ContactModel::Harmonic),
        range,
        strength,
    }))
}
