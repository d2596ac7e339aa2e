//! The stream-function sampling of the membrane velocity (`capsule_fluid::stream`) and its
//! adjoint spreading: what it reproduces exactly, its divergence and continuity, its order of
//! accuracy, and the power balance with the spreading.

mod common;

use capsule_case::case::{Inertia, Sampling, Spreading, ViscousForm};
use capsule_case::mesh::QuadMesh;
use capsule_case::Channel;
use capsule_fluid::points::PointSet;
use capsule_fluid::stream::StreamFunction;
use capsule_fluid::transfer::edge_fluxes;
use capsule_fluid::{ChannelFlow, PressureSpace};
use common::*;

/// Random points strictly inside the channel.
fn interior_points(ch: &Channel, n: usize, seed: u64) -> Vec<[f64; 2]> {
    let mut rng = Rng(seed);
    (0..n)
        .map(|_| {
            let x = (0.02 + 0.96 * rng.next()) * ch.length;
            [x, 0.97 * rng.next() * ch.height(x)]
        })
        .collect()
}

/// `s(η̂) = (3η̂ − η̂³)/2`: odd at the axis, zero slope at the wall (η̂ = y/H = 1).
fn profile(e: f64) -> f64 {
    0.5 * (3.0 * e - e * e * e)
}

fn dprofile(e: f64) -> f64 {
    1.5 * (1.0 - e * e)
}

#[test]
fn a_stream_function_cubic_in_the_index_coordinates_is_reproduced_to_round_off() {
    // ψ = Q g(ξ) s(y/H(x)) with g cubic: a bicubic in (ξ, η) that meets the end conditions,
    // so the spline is exact and so is its curl through the map, H′ included.
    let ch = seed_channel();
    let m = mesh(&ch, 30, 6);
    let q = 5e-7;
    let g = |xi: f64| 1.0 + 0.02 * xi - 4e-4 * xi * xi + 3e-6 * xi * xi * xi;
    let dg = |xi: f64| 0.02 - 8e-4 * xi + 9e-6 * xi * xi;
    let k = m.nx as f64 / ch.length;
    let psi = |x: f64, y: f64| q * g(k * x) * profile(y / ch.height(x));
    let sf = StreamFunction::new(&m);
    let points = interior_points(&ch, 200, 7);
    let got = sf.sample(&fluxes_of(&m, &psi), &points);
    let mut worst: f64 = 0.0;
    for (p, u) in points.iter().zip(&got) {
        let (x, y) = (p[0], p[1]);
        let (h, dh) = (ch.height(x), ch.slope(x));
        let e = y / h;
        // u = ∂ψ/∂y, v = −∂ψ/∂x (η̂ = y/H depends on x through H).
        let exact_u = q * g(k * x) * dprofile(e) / h;
        let exact_v = -(q * dg(k * x) * k * profile(e) - q * g(k * x) * dprofile(e) * e * dh / h);
        worst = worst.max((u[0] - exact_u).abs().max((u[1] - exact_v).abs()));
    }
    let scale = 1.5 * q / ch.h0;
    assert!(worst < 1e-12 * scale, "worst error {worst:e} of {scale:e}");
}

#[test]
fn poiseuille_in_a_straight_channel_is_sampled_exactly_from_the_q2_field() {
    let ch = straight_channel(0.5e-3, 3e-3);
    let m = mesh(&ch, 20, 5);
    let mut s = settings(PressureSpace::P1Disc, ViscousForm::Gradient, Inertia::None);
    s.sampling = Sampling::StreamFunction;
    let mut f = ChannelFlow::new(&m, s).unwrap();
    f.steady_single_phase().unwrap();
    f.set_initial_steady().unwrap();
    let points = interior_points(&ch, 50, 11);
    let u = f.velocity_at(&points).unwrap();
    let vbar = 1e-3;
    for (p, u) in points.iter().zip(&u) {
        let exact = 1.5 * vbar * (1.0 - (p[1] / ch.hs).powi(2));
        assert!(
            (u[0] - exact).abs() < 1e-13 * vbar,
            "{p:?}: {u:?} vs {exact}"
        );
        assert!(u[1].abs() < 1e-13 * vbar, "{p:?}: v = {}", u[1]);
    }
}

