//! The `$CapsuleChannel` section of a mesh file: the channel and the mesh size, so that the
//! file can be read back into the [`QuadMesh`](crate::mesh::QuadMesh) it was written from.
//!
//! ```text
//! $CapsuleChannel
//! hs h0 length nx ny                  the cosine of Eq. 1, one throat
//! hs h0 length nx ny cosine N         the cosine repeated N times over the length
//! hs h0 length nx ny table M          a wall table: then M lines `x H` and the table's file
//! domain half|full                    the simulated domain (`ny` counts the cells between
//!                                     the axis and the wall in both)
//! $EndCapsuleChannel
//! ```
//!
//! A file without the `domain` line (written before the full channel existed) is of the half
//! channel.
//!
//! Numbers in Rust's shortest round-trip form, so a table read back is the table written.
//! gmsh and meshio skip the section.

use super::{MeshError, Parser};
use crate::case::MeshSpec;
use crate::channel::{Channel, Domain, Profile, WallTable};
use crate::mesh::msh::MAX_TABLE_ROWS;
use std::fmt::Write as _;

/// The section's text (with its header and end lines).
pub(super) fn write(s: &mut String, c: &Channel, nx: usize, ny: usize) {
    s.push_str("$CapsuleChannel\n");
    let _ = write!(s, "{:e} {:e} {:e} {nx} {ny}", c.hs, c.h0, c.length);
    match &c.profile {
        Profile::Cosine { throats: 1 } => s.push('\n'),
        Profile::Cosine { throats } => {
            let _ = writeln!(s, " cosine {throats}");
        }
        Profile::Table(t) => {
            let _ = writeln!(s, " table {}", t.x.len());
            for (x, h) in t.x.iter().zip(&t.h) {
                let _ = writeln!(s, "{x:e} {h:e}");
            }
            let _ = writeln!(s, "{}", t.file.display());
        }
    }
    let _ = writeln!(s, "domain {}", c.domain.meshed().name());
    s.push_str("$EndCapsuleChannel\n");
}

impl Parser<'_> {
    /// The section after its `$CapsuleChannel` line, up to (not including) its end line.
    pub(super) fn channel_section(&mut self) -> Result<(Channel, MeshSpec), MeshError> {
        let (channel, spec) = self.channel_line()?;
        Ok((channel.with_domain(self.domain_line()?), spec))
    }

    /// The optional `domain half|full` line (absent: half).
    fn domain_line(&mut self) -> Result<Domain, MeshError> {
        let Some(&(n, line)) = self.lines.get(self.pos) else {
            return Ok(Domain::Half);
        };
        let Some(rest) = line.strip_prefix("domain") else {
            return Ok(Domain::Half);
        };
        self.pos += 1;
        match rest.trim() {
            "half" => Ok(Domain::Half),
            "full" => Ok(Domain::Full),
            _ => Err(self.error(
                Some(n),
                format!("expected `domain half` or `domain full`, found `{line}`"),
            )),
        }
    }

    fn channel_line(&mut self) -> Result<(Channel, MeshSpec), MeshError> {
        let line = self.next("`hs h0 length nx ny [cosine N | table M]`")?;
        let f: Vec<&str> = line.1.split_whitespace().collect();
        let bad = |p: &Self, why: &str| {
            p.error(
                Some(line.0),
                format!(
                    "expected `hs h0 length nx ny [cosine N | table M]`{why}, found `{}`",
                    line.1
                ),
            )
        };
        if f.len() != 5 && f.len() != 7 {
            return Err(bad(self, ""));
        }
        let parsed = (|| {
            Some((
                f[0].parse::<f64>().ok()?,
                f[1].parse::<f64>().ok()?,
                f[2].parse::<f64>().ok()?,
                f[3].parse::<usize>().ok()?,
                f[4].parse::<usize>().ok()?,
            ))
        })();
        let Some((hs, h0, length, nx, ny)) = parsed else {
            return Err(bad(self, ""));
        };
        let valid = hs > 0.0 && h0 > 0.0 && h0 <= hs && length > 0.0;
        if !valid || nx == 0 || ny == 0 || !(hs.is_finite() && length.is_finite()) {
            return Err(self.error(
                Some(line.0),
                format!(
                    "not a channel: `{}` (expected 0 < h0 ≤ hs, length > 0, nx, ny ≥ 1)",
                    line.1
                ),
            ));
        }
        let spec = MeshSpec { nx, ny };
        if f.len() == 5 {
            return Ok((Channel::cosine(hs, h0, length, 1), spec));
        }
        let Ok(n) = f[6].parse::<usize>() else {
            return Err(bad(self, " (N, M a count)"));
        };
        match f[5] {
            "cosine" if n >= 1 => Ok((Channel::cosine(hs, h0, length, n), spec)),
            "table" if (2..=MAX_TABLE_ROWS).contains(&n) => {
                let (mut x, mut h) = (Vec::with_capacity(n), Vec::with_capacity(n));
                for _ in 0..n {
                    let row = self.next("a wall row `x H`")?;
                    let v: Vec<f64> = self.numbers(row, 2, "a wall row `x H`")?;
                    x.push(v[0]);
                    h.push(v[1]);
                }
                let file = self.next("the wall table's file")?.1.into();
                let table = WallTable::new(file, x, h)
                    .map_err(|e| self.error(Some(line.0), format!("the wall table: {e}")))?;
                let channel = Channel::table(table, length)
                    .map_err(|e| self.error(Some(line.0), format!("the wall table: {e}")))?;
                let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
                if !(close(channel.hs, hs) && close(channel.h0, h0)) {
                    return Err(self.error(
                        Some(line.0),
                        format!(
                            "the wall table gives hs = {:e}, h0 = {:e}, not those of the line",
                            channel.hs, channel.h0
                        ),
                    ));
                }
                Ok((channel, spec))
            }
            _ => Err(bad(
                self,
                &format!(" (cosine N ≥ 1, table 2 ≤ M ≤ {MAX_TABLE_ROWS})"),
            )),
        }
    }
}
