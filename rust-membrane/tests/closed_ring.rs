//! The closed ring of the full channel (`FullRing` through `Ring::Closed`, and the contact
//! repulsion of closed rings, docs/PHYSICS.md §10): the initial ring of a capsule is the
//! mirrored half ring with `2(points − 1)` nodes, shifted to its `centre_y`; its geometry is
//! the whole capsule's (area, perimeter, centroid, the area correction); the repulsion of
//! closed rings is `−∇` of its energy, is twice the half domain's for a mirrored pair (the
//! half ring's forces on the upper nodes, twice them on the axis nodes), pushes a ring off
//! either wall (`y = ±H(x)`), and the crossing check sees closed rings crossed anywhere.

mod membrane_common;

use capsule_case::channel::Channel;
use capsule_membrane::contact::{crossing_of, Repulsion};
use capsule_membrane::{enclosed_area, perimeter, FullRing, Membrane, MembraneSet, Ring, RingKind};
use membrane_common::{paper_capsule, Rng};
use nalgebra::Vector2;

const RANGE: f64 = 20e-6;

fn repulsion() -> Repulsion {
    Repulsion {
        range: RANGE,
        strength: paper_capsule().line_stiffness / RANGE,
    }
}

fn capsule(
    points: usize,
    centre_x: f64,
    centre_y: f64,
    radius: f64,
) -> capsule_case::case::Capsule {
    capsule_case::case::Capsule {
        points,
        centre_x,
        centre_y,
        radius,
        ..paper_capsule()
    }
}

#[test]
fn the_initial_closed_ring_is_the_mirrored_half_ring_moved_to_its_centre() {
    let c = capsule(40, 0.75e-3, 0.0, 0.2e-3);
    let (half, xh) = Membrane::from_capsule(&c);
    let (ring, x) = FullRing::from_capsule(&c);
    assert_eq!(ring.points(), 78);
    assert_eq!(FullRing::points_of(40), 78);
    assert_eq!(&x[..40], &xh[..]);
    // Exact mirror images below the axis, the same rest lengths both ways round.
    for k in 1..39 {
        assert_eq!(x[78 - k], Vector2::new(xh[k].x, -xh[k].y), "node {k}");
    }
    assert_eq!(&ring.rest_lengths[..39], &half.rest_lengths[..]);
    // The same spacing: every segment of the ring is a segment of the half ring.
    let l = ring.segment_lengths(&x);
    let lh = half.segment_lengths(&xh);
    assert!(l.iter().all(|s| lh.contains(s)));
    // Whole-capsule measures agree with the half ring's.
    let r = Ring::Closed(ring.clone());
    let hr = Ring::Half(half.clone());
    assert!((r.area(&x) / enclosed_area(&xh) - 1.0).abs() < 1e-14);
    assert!((r.perimeter(&x) / perimeter(&xh) - 1.0).abs() < 1e-14);
    assert!((r.centroid(&x) - hr.centroid(&xh)).norm() < 1e-15 * 0.75e-3);
    // Off the axis: the same ring moved up by centre_y.
    let up = capsule(40, 0.75e-3, 0.1e-3, 0.2e-3);
    let (ring_up, x_up) = FullRing::from_capsule(&up);
    assert_eq!(ring_up.rest_lengths, ring.rest_lengths);
    for (p, q) in x_up.iter().zip(&x) {
        assert_eq!(p.x, q.x);
        assert!((p.y - q.y - 0.1e-3).abs() < 1e-19);
    }
    let cy = Ring::Closed(ring_up).centroid(&x_up).y;
    assert!((cy - 0.1e-3).abs() < 1e-15, "{cy:e}");
}

