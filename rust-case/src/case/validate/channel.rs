//! `[channel]`: the wall of the channel (docs/CASE_FORMAT.md `[channel]`).
//!
//! - `profile = "cosine"` (the default): Eq. 1 with `hs`, `h0`, `length` (all three
//!   required), repeated `throats` times over `length` (default 1);
//! - `profile = "file"` or just `profile_file = "wall.csv"`: the wall from a table of
//!   `x, H` (m), the path relative to the case file; `hs` and `h0` are then the table's
//!   `H(0)` and `min H` and must not be given, `length` defaults to the last `x`;
//! - `domain = "auto" | "half" | "full"` (default `"auto"`, resolved by
//!   `Case::resolved_domain`): the full channel's capsules are closed rings, the half
//!   channel's half rings on the axis (a capsule off the axis in `"half"` is refused by
//!   `validate::capsule`, key `capsule.centre_y`).

use super::{approx, show, CaseError, CaseErrorKind, Checked, Checker};
use crate::case::file::{ChannelFile, WallProfile};
use crate::case::wall_file;
use crate::channel::{Channel, Domain, WallTable};
use std::path::Path;

/// More periods than this is not a channel this code can mesh.
pub const MAX_THROATS: i64 = 1000;

pub(super) fn channel(c: &Checker, ch: &ChannelFile) -> Checked<Channel> {
    let from_file = match (ch.profile, &ch.profile_file) {
        (None | Some(WallProfile::Cosine), None) => false,
        (None | Some(WallProfile::File), Some(_)) => true,
        (Some(WallProfile::File), None) => {
            return Err(c.invalid(
                "channel.profile",
                "\"file\"".into(),
                "`channel.profile_file` with it (a CSV of x, H in m)",
            ))
        }
        (Some(WallProfile::Cosine), Some(file)) => {
            return Err(c.invalid(
                "channel.profile_file",
                format!("{:?}", file.display().to_string()),
                "no wall file with `channel.profile = \"cosine\"` (remove one of the two)",
            ))
        }
    };
    let channel = if from_file {
        file_channel(c, ch)
    } else {
        cosine_channel(c, ch)
    }?;
    Ok(channel.with_domain(ch.domain.unwrap_or(Domain::Auto)))
}

fn cosine_channel(c: &Checker, ch: &ChannelFile) -> Checked<Channel> {
    let required = |key: &str, v: Option<f64>| {
        v.ok_or_else(|| {
            missing(
                c.path,
                key,
                "the cosine wall (Eq. 1) needs hs, h0 and length",
            )
        })
    };
    let hs = required("hs", ch.hs)?;
    let h0 = required("h0", ch.h0)?;
    let length = required("length", ch.length)?;
    let hs = c.positive("channel.hs", hs, "a half height Hs in m")?;
    let length = c.positive("channel.length", length, "a channel length L in m")?;
    let beta = h0 / hs;
    if !(beta.is_finite() && beta > 0.0 && beta <= 1.0) {
        return Err(c.invalid(
            "channel.h0",
            show(h0),
            format!(
                "a throat half height H0 in m with β = H0/Hs in (0, 1] \
                 (here β = {}; Hs = {} m)",
                approx(beta),
                show(hs)
            ),
        ));
    }
    let throats = match ch.throats {
        None => 1,
        Some(n) if (1..=MAX_THROATS).contains(&n) => n as usize,
        Some(n) => {
            return Err(c.invalid(
                "channel.throats",
                n.to_string(),
                format!("the number of cosine periods over L: an integer in 1..={MAX_THROATS}"),
            ))
        }
    };
    Ok(Channel::cosine(hs, h0, length, throats))
}

fn file_channel(c: &Checker, ch: &ChannelFile) -> Checked<Channel> {
    for (key, given) in [
        ("channel.hs", ch.hs),
        ("channel.h0", ch.h0),
        ("channel.throats", ch.throats.map(|n| n as f64)),
    ] {
        if let Some(v) = given {
            return Err(c.invalid(
                key,
                show(v),
                "no value with a wall file: Hs is the file's H(0), H0 its smallest H, and \
                 its throats are its own (remove the key)",
            ));
        }
    }
    let given = ch.profile_file.as_ref().expect("a file profile has a file");
    let path = match c.path.parent() {
        Some(dir) if given.is_relative() => dir.join(given),
        _ => given.clone(),
    };
    let value = format!("{:?}", given.display().to_string());
    let bad = |what: String| {
        c.invalid(
            "channel.profile_file",
            value.clone(),
            format!("a CSV of the wall (x, H in m) — {}: {what}", path.display()),
        )
    };
    let rows = wall_file::read(&path).map_err(bad)?;
    let table = WallTable::new(path.clone(), rows.x, rows.h).map_err(|e| {
        bad(match e.row {
            Some(r) => format!("line {}: {}", rows.lines[r], e.message),
            None => e.message,
        })
    })?;
    let last = table.x[table.x.len() - 1];
    let length = match ch.length {
        None => last,
        Some(l) => c.positive("channel.length", l, "a channel length L in m")?,
    };
    Channel::table(table, length).map_err(|e| bad(e.message))
}

fn missing(path: &Path, field: &str, why: &str) -> CaseError {
    CaseError {
        path: path.to_path_buf(),
        position: None,
        kind: CaseErrorKind::Toml {
            key: Some(format!("channel.{field}")),
            message: format!("missing field `{field}`: {why}"),
        },
    }
}