/// Net flux of the sampled field out of the rectangle `[x0, x1] × [y0, y1]` (10-point Gauss
/// on each side) and the integral of |U·n| over the sides.
/// A velocity sampler: points → velocities.
type Sampler<'a> = &'a dyn Fn(&[[f64; 2]]) -> Vec<[f64; 2]>;

fn net_flux(sample: Sampler, r: [f64; 4]) -> (f64, f64) {
    let (gx, gw) = gauss10();
    let [x0, x1, y0, y1] = r;
    let mut pts = Vec::new();
    let mut weights = Vec::new();
    for (t, w) in gx.iter().zip(&gw) {
        let (sx, sy) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
        // (point, weight · outward normal)
        pts.push([sx, y0]);
        weights.push([0.0, -w * (x1 - x0)]);
        pts.push([sx, y1]);
        weights.push([0.0, w * (x1 - x0)]);
        pts.push([x0, sy]);
        weights.push([-w * (y1 - y0), 0.0]);
        pts.push([x1, sy]);
        weights.push([w * (y1 - y0), 0.0]);
    }
    let u = sample(&pts);
    let mut net = 0.0;
    let mut total = 0.0;
    for (u, w) in u.iter().zip(&weights) {
        let f = u[0] * w[0] + u[1] * w[1];
        net += f;
        total += f.abs();
    }
    (net, total)
}

/// Gauss–Legendre on [0, 1], 10 points.
fn gauss10() -> (Vec<f64>, Vec<f64>) {
    let x = [
        0.148_874_338_981_631_2,
        0.433_395_394_129_247_2,
        0.679_409_568_299_024_4,
        0.865_063_366_688_984_5,
        0.973_906_528_517_171_7,
    ];
    let w = [
        0.295_524_224_714_752_9,
        0.269_266_719_309_996_4,
        0.219_086_362_515_982,
        0.149_451_349_150_580_6,
        0.066_671_344_308_688_1,
    ];
    let mut pts = Vec::new();
    let mut wts = Vec::new();
    for k in 0..5 {
        pts.push(0.5 * (1.0 - x[k]));
        wts.push(0.5 * w[k]);
        pts.push(0.5 * (1.0 + x[k]));
        wts.push(0.5 * w[k]);
    }
    (pts, wts)
}

/// A rectangle `[x0, x1] × [y0, y1]` inside cell `c` of the spline's index coordinates
/// (`ξ = x·nx/L`, `η = y·ny/H(x)`: its rows follow the wall, so the rectangle is kept within
/// the row's lowest and highest points over its x-range).
fn box_in_spline_cell(m: &QuadMesh, c: usize) -> [f64; 4] {
    let ch = &m.channel;
    let (i, j) = (c % m.nx, c / m.nx);
    let dx = ch.length / m.nx as f64;
    let (x0, x1) = ((i as f64 + 0.25) * dx, (i as f64 + 0.75) * dx);
    let heights: Vec<f64> = (0..=20)
        .map(|k| ch.height(x0 + (x1 - x0) * k as f64 / 20.0))
        .collect();
    let (lo, hi) = heights
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &h| (a.min(h), b.max(h)));
    let ny = m.ny as f64;
    let (y0, y1) = ((j as f64 + 0.1) * hi / ny, (j as f64 + 0.9) * lo / ny);
    assert!(y1 > y0, "cell {c}: the wall varies too much for a box");
    [x0, x1, y0, y1]
}

