//! The kink correction's coefficient against the membrane normal's angle to the grid and the
//! cells' shape: a measurement, whose model was coupled and **not adopted**
//! (docs/STUDIES.md §3, "The normal's angle, coupled, and a frozen shape").
//!
//! `tangential_mobility.rs` fits one `c` per cell shape over a whole circle (capsule-coupling's
//! `kink::ASPECT_CALIBRATION`); per node its ratio `−e/q` scatters with the normal's angle to
//! the grid (on flat cells, from ≈ 0.1 where the normal is along x to a few hundredths where
//! it is along y) and with where the node sits in its cell. Here the tangential error
//! `e = (U − U_sharp)·τ` of the immersed boundary against the sharp solver on the same mesh
//! and nodes (`near_wall_mobility.rs`'s `both`, no transfer in the reference) is fitted, per
//! cell shape and level, by
//!
//! ```text
//! −e = (a n_x⁴ + b n_y⁴ + 2 d n_x² n_y²) · q,   q = h_n f_τ/μ,
//! ```
//!
//! `a` the coefficient where the normal is along x, `b` along y, `d` the mixed term. To
//! average over where the nodes sit in their cells, each fit pools a fixed half circle at
//! four positions, shifted by a quarter cell in x and in radius per step, under two loads,
//! `f_τ = A sin 2θ` (largest at 45°) and `A sin θ` (largest where the normal is along y).
//! Nodes where the load is below a fifth of its amplitude are left out (their error is the
//! normal load's and the neighbours', not the local kink's). Printed beside it: the one-`c`
//! fit of the same nodes, the RMS of the three-term fit's residual over the one-`c` fit's,
//! and the one-`c` fit of each of the four positions on its own (its spread is how much a
//! whole ring's `c` depends on where it sits in the cells: ±4 %).
//!
//! The fits are stable between ny = 18 and 36 (within 0.01, except `b` on the flattest
//! cells), but the coupled runs with this `c(angle, Δx/Δy)` were 2–4 times further from the
//! sharp reference than with the code's `c(Δx/Δy)`: the fixed circle's angle dependence does
//! not carry over to the capsule in the throat.
//!
//! `cargo run --release -p capsule-fluid --example kink_angle` (about 1 minute): rows per
//! `nx = k·ny` (Δx/Δy = 10.50/k at the circle) and ny = 18, 36; `-- --spline
//! quasi-interpolating` through the B-spline of the stream function.

#[path = "near_wall_mobility.rs"]
#[allow(dead_code)]
mod near_wall_mobility;
use capsule_case::case::StreamSpline;
use capsule_case::Channel;
use capsule_fluid::ChannelFlow;
use near_wall_mobility::{both, loaded_half_circle, steady_flow_with};
use std::f64::consts::PI;

const AMPLITUDE: f64 = 1e-3;
const VISCOSITY: f64 = 1e-3;

/// One node's record: the normal `(n_x, n_y)`, `q` and `e`.
type Record = (f64, f64, f64, f64);

fn records(
    flow: &mut ChannelFlow,
    channel: &Channel,
    nx: usize,
    ny: usize,
    x0: f64,
    radius: f64,
) -> Vec<Record> {
    let segments = 80 * ny / 9;
    let theta = |k: usize| PI * k as f64 / segments as f64;
    let tau = |k: usize| [-theta(k).sin(), theta(k).cos()];
    let dx = channel.length / nx as f64;
    let mut out = Vec::new();
    for shape in [|t: f64| (2.0 * t).sin(), |t: f64| t.sin()] {
        let c = loaded_half_circle(
            x0,
            radius,
            segments,
            |t| [-t.sin(), t.cos()],
            |t| AMPLITUDE * shape(t),
        );
        let points = c.points.clone();
        let (ib, sharp) = both(flow, &points, &c.forces, &c.ring, c.line_load);
        for k in 1..segments {
            let s = shape(theta(k));
            if s.abs() < 0.2 {
                continue;
            }
            let t = tau(k);
            let along = |u: [f64; 2]| t[0] * u[0] + t[1] * u[1];
            let dy = channel.height(points[k][0]) / ny as f64;
            let (c, sn) = (theta(k).cos(), theta(k).sin());
            let q = (c * dx).hypot(sn * dy) * AMPLITUDE * s / VISCOSITY;
            out.push((c, sn, q, along(ib[k]) - along(sharp[k])));
        }
    }
    out
}

/// The least-squares `(a, b, d)` and the RMS of the residual over that of the one-`c` fit.
fn fit(records: &[Record]) -> ([f64; 3], f64, f64) {
    let (mut m, mut r) = ([[0.0; 3]; 3], [0.0; 3]);
    let (mut eq, mut qq) = (0.0, 0.0);
    for &(nx, ny, q, e) in records {
        let row = [nx.powi(4) * q, ny.powi(4) * q, 2.0 * nx * nx * ny * ny * q];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
            r[i] -= row[i] * e;
        }
        eq += -e * q;
        qq += q * q;
    }
    let abd = solve3(m, r);
    let c = eq / qq;
    let (mut r0, mut r1) = (0.0, 0.0);
    for &(nx, ny, q, e) in records {
        let model =
            (abd[0] * nx.powi(4) + abd[1] * ny.powi(4) + 2.0 * abd[2] * nx * nx * ny * ny) * q;
        r0 += (-e - c * q).powi(2);
        r1 += (-e - model).powi(2);
    }
    ([abd[0], abd[1], abd[2]], c, (r1 / r0).sqrt())
}

/// `m x = r` by Cramer's rule (the normal equations of three unknowns).
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> [f64; 3] {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    let mut x = [0.0; 3];
    for (j, xj) in x.iter_mut().enumerate() {
        let mut a = m;
        for i in 0..3 {
            a[i][j] = r[i];
        }
        *xj = det(a) / d;
    }
    x
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let spline = match args.iter().position(|a| a == "--spline") {
        None => Some(StreamSpline::Interpolating),
        Some(i) => args.get(i + 1).and_then(|v| StreamSpline::from_name(v)),
    }
    .unwrap_or_else(|| {
        eprintln!("error: --spline takes \"interpolating\" or \"quasi-interpolating\"");
        std::process::exit(2)
    });
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let (x0, radius) = (0.75e-3, 0.2e-3);
    println!(
        "k, ny, Δx/Δy: a (normal along x), b (along y), d (mixed); one-c fit; rms residual ratio"
    );
    for k in [18, 12, 10, 9, 8, 6, 5, 4, 3] {
        for ny in [18, 36] {
            let nx = k * ny;
            let mut flow = steady_flow_with(&channel, nx, ny, spline);
            let dx = channel.length / nx as f64;
            let dy = channel.height(x0) / ny as f64;
            let mut all = Vec::new();
            let mut per_position = Vec::new();
            for j in 0..4 {
                let shift_x = ((3 * j) % 4) as f64 / 4.0 * dx;
                let shift_r = j as f64 / 4.0 * dy;
                let r = records(&mut flow, &channel, nx, ny, x0 + shift_x, radius + shift_r);
                per_position.push(fit(&r).1);
                all.extend(r);
            }
            let (abd, c, ratio) = fit(&all);
            println!(
                "{k} {ny} {:.3}: a = {:.4}, b = {:.4}, d = {:.4}; c = {c:.4}; {ratio:.2}; c per position {:.4} {:.4} {:.4} {:.4}",
                dx / dy,
                abd[0],
                abd[1],
                abd[2],
                per_position[0],
                per_position[1],
                per_position[2],
                per_position[3]
            );
        }
    }
}
