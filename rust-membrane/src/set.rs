//! Several membranes as one structure: the capsules of a case, each its own ring ([`Ring`]:
//! a half ring, [`crate::Membrane`], Eqs. 8–10, 15, 18, in the half channel; a closed ring,
//! [`crate::FullRing`], in the full channel), and the repulsion between them and the wall
//! ([`crate::contact`], docs/PHYSICS.md §10).
//!
//! The coupling works on one list of node positions: the rings' nodes one after the other, in
//! the order of the case's capsules; [`MembraneSet::ranges`] says which slice is which ring.
//! The forces are each ring's membrane forces plus the repulsion; the advection is each
//! ring's (a half ring's end nodes kept on the axis). With one capsule and no contact the
//! forces are the ring's own, bit for bit.
//!
//! **Which ring.** The case's resolved domain decides ([`capsule_case::case::Case::resolved_domain`]):
//! every capsule is a half ring in the half channel and a closed ring of `2(points − 1)` nodes
//! in the full one ([`crate::FullRing`], "Points"); a set never mixes the two.

use crate::contact::{Repulsion, Wall};
use crate::{FullRing, Membrane};
use crate::{MembraneParams, Ring, RingKind};
use capsule_case::channel::Channel;
use capsule_case::channel::Domain;
use nalgebra::Vector2;
use std::ops::Range;

/// The capsules' membranes and their contact.
#[derive(Clone, Debug)]
pub struct MembraneSet {
    /// Every ring of one kind ([`MembraneSet::kind`]).
    pub rings: Vec<Ring>,
    /// `None`: no repulsion (`contact.model = "none"`).
    pub repulsion: Option<Repulsion>,
    /// The wall the membranes are repelled from.
    pub wall: Option<Channel>,
}

impl MembraneSet {
    /// The kind of ring of a case's capsules: closed in the full channel, half otherwise.
    pub fn kind_of(case: &capsule_case::case::Case) -> RingKind {
        match case.resolved_domain().0 {
            Domain::Full => RingKind::Closed,
            _ => RingKind::Half,
        }
    }

    /// The membranes of a validated case at t = 0 (each capsule's pre-inflated half circle,
    /// or its closed circle in the full channel) and their positions, concatenated.
    pub fn from_case(case: &capsule_case::case::Case) -> (MembraneSet, Vec<Vector2<f64>>) {
        let kind = Self::kind_of(case);
        let mut rings = Vec::new();
        let mut x = Vec::new();
        for c in &case.capsules {
            let (m, xc) = Ring::from_capsule(c, kind);
            rings.push(m);
            x.extend(xc);
        }
        (
            MembraneSet {
                rings,
                repulsion: case.contact.as_ref().and_then(Repulsion::from_case),
                wall: Some(case.channel.clone()),
            },
            x,
        )
    }

    /// The set of a case with the rest lengths `rest_lengths` (all rings', concatenated: a
    /// checkpoint's), split by the capsules' point counts.
    pub fn with_rest_lengths(
        case: &capsule_case::case::Case,
        rest_lengths: &[f64],
    ) -> Result<MembraneSet, String> {
        let kind = Self::kind_of(case);
        let count = |c: &capsule_case::case::Capsule| Ring::segments_of(kind, c.points);
        let segments: usize = case.capsules.iter().map(count).sum();
        if segments != rest_lengths.len() {
            return Err(format!(
                "{} rest lengths for the {} segments of the case's {} capsule(s)",
                rest_lengths.len(),
                segments,
                case.capsules.len()
            ));
        }
        let mut rings = Vec::new();
        let mut start = 0;
        for c in &case.capsules {
            let l0 = rest_lengths[start..start + count(c)].to_vec();
            start += count(c);
            let params = MembraneParams::from_capsule(c);
            let ring = match kind {
                RingKind::Half => Membrane::new(l0, params).map(Ring::Half),
                RingKind::Closed => FullRing::new(l0, params).map(Ring::Closed),
            };
            rings.push(ring.map_err(|e| format!("rest lengths: {e}"))?);
        }
        let (mut set, _) = MembraneSet::from_case(case);
        set.rings = rings;
        Ok(set)
    }

