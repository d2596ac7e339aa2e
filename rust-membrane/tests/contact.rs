//! The contact repulsion (docs/PHYSICS.md §10, `capsule_membrane::contact`) and the set of
//! several membranes: forces = −∇ of the energy, zero beyond the range, equal and opposite
//! between two membranes, the half-domain energy half the mirrored full rings', two capsules
//! driven into each other never cross (and do without the repulsion, which the crossing check
//! then sees).

mod membrane_common;

use capsule_case::channel::Channel;
use capsule_membrane::contact::{crossing, Repulsion, Wall};
use capsule_membrane::{Membrane, MembraneSet};
use membrane_common::{paper_capsule, paper_params, Rng};
use nalgebra::Vector2;

const RANGE: f64 = 20e-6;
const A: f64 = 0.2e-3;

fn repulsion() -> Repulsion {
    // The default strength: K/d.
    Repulsion {
        range: RANGE,
        strength: paper_capsule().line_stiffness / RANGE,
    }
}

/// A pre-inflated half circle of radius `a` centred at `(xc, 0)` with `n` nodes.
fn half_circle(xc: f64, a: f64, n: usize) -> (Membrane, Vec<Vector2<f64>>) {
    Membrane::pre_inflated_half_circle(xc, a, 0.1, n, paper_params())
}

/// A straight channel whose wall is `wall_gap` above the top of the rings.
fn channel(wall_gap: f64) -> Channel {
    let h = A + wall_gap;
    Channel::cosine(h, h, 4.5e-3, 1)
}

/// Two half rings of radius `A`, `gap` apart on the axis (A's front to B's rear), B's
/// interior nodes perturbed by up to `wobble` so that pairs at many distances act.
fn two_rings(
    gap: f64,
    wobble: f64,
    wall: Option<Channel>,
    seed: u64,
) -> (MembraneSet, Vec<Vector2<f64>>) {
    let (ma, xa) = half_circle(1.0e-3, A, 40);
    let (mb, mut xb) = half_circle(1.0e-3 + 2.0 * A + gap, A, 40);
    let mut rng = Rng::new(seed);
    let n = xb.len();
    for p in xb.iter_mut().skip(1).take(n - 2) {
        p.x += wobble * rng.symmetric();
        p.y += wobble * rng.symmetric();
    }
    let set = MembraneSet {
        rings: vec![ma.into(), mb.into()],
        repulsion: Some(repulsion()),
        wall,
    };
    (set, [xa, xb].concat())
}

fn contact_energy(set: &MembraneSet, x: &[Vector2<f64>]) -> f64 {
    let wall = set.wall.as_ref().map(|w| w as &dyn Wall);
    set.repulsion.unwrap().energy(&set.split(x), wall)
}

#[test]
fn the_pair_force_is_k_times_the_overlap_and_vanishes_at_the_range() {
    let r = repulsion();
    assert_eq!(r.pair_force(RANGE), 0.0);
    assert_eq!(r.potential(RANGE), 0.0);
    assert_eq!(r.pair_force(2.0 * RANGE), 0.0);
    let half = r.pair_force(0.5 * RANGE);
    assert!((half - r.strength * 0.5 * RANGE).abs() <= 1e-15 * half);
    // At r = 0 the force is the line stiffness K (the default strength K/d).
    assert!((r.pair_force(0.0) - paper_capsule().line_stiffness).abs() < 1e-18);
}

#[test]
fn contact_forces_are_minus_the_gradient_of_the_contact_energy() {
    for seed in 0..3 {
        // B's rear within the range of A's front (on the axis: the mirror terms act), B's top
        // within the range of the wall.
        let (set, x) = two_rings(0.4 * RANGE, 0.3 * RANGE, Some(channel(0.5 * RANGE)), seed);
        let f = set.contact_forces(&x);
        let fmax = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert!(fmax > 0.0);
        let h = 1e-10;
        let n = x.len();
        let ends = [0, 39, 40, n - 1];
        let mut worst: f64 = 0.0;
        for i in 0..n {
            for c in 0..2 {
                if c == 1 && ends.contains(&i) {
                    // The axis nodes' y is constrained (Eq. 15): no y-force.
                    assert_eq!(f[i].y, 0.0);
                    continue;
                }
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[i][c] += h;
                xm[i][c] -= h;
                let fd = -(contact_energy(&set, &xp) - contact_energy(&set, &xm)) / (2.0 * h);
                worst = worst.max((fd - f[i][c]).abs());
            }
        }
        assert!(
            worst < 1e-6 * fmax,
            "seed {seed}: |F + ∇E| = {worst:e}, max |F| = {fmax:e}"
        );
    }
}