#[test]
fn the_closed_ring_moves_every_node_and_its_area_correction_reaches_the_target() {
    let c = capsule(40, 0.75e-3, -0.05e-3, 0.2e-3);
    let (ring, x) = Ring::from_capsule(&c, RingKind::Closed);
    let u = vec![Vector2::new(1e-3, 2e-4); x.len()];
    let moved = ring.advect(&x, &u, 1e-3);
    // No node is held on the axis: the front and rear move in y too.
    assert!((moved[0].y - x[0].y - 2e-7).abs() < 1e-19);
    assert!((moved[39].y - x[39].y - 2e-7).abs() < 1e-19);
    // Shrink by 3 %, correct back.
    let centre = ring.centroid(&x);
    let small: Vec<Vector2<f64>> = x.iter().map(|p| centre + (p - centre) * 0.985).collect();
    let target = ring.area(&x);
    let fixed = ring.try_correct_area(&small, target).unwrap();
    assert!((ring.area(&fixed) / target - 1.0).abs() < 1e-12);
    assert!((ring.centroid(&fixed) - centre).norm() < 1e-9 * 0.2e-3);
}

/// Two closed rings, `gap` apart along x, B's nodes perturbed, in a straight channel whose
/// lower wall is half the range below A (off the axis by `yc < 0`; the upper wall far).
fn two_closed_rings(gap: f64, yc: f64, seed: u64) -> (MembraneSet, Vec<Vector2<f64>>, Channel) {
    let a = 0.2e-3;
    let (ra, xa) = Ring::from_capsule(&capsule(30, 1.0e-3, yc, a), RingKind::Closed);
    let (rb, mut xb) = Ring::from_capsule(
        &capsule(30, 1.0e-3 + 2.0 * a + gap, yc, a),
        RingKind::Closed,
    );
    let mut rng = Rng::new(seed);
    for p in xb.iter_mut() {
        p.x += 0.4 * RANGE * rng.symmetric();
        p.y += 0.4 * RANGE * rng.symmetric();
    }
    // The lower wall 0.5 RANGE below A's bottom.
    let h = a - yc + 0.5 * RANGE;
    let wall = Channel::cosine(h, h, 4.5e-3, 1);
    let set = MembraneSet {
        rings: vec![ra, rb],
        repulsion: Some(repulsion()),
        wall: Some(wall.clone()),
    };
    (set, [xa, xb].concat(), wall)
}

#[test]
fn closed_ring_contact_forces_are_minus_the_gradient_of_its_energy() {
    for seed in 0..2 {
        let (set, x, _) = two_closed_rings(0.3 * RANGE, -0.05e-3, seed);
        assert_eq!(set.kind(), RingKind::Closed);
        let f = set.contact_forces(&x);
        let scale = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert!(scale > 0.0);
        let energy = |x: &[Vector2<f64>]| {
            set.repulsion.unwrap().energy_of(
                RingKind::Closed,
                &set.split(x),
                set.wall.as_ref().map(|w| w as _),
            )
        };
        let h = 1e-11;
        for (k, fk) in f.iter().enumerate() {
            for c in 0..2 {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[k][c] += h;
                xm[k][c] -= h;
                let fd = -(energy(&xp) - energy(&xm)) / (2.0 * h);
                assert!(
                    (fd - fk[c]).abs() < 1e-6 * scale,
                    "node {k} comp {c}: {} vs fd {fd}",
                    fk[c]
                );
            }
        }
    }
}

#[test]
fn a_closed_ring_near_the_lower_wall_is_pushed_up_and_one_apart_from_all_feels_nothing() {
    let (set, x, _) = two_closed_rings(3.0 * RANGE, -0.05e-3, 0);
    let f = set.contact_forces(&x);
    // Ring A (the first 58 nodes) is 0.5 RANGE above the lower wall y = −H: pushed up.
    let up: f64 = f[..58].iter().map(|v| v.y).sum();
    assert!(up > 0.0, "{up:e}");
    assert!(f[..58].iter().all(|v| v.y >= 0.0));
    // B is 3 ranges away along x from A and as close to the wall (perturbed): also up only.
    // Move the wall far away: no force at all, exactly.
    let mut far = set.clone();
    far.wall = Some(Channel::cosine(1e-3, 1e-3, 4.5e-3, 1));
    let f = far.contact_forces(&x);
    assert!(f.iter().all(|v| *v == Vector2::zeros()));
    assert_eq!(
        far.nodal_forces(&x),
        far.rings
            .iter()
            .zip(far.split(&x))
            .flat_map(|(r, xr)| r.nodal_forces(xr))
            .collect::<Vec<_>>()
    );
}