#[test]
fn the_sampled_velocity_of_a_discrete_field_is_divergence_free_in_every_cell() {
    // A discrete velocity: the fluid's start-up step with a few point forces, for each
    // pressure space; the net flux out of a box inside each sampled cell vanishes (Gauss's
    // theorem on a smooth field), while the Q2 field itself leaks.
    let ch = seed_channel();
    let m = mesh(&ch, 36, 6);
    for pressure in [PressureSpace::P1Disc, PressureSpace::Q1] {
        let mut s = settings(pressure, ViscousForm::Gradient, Inertia::Unsteady);
        s.sampling = Sampling::StreamFunction;
        let mut f = ChannelFlow::new(&m, s).unwrap();
        f.set_initial_rest();
        let pts = [[1.2e-3, 0.1e-3], [2.0e-3, 0.05e-3], [2.3e-3, 0.15e-3]];
        let forces = [[2e-6, -1e-6], [-1e-6, 3e-6], [0.5e-6, 0.5e-6]];
        f.trial_step(1e-3, &pts, &forces).unwrap();
        f.commit().unwrap();
        let mut worst: f64 = 0.0;
        let mut worst_q2: f64 = 0.0;
        let q2 = PointSet::locate(&m, f.dofs(), &[[0.0, 0.0]]).unwrap();
        for c in (0..m.cells.len()).step_by(5) {
            let [x0, x1, y0, y1] = box_in_spline_cell(&m, c);
            let (net, total) = net_flux(&|p| f.velocity_at(p).unwrap(), [x0, x1, y0, y1]);
            worst = worst.max(net.abs() / total);
            let basis = |p: &[[f64; 2]]| {
                let set = PointSet::locate(&m, f.dofs(), p).unwrap();
                set.sample(f.dofs(), &f.state().u)
            };
            let (net, total) = net_flux(&basis, [x0, x1, y0, y1]);
            worst_q2 = worst_q2.max(net.abs() / total);
        }
        drop(q2);
        eprintln!(
            "{pressure:?}: net flux / |flux|: stream function {worst:.1e}, Q2 basis {worst_q2:.1e}"
        );
        assert!(worst < 1e-12, "{pressure:?}: relative net flux {worst:e}");
        assert!(
            worst_q2 > 1e-6,
            "the Q2 field itself is not divergence-free pointwise"
        );
    }
}

#[test]
fn the_sampled_velocity_and_its_gradient_are_continuous_across_cell_edges() {
    let ch = seed_channel();
    let m = mesh(&ch, 27, 5);
    let mut s = settings(
        PressureSpace::P1Disc,
        ViscousForm::Gradient,
        Inertia::Unsteady,
    );
    s.sampling = Sampling::StreamFunction;
    let mut f = ChannelFlow::new(&m, s).unwrap();
    f.set_initial_rest();
    let pts = [[1.9e-3, 0.1e-3]];
    f.trial_step(1e-3, &pts, &[[1e-6, -2e-6]]).unwrap();
    f.commit().unwrap();
    let dx = ch.length / m.nx as f64;
    let eps = 1e-7 * dx;
    let mut jumps = (0.0f64, 0.0f64, 0.0f64);
    let mut scale = (0.0f64, 0.0f64);
    for i in 5..22 {
        let x = i as f64 * dx;
        for y in [0.03e-3, 0.09e-3, 0.14e-3] {
            let at = |x: f64| f.velocity_at(&[[x, y]]).unwrap()[0];
            let (l, r) = (at(x - eps), at(x + eps));
            let (l2, r2) = (at(x - 2.0 * eps), at(x + 2.0 * eps));
            for d in 0..2 {
                jumps.0 = jumps.0.max((r[d] - l[d]).abs());
                let (gl, gr) = ((l[d] - l2[d]) / eps, (r2[d] - r[d]) / eps);
                jumps.1 = jumps.1.max((gr - gl).abs());
                scale.0 = scale.0.max(l[d].abs());
                scale.1 = scale.1.max(gl.abs());
            }
            // The Q2 basis field, for contrast: its x-derivative jumps at the edge.
            let set = PointSet::locate(
                &m,
                f.dofs(),
                &[
                    [x - 2.0 * eps, y],
                    [x - eps, y],
                    [x + eps, y],
                    [x + 2.0 * eps, y],
                ],
            )
            .unwrap();
            let q = set.sample(f.dofs(), &f.state().u);
            let (gl, gr) = ((q[1][0] - q[0][0]) / eps, (q[3][0] - q[2][0]) / eps);
            jumps.2 = jumps.2.max((gr - gl).abs());
        }
    }
    eprintln!(
        "across edges: |ΔU| {:.1e} (|U| {:.1e}), |Δ∂U/∂x| {:.1e} (|∂U/∂x| {:.1e}); Q2 basis |Δ∂u/∂x| {:.1e}",
        jumps.0, scale.0, jumps.1, scale.1, jumps.2
    );
    assert!(jumps.0 < 1e-6 * scale.0, "velocity jumps by {:e}", jumps.0);
    assert!(jumps.1 < 1e-5 * scale.1, "gradient jumps by {:e}", jumps.1);
    assert!(
        jumps.2 > 1e-2 * scale.1,
        "the Q2 field's gradient does jump"
    );
}