    /// The kind of the set's rings (half when it has none).
    pub fn kind(&self) -> RingKind {
        self.rings.first().map_or(RingKind::Half, Ring::kind)
    }

    /// Total number of nodes.
    pub fn points(&self) -> usize {
        self.rings.iter().map(Ring::points).sum()
    }

    /// The slice of the concatenated positions that is each ring's.
    pub fn ranges(&self) -> Vec<Range<usize>> {
        let mut start = 0;
        self.rings
            .iter()
            .map(|m| {
                let r = start..start + m.points();
                start = r.end;
                r
            })
            .collect()
    }

    /// The rings' positions as slices of `x`.
    pub fn split<'a, T>(&self, x: &'a [T]) -> Vec<&'a [T]> {
        assert_eq!(
            x.len(),
            self.points(),
            "membrane set of {} points given {}",
            self.points(),
            x.len()
        );
        self.ranges().into_iter().map(|r| &x[r]).collect()
    }

    /// All rest lengths, concatenated (for checkpoints).
    pub fn rest_lengths(&self) -> Vec<f64> {
        self.rings
            .iter()
            .flat_map(|m| m.rest_lengths().iter().copied())
            .collect()
    }

    fn wall(&self) -> Option<&dyn Wall> {
        self.wall.as_ref().map(|w| w as &dyn Wall)
    }

    /// The repulsion forces alone (N/m), concatenated.
    pub fn contact_forces(&self, x: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
        match &self.repulsion {
            Some(r) => r
                .forces_of(self.kind(), &self.split(x), self.wall())
                .concat(),
            None => vec![Vector2::zeros(); x.len()],
        }
    }

    /// Membrane forces of every ring plus the repulsion (N/m), concatenated.
    pub fn nodal_forces(&self, x: &[Vector2<f64>]) -> Vec<Vector2<f64>> {
        let parts = self.split(x);
        let mut f: Vec<Vector2<f64>> = self
            .rings
            .iter()
            .zip(&parts)
            .flat_map(|(m, xr)| m.nodal_forces(xr))
            .collect();
        if let Some(r) = &self.repulsion {
            let fc = r.forces_of(self.kind(), &parts, self.wall()).concat();
            for (f, fc) in f.iter_mut().zip(fc) {
                // Only where the repulsion acts, so a set apart from everything keeps its
                // membrane forces bit for bit.
                if fc != Vector2::zeros() {
                    *f += fc;
                }
            }
        }
        f
    }

    /// The energy whose `−∇` is [`MembraneSet::nodal_forces`] (J/m): every ring's elastic
    /// and bending energy plus the repulsion's.
    pub fn energy(&self, x: &[Vector2<f64>]) -> f64 {
        let parts = self.split(x);
        let own: f64 = self
            .rings
            .iter()
            .zip(&parts)
            .map(|(m, xr)| m.energy(xr))
            .sum();
        own + self
            .repulsion
            .map_or(0.0, |r| r.energy_of(self.kind(), &parts, self.wall()))
    }

    /// Eq. 11 for every ring (a half ring's end nodes kept on the axis).
    pub fn advect(&self, x_n: &[Vector2<f64>], u: &[Vector2<f64>], dt: f64) -> Vec<Vector2<f64>> {
        let (xs, us) = (self.split(x_n), self.split(u));
        self.rings
            .iter()
            .zip(xs.iter().zip(&us))
            .flat_map(|(m, (x, u))| m.advect(x, u, dt))
            .collect()
    }

    /// The first pair of rings found crossed, `(a, b, point)` with `a < b` (0-based), or
    /// `None` ([`crate::contact::crossing`]).
    pub fn crossing(&self, x: &[Vector2<f64>]) -> Option<(usize, usize, Vector2<f64>)> {
        let parts = self.split(x);
        for b in 0..parts.len() {
            for a in 0..b {
                if let Some(p) = crate::contact::crossing_of(self.kind(), parts[a], parts[b]) {
                    return Some((a, b, p));
                }
            }
        }
        None
    }
}