#[test]
fn the_set_forces_are_minus_the_gradient_of_the_total_energy() {
    let (set, x) = two_rings(0.4 * RANGE, 0.3 * RANGE, Some(channel(0.5 * RANGE)), 7);
    let f = set.nodal_forces(&x);
    let fmax = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let h = 1e-10;
    let mut worst: f64 = 0.0;
    for i in [1, 5, 38, 39, 41, 50, 78] {
        for c in 0..2 {
            if c == 1 && i == 39 {
                continue;
            }
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[i][c] += h;
            xm[i][c] -= h;
            let fd = -(set.energy(&xp) - set.energy(&xm)) / (2.0 * h);
            worst = worst.max((fd - f[i][c]).abs());
        }
    }
    assert!(
        worst < 1e-6 * fmax,
        "|F + ∇E| = {worst:e}, max |F| = {fmax:e}"
    );
}

#[test]
fn contact_forces_are_zero_beyond_the_range_and_the_set_keeps_its_membrane_forces_bit_for_bit() {
    // Apart by just more than the range, from each other and from the wall.
    let (set, x) = two_rings(1.0001 * RANGE, 0.0, Some(channel(1.0001 * RANGE)), 0);
    assert!(set
        .contact_forces(&x)
        .iter()
        .all(|v| *v == Vector2::zeros()));
    assert_eq!(contact_energy(&set, &x), 0.0);
    let own: Vec<Vector2<f64>> = set
        .rings
        .iter()
        .zip(set.split(&x))
        .flat_map(|(m, xr)| m.nodal_forces(xr))
        .collect();
    assert_eq!(set.nodal_forces(&x), own);
    // Just within the range: not zero.
    let (set, x) = two_rings(0.999 * RANGE, 0.0, None, 0);
    assert!(set
        .contact_forces(&x)
        .iter()
        .any(|v| *v != Vector2::zeros()));
}

#[test]
fn contact_forces_between_two_membranes_are_equal_and_opposite() {
    let (set, x) = two_rings(0.3 * RANGE, 0.4 * RANGE, None, 3);
    let f = set.contact_forces(&x);
    let (on_a, on_b): (Vec<_>, Vec<_>) = (f[..40].to_vec(), f[40..].to_vec());
    let sum = |v: &[Vector2<f64>]| v.iter().fold(Vector2::zeros(), |s, p| s + p);
    let (fa, fb) = (sum(&on_a), sum(&on_b));
    let scale = f.iter().map(|v| v.norm()).fold(0.0, f64::max);
    // A is upstream of B: pushed back, B forward; along the axis exactly equal and opposite
    // (across it each pair's mirror image takes the balance: the full rings' y-forces cancel
    // by symmetry).
    assert!(fa.x < -0.1 * scale && fb.x > 0.1 * scale, "{fa:?} {fb:?}");
    assert!(
        (fa.x + fb.x).abs() < 1e-12 * scale,
        "net x-force {:e}",
        fa.x + fb.x
    );
}

/// Brute force: the energy of the mirrored full rings, every pair once, and both walls.
fn full_ring_energy(r: &Repulsion, rings: &[&[Vector2<f64>]], wall: &Channel) -> f64 {
    let full: Vec<Vec<Vector2<f64>>> = rings
        .iter()
        .map(|x| {
            let mut f = x.to_vec();
            // The lower half without the two axis nodes.
            f.extend(
                x[1..x.len() - 1]
                    .iter()
                    .rev()
                    .map(|p| Vector2::new(p.x, -p.y)),
            );
            f
        })
        .collect();
    let mut e = 0.0;
    for b in 0..full.len() {
        for a in 0..b {
            for p in &full[a] {
                for q in &full[b] {
                    e += r.potential((p - q).norm());
                }
            }
        }
        for p in &full[b] {
            let h = wall.height(p.x);
            e += r.potential(h - p.y) + r.potential(h + p.y);
        }
    }
    e
}