#[test]
fn sampling_converges_at_third_order_on_a_smooth_divergence_free_field() {
    let ch = seed_channel();
    let q = 5e-7;
    let kx = 2.0 * std::f64::consts::PI / ch.length;
    // Smooth, not polynomial in the index coordinates.
    let psi = |x: f64, y: f64| q * (1.0 + 0.3 * (kx * x).sin()) * profile(y / ch.height(x));
    let velocity = |x: f64, y: f64| {
        let (h, dh) = (ch.height(x), ch.slope(x));
        let e = y / h;
        let a = 1.0 + 0.3 * (kx * x).sin();
        let da = 0.3 * kx * (kx * x).cos();
        [
            q * a * dprofile(e) / h,
            -(q * da * profile(e) - q * a * dprofile(e) * e * dh / h),
        ]
    };
    let points = interior_points(&ch, 300, 3);
    let mut errors = Vec::new();
    for (nx, ny) in [(27, 3), (54, 6), (108, 12), (216, 24)] {
        let m = mesh(&ch, nx, ny);
        let got = StreamFunction::new(&m).sample(&fluxes_of(&m, &psi), &points);
        let e = points
            .iter()
            .zip(&got)
            .map(|(p, u)| {
                let v = velocity(p[0], p[1]);
                (u[0] - v[0]).hypot(u[1] - v[1])
            })
            .fold(0.0, f64::max);
        errors.push(e);
    }
    let r = rates(&errors);
    eprintln!("max errors {errors:.3?}, rates {r:.2?}");
    assert!(r.iter().skip(1).all(|&r| r > 2.8), "rates {r:?}");
}

#[test]
fn the_adjoint_spreading_keeps_the_power_balance() {
    let ch = seed_channel();
    let m = mesh(&ch, 40, 6);
    for pressure in [PressureSpace::P1Disc, PressureSpace::Q1] {
        let mut s = settings(pressure, ViscousForm::Gradient, Inertia::Unsteady);
        s.sampling = Sampling::StreamFunction;
        s.spreading = Spreading::Adjoint;
        let f = ChannelFlow::new(&m, s).unwrap();
        let points = interior_points(&ch, 97, 0x9e37_79b9_7f4a_7c15);
        let mut rng = Rng(12345);
        let forces: Vec<[f64; 2]> = (0..97)
            .map(|_| [rng.next() - 0.5, rng.next() - 0.5])
            .collect();
        let u: Vec<f64> = (0..f.dofs().len()).map(|_| rng.next() - 0.5).collect();
        let set = PointSet::locate(&m, f.dofs(), &points).unwrap();
        let mut b = vec![0.0; u.len()];
        f.transfer
            .spread(f.dofs(), &set, &points, &forces, 1.0, &mut b);
        let samples = f.transfer.sample(f.dofs(), &set, &points, &u);
        let power: f64 = forces
            .iter()
            .zip(&samples)
            .map(|(f, s)| f[0] * s[0] + f[1] * s[1])
            .sum();
        let bu: f64 = b.iter().zip(&u).map(|(a, b)| a * b).sum();
        assert!(
            (power - bu).abs() <= 1e-12 * power.abs().max(bu.abs()),
            "{pressure:?}: Σ F·U = {power}, b·u = {bu}"
        );
        // Only the u_x unknowns of vertical-edge nodes are loaded.
        let fluxes = edge_fluxes(f.dofs(), f.transfer.stream().unwrap(), &u);
        assert_eq!(fluxes.len(), (m.nx + 1) * m.ny);
        let nv = f.dofs().velocity_nodes;
        assert!(b[nv..].iter().all(|&v| v == 0.0), "no load on u_y or p");
    }
}