#[test]
fn mirrored_closed_rings_feel_the_half_rings_contact_forces() {
    // Two half rings close to each other and to the wall, and their mirror images as closed
    // rings: the closed forces are the half forces on the upper interior nodes, twice them
    // (x only) on the axis nodes, and the mirror images below.
    let a = 0.2e-3;
    let mk = |xc: f64| Membrane::from_capsule(&capsule(30, xc, 0.0, a));
    let (ha, xa) = mk(1.0e-3);
    let (hb, mut xb) = mk(1.0e-3 + 2.0 * a + 0.3 * RANGE);
    let mut rng = Rng::new(7);
    for p in xb.iter_mut().skip(1).take(28) {
        p.x += 0.4 * RANGE * rng.symmetric();
        p.y += 0.4 * RANGE * rng.symmetric();
    }
    let wall = Channel::cosine(a + 0.5 * RANGE, a + 0.5 * RANGE, 4.5e-3, 1);
    let half = MembraneSet {
        rings: vec![ha.clone().into(), hb.clone().into()],
        repulsion: Some(repulsion()),
        wall: Some(wall.clone()),
    };
    let xh = [xa.clone(), xb.clone()].concat();
    let fh = half.contact_forces(&xh);
    let (ra, xca) = FullRing::mirror(&ha, &xa);
    let (rb, xcb) = FullRing::mirror(&hb, &xb);
    let closed = MembraneSet {
        rings: vec![ra.into(), rb.into()],
        repulsion: Some(repulsion()),
        wall: Some(wall),
    };
    let xc = [xca, xcb].concat();
    let fc = closed.contact_forces(&xc);
    let scale = fh.iter().map(|v| v.norm()).fold(0.0, f64::max);
    assert!(scale > 0.0);
    let e_half = half.energy(&xh) - ha.energy(&xa) - hb.energy(&xb);
    let e_closed =
        closed.energy(&xc) - closed.rings[0].energy(&xc[..58]) - closed.rings[1].energy(&xc[58..]);
    assert!(
        (e_closed / (2.0 * e_half) - 1.0).abs() < 1e-12,
        "{e_closed:e} {e_half:e}"
    );
    for ring in 0..2 {
        let (h0, c0) = (30 * ring, 58 * ring);
        for k in 0..30 {
            let want = if k == 0 || k == 29 {
                Vector2::new(2.0 * fh[h0 + k].x, 0.0)
            } else {
                fh[h0 + k]
            };
            assert!(
                (fc[c0 + k] - want).norm() < 1e-12 * scale,
                "ring {ring} node {k}"
            );
            if k > 0 && k < 29 {
                let below = fc[c0 + 58 - k];
                assert!((below - Vector2::new(want.x, -want.y)).norm() < 1e-12 * scale);
            } else {
                assert!(fc[c0 + k].y.abs() < 1e-12 * scale);
            }
        }
    }
}

#[test]
fn the_crossing_check_sees_closed_rings_crossed_below_the_axis_and_nested() {
    let a = 0.2e-3;
    let ring = |xc: f64, yc: f64, r: f64| FullRing::from_capsule(&capsule(30, xc, yc, r)).1;
    let base = ring(1.0e-3, -0.1e-3, a);
    let apart = ring(1.0e-3 + 2.0 * a + 1e-7, -0.1e-3, a);
    assert_eq!(crossing_of(RingKind::Closed, &base, &apart), None);
    // Crossed entirely below the axis (a half ring's check would look only above it).
    let crossed = ring(1.0e-3 + 1.5 * a, -0.1e-3, a);
    let p = crossing_of(RingKind::Closed, &base, &crossed).expect("overlapping rings cross");
    assert!((p.x - (1.0e-3 + 0.75 * a)).abs() < 0.05 * a, "{p:?}");
    let nested = ring(1.0e-3, -0.1e-3, 0.5 * a);
    assert!(crossing_of(RingKind::Closed, &base, &nested).is_some());
    assert!(crossing_of(RingKind::Closed, &nested, &base).is_some());
    // One above the other, apart.
    let above = ring(1.0e-3, -0.1e-3 + 2.0 * a + 1e-7, a);
    assert_eq!(crossing_of(RingKind::Closed, &base, &above), None);
}