#[test]
fn the_half_domain_contact_energy_is_half_the_mirrored_full_rings() {
    for seed in 0..3 {
        let wall = channel(0.5 * RANGE);
        let (set, x) = two_rings(0.3 * RANGE, 0.4 * RANGE, Some(wall.clone()), seed);
        let half = contact_energy(&set, &x);
        let full = full_ring_energy(&set.repulsion.unwrap(), &set.split(&x), &wall);
        assert!(half > 0.0);
        assert!(
            (half - 0.5 * full).abs() < 1e-12 * full,
            "half {half:e}, full/2 {:e}",
            0.5 * full
        );
    }
}

#[test]
fn the_crossing_check_sees_crossed_and_nested_rings_and_not_apart_ones() {
    let (_, a) = half_circle(1.0e-3, A, 40);
    let (_, apart) = half_circle(1.0e-3 + 2.0 * A + 1e-7, A, 40);
    assert_eq!(crossing(&a, &apart), None);
    let (_, crossed) = half_circle(1.0e-3 + 1.5 * A, A, 40);
    let p = crossing(&a, &crossed).expect("overlapping rings cross");
    assert!(
        p.y > 0.0 && (p.x - (1.0e-3 + 0.75 * A)).abs() < 0.05 * A,
        "{p:?}"
    );
    let (_, nested) = half_circle(1.0e-3, 0.5 * A, 40);
    assert!(crossing(&a, &nested).is_some());
    assert!(crossing(&nested, &a).is_some());
}

/// Overdamped motion `dX/dt = U_drive + F/ζ` (a local drag ζ standing in for the fluid):
/// ring A driven downstream and B upstream at `speed`, each ring's membrane forces and the
/// repulsion, for `steps` explicit steps. Returns the smallest gap on the axis seen and whether
/// the rings ever crossed.
fn drive_together(repulsion: Option<Repulsion>, speed: f64, steps: usize) -> (f64, bool) {
    // Unstressed rings (α = 0): with a drag in place of the fluid nothing holds the area of
    // a pre-stressed ring, which would shrink.
    let (ma, xa) = Membrane::pre_inflated_half_circle(1.0e-3, A, 0.0, 40, paper_params());
    let (mb, xb) = Membrane::pre_inflated_half_circle(
        1.0e-3 + 2.0 * A + 2.0 * RANGE,
        A,
        0.0,
        40,
        paper_params(),
    );
    let set = MembraneSet {
        rings: vec![ma.into(), mb.into()],
        repulsion,
        wall: None,
    };
    let mut x = [xa, xb].concat();
    // ζ such that the drive on a whole ring, N·ζU, is 30 % of the largest pair force k·d.
    let r = repulsion_default();
    let zeta = 0.3 * r.strength * r.range / (40.0 * speed);
    let dt = 0.2 * zeta / r.strength;
    let mut smallest = f64::INFINITY;
    let mut crossed = false;
    for _ in 0..steps {
        let f = set.nodal_forces(&x);
        let u: Vec<Vector2<f64>> = f
            .iter()
            .enumerate()
            .map(|(i, fi)| Vector2::new(if i < 40 { speed } else { -speed }, 0.0) + fi / zeta)
            .collect();
        x = set.advect(&x, &u, dt);
        let gap = x[79].x - x[0].x; // B's rear (its last node) to A's front (node 0)
        smallest = smallest.min(gap);
        crossed |= set.crossing(&x).is_some();
    }
    (smallest, crossed)
}

fn repulsion_default() -> Repulsion {
    repulsion()
}

#[test]
fn two_capsules_driven_into_each_other_never_cross() {
    let speed = 1e-3;
    let (gap, crossed) = drive_together(Some(repulsion()), speed, 3000);
    assert!(!crossed);
    // They touched the range and stopped at the balance k(d − r)·(weights) ≈ the drive,
    // clear of each other.
    assert!(gap < RANGE, "they never came within range: {gap:e}");
    assert!(gap > 0.2 * RANGE, "gap {gap:e}");
    // Without the repulsion the same drive makes them cross, and the check sees it.
    let (gap, crossed) = drive_together(None, speed, 3000);
    assert!(crossed, "smallest gap {gap:e}");
}