/// The shared vectors `tests/data/stream_function_vectors.json`: fluxes, points and forces
/// on a small cosine-channel mesh with the velocities and flux loads of this implementation.
/// The FEniCSx fluid's implementation (`fenicsx_fluid/stream_function.py`) is checked
/// against the same file (`fenicsx-fluid/tests/test_stream_function.py`), so both fluids
/// sample with one definition; `quasi_velocities` and `quasi_loads` are the same through the
/// quasi-interpolating spline (`coupling.stream_spline`). `CAPSULE_REGENERATE_VECTORS=1`
/// rewrites the file.
#[test]
fn the_shared_vectors_hold() {
    let ch = seed_channel();
    let m = mesh(&ch, 12, 4);
    let sf = StreamFunction::new(&m);
    let mut rng = Rng(0x51ab_3901_13f1_8b22);
    let fluxes: Vec<f64> = (0..sf.edges()).map(|_| 1e-7 * (rng.next() - 0.3)).collect();
    let points = interior_points(&ch, 25, 99);
    let forces: Vec<[f64; 2]> = (0..25)
        .map(|_| [rng.next() - 0.5, rng.next() - 0.5])
        .collect();
    let velocities = sf.sample(&fluxes, &points);
    let loads = sf.spread(&points, &forces);
    let quasi = StreamFunction::quasi_interpolating(&m);
    let quasi_velocities = quasi.sample(&fluxes, &points);
    let quasi_loads = quasi.spread(&points, &forces);
    let heights: Vec<f64> = (0..sf.edges()).map(|e| sf.edge_height(e)).collect();
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/stream_function_vectors.json");
    let value = serde_json::json!({
        "about": "rust-fluid/tests/stream_function.rs::the_shared_vectors_hold (SI units; \
                  fluxes and loads indexed [i*ny + k], edge of column i between vertex rows k, k+1)",
        "channel": {"hs": ch.hs, "h0": ch.h0, "length": ch.length},
        "nx": m.nx, "ny": m.ny,
        "edge_heights": heights,
        "fluxes": fluxes, "points": points, "forces": forces,
        "velocities": velocities, "loads": loads,
        "quasi_velocities": quasi_velocities, "quasi_loads": quasi_loads,
    });
    if std::env::var_os("CAPSULE_REGENERATE_VECTORS").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(&value).unwrap() + "\n").unwrap();
    }
    let stored: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&path)
            .expect("the vectors (CAPSULE_REGENERATE_VECTORS=1 writes them)"),
    )
    .unwrap();
    for key in [
        "fluxes",
        "points",
        "forces",
        "velocities",
        "loads",
        "quasi_velocities",
        "quasi_loads",
        "edge_heights",
    ] {
        let flat = |v: &serde_json::Value| -> Vec<f64> {
            let mut out = Vec::new();
            fn walk(v: &serde_json::Value, out: &mut Vec<f64>) {
                match v {
                    serde_json::Value::Array(a) => a.iter().for_each(|x| walk(x, out)),
                    x => out.push(x.as_f64().unwrap()),
                }
            }
            walk(v, &mut out);
            out
        };
        let (a, b) = (flat(&stored[key]), flat(&value[key]));
        assert_eq!(a.len(), b.len(), "{key}");
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (x, y) in a.iter().zip(&b) {
            assert!(
                (x - y).abs() <= 1e-14 * scale,
                "{key}: stored {x:e}, computed {y:e}"
            );
        }
    }
}

