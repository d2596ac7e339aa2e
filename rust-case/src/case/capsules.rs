//! The capsules of a case: one `[capsule]` table or an array of `[[capsule]]` tables, each
//! validated on its own (`validate::capsule`, keys named `capsule.KEY` or `capsule[k].KEY`,
//! k from 1), then together: two capsules whose initial circles overlap or touch are refused
//! (each circle must also clear the wall, the inlet and the outlet, as for one capsule).
//!
//! A capsule on the axis (`centre_y = 0`) is a half ring in the half domain; off the axis, a
//! closed ring in the full one (`validate::capsule` refuses it in `"half"`); the check of two
//! circles holds for any centres.

use super::display::approx;
use super::file::CapsuleTables;
use super::validate::{capsule, Checked, Checker};
use super::{Capsule, Flow, Fluid};
use crate::channel::Channel;

/// The validated capsules of `tables` (none without a `capsule` key).
pub(super) fn capsules(
    c: &Checker,
    tables: Option<&CapsuleTables>,
    channel: &Channel,
    fluid: &Fluid,
    flow: &Flow,
) -> Checked<Vec<Capsule>> {
    let (prefixes, files): (Vec<String>, Vec<_>) = match tables {
        None => return Ok(Vec::new()),
        Some(CapsuleTables::One(f)) => (vec!["capsule".to_string()], vec![f]),
        Some(CapsuleTables::Many(fs)) => {
            if fs.is_empty() {
                return Err(c.invalid(
                    "capsule",
                    "an empty array".into(),
                    "at least one [[capsule]] table (or none: a single-phase case)",
                ));
            }
            fs.iter().enumerate().map(|(k, f)| (prefix(k), f)).unzip()
        }
    };
    let mut out = Vec::with_capacity(files.len());
    for (p, f) in prefixes.iter().zip(files) {
        out.push(capsule(c, p, f, channel, fluid, flow)?);
    }
    for (j, b) in out.iter().enumerate() {
        for (i, a) in out[..j].iter().enumerate() {
            let gap = circle_gap(a, b);
            if gap <= 0.0 {
                return Err(c.invalid(
                    &format!("{}.centre_x", prefixes[j]),
                    format!("{}", b.centre_x),
                    format!(
                        "a capsule clear of the other capsules at t = 0: its circle (radius {} \
                         m) {} the circle of {} (centre_x = {} m, radius {} m); the distance \
                         between their centres must exceed the sum of the radii",
                        approx(b.radius),
                        if gap < 0.0 { "overlaps" } else { "touches" },
                        prefixes[i],
                        approx(a.centre_x),
                        approx(a.radius)
                    ),
                ));
            }
        }
    }
    Ok(out)
}

/// `capsule[k]` (k from 1) of the k-th `[[capsule]]` table (0-based `index`).
pub fn prefix(index: usize) -> String {
    format!("capsule[{}]", index + 1)
}

/// Distance between the initial circles of two capsules, `|c_a − c_b| − a_a − a_b` (m):
/// negative when they overlap, 0 when they touch.
pub fn circle_gap(a: &Capsule, b: &Capsule) -> f64 {
    let d = (a.centre_x - b.centre_x).hypot(a.centre_y - b.centre_y);
    d - a.radius - b.radius
}