/// Shoelace area of a closed polygon.
fn polygon_area(x: &[[f64; 2]]) -> f64 {
    let n = x.len();
    0.5 * (0..n)
        .map(|k| {
            let (p, q) = (x[k], x[(k + 1) % n]);
            p[0] * q[1] - q[0] * p[1]
        })
        .sum::<f64>()
}

#[test]
fn a_closed_ring_advected_by_the_sampled_single_phase_flow_keeps_its_area_to_second_order() {
    // A closed ring of N points off the axis, carried for 0.3 s by the steady single-phase
    // flow of the seed channel sampled through the stream function (RK4, time error far below
    // the polygon's): the polygon's area changes at O(Δs²) only (the curve's area is kept
    // exactly by a divergence-free field). The Q2 basis sampling, for contrast, adds the
    // divergence of the Q2 field, which does not fall with N.
    let ch = seed_channel();
    let m = mesh(&ch, 81, 9);
    let mut changes = Vec::new();
    let mut basis_changes = Vec::new();
    for sampling in [Sampling::StreamFunction, Sampling::Basis] {
        let mut s = settings(PressureSpace::P1Disc, ViscousForm::Gradient, Inertia::None);
        s.sampling = sampling;
        let mut f = ChannelFlow::new(&m, s).unwrap();
        f.steady_single_phase().unwrap();
        f.set_initial_steady().unwrap();
        for n in [16, 32, 64, 128] {
            let (cx, cy, r) = (1.0e-3, 0.2e-3, 0.06e-3);
            let mut x: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let th = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
                    [cx + r * th.cos(), cy + r * th.sin()]
                })
                .collect();
            let a0 = polygon_area(&x);
            let dt = 2e-3;
            let vel = |x: &[[f64; 2]]| f.velocity_at(x).unwrap();
            let add = |x: &[[f64; 2]], k: &[[f64; 2]], h: f64| -> Vec<[f64; 2]> {
                x.iter()
                    .zip(k)
                    .map(|(p, v)| [p[0] + h * v[0], p[1] + h * v[1]])
                    .collect()
            };
            for _ in 0..150 {
                let k1 = vel(&x);
                let k2 = vel(&add(&x, &k1, 0.5 * dt));
                let k3 = vel(&add(&x, &k2, 0.5 * dt));
                let k4 = vel(&add(&x, &k3, dt));
                for j in 0..n {
                    for d in 0..2 {
                        x[j][d] +=
                            dt / 6.0 * (k1[j][d] + 2.0 * k2[j][d] + 2.0 * k3[j][d] + k4[j][d]);
                    }
                }
            }
            let change = (polygon_area(&x) / a0 - 1.0).abs();
            match sampling {
                Sampling::StreamFunction => changes.push(change),
                Sampling::Basis => basis_changes.push(change),
            }
        }
    }
    let r = rates(&changes);
    let sci = |v: &[f64]| {
        v.iter()
            .map(|c| format!("{c:.2e}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    eprintln!(
        "area change after 0.3 s, N = 16…128: stream function {} (rates {r:.2?}), Q2 basis {}",
        sci(&changes),
        sci(&basis_changes)
    );
    // Measured: 6.4e-4 … 1.0e-5, rates 2.00; the basis: 6.6e-4 … 1.85e-5 (its field's own
    // divergence adds a floor of about 9e-6 at N = 128).
    assert!(r.iter().all(|&r| (1.9..2.1).contains(&r)), "rates {r:?}");
    assert!(
        basis_changes[3] > 1.5 * changes[3],
        "the basis sampling loses more area"
    );
}
