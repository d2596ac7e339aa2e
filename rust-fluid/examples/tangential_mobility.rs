//! The calibration of the kink correction (capsule-coupling's `kink` module,
//! `coupling.kink_correction = "local"`): the first-order error of the membrane velocity under
//! a tangential load, node by node, in units of `h_n·f_τ/μ`.
//!
//! The setting is `interface_order.rs`'s: a fixed half circle (R = 0.2 mm) in the seed channel,
//! steady Stokes, the smooth tangential load `f_τ = A sin 2θ`, the stream-function transfer,
//! meshes ny = 9, 18, 36, 72 with nx = 9·ny. The reference is the kink-corrected solve on the
//! finest level (the kink taken out of the unknown exactly, order 3–4; docs/STUDIES.md §3): it
//! is independent of the local correction being calibrated and of every coupled run.
//!
//! For every coarse node (away from the load's zeros, |sin 2θ| ≥ 0.2) it takes the tangential
//! error `e = (U − U_ref)·τ` and `q = h_n f_τ/μ`, `h_n = √((n_x Δx)² + (n_y Δy)²)`,
//! `Δx = L/nx`, `Δy = H(x)/ny`, and prints per level the least-squares coefficient
//! `c = −Σ e q / Σ q²`, the mean and the spread of `−e/q`, and the normal error's size beside
//! the tangential one. A coefficient the same on every level is a first-order term local to the
//! transfer; `--csv` prints the nodes instead (level, θ, x, y, Δx, Δy, f/μ, U_ref·τ, e, e_n).
//!
//! `cargo run --release -p capsule-fluid --example tangential_mobility` (about 2 minutes);
//! `-- --nx-per-ny 4` runs the coarse levels on cells 2.25 times as wide as tall, the throat's
//! shape (H0/Hs = 0.43 on the paper's 9·ny), to see whether `c h_n` holds on flat cells;
//! `-- --spline quasi-interpolating` measures the quasi-interpolating spline's `c`
//! (`kink::QUASI_ASPECT_CALIBRATION`; the reference stays the interpolating spline's).

#[path = "interface_order.rs"]
#[allow(dead_code)]
mod interface_order;
use capsule_case::case::{Sampling, Spreading, StreamSpline};
use capsule_case::Channel;
use interface_order::{load_velocity, load_velocity_on, Load, COARSE_SEGMENTS};
use std::f64::consts::PI;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let csv = args.iter().any(|a| a == "--csv");
    // `--nx-per-ny N`: the coarse levels on nx = N·ny (the reference stays on 9·ny: it is
    // the mesh's limit, whatever the cells' shape).
    let nx_per_ny = match args.iter().position(|a| a == "--nx-per-ny") {
        None => 9,
        Some(i) => match args.get(i + 1).and_then(|v| v.parse::<usize>().ok()) {
            Some(n) if n >= 1 => n,
            _ => {
                eprintln!("error: --nx-per-ny takes a whole number of cells per ny (e.g. 4)");
                std::process::exit(2);
            }
        },
    };
    let spline = match args.iter().position(|a| a == "--spline") {
        None => Some(StreamSpline::Interpolating),
        Some(i) => args.get(i + 1).and_then(|v| StreamSpline::from_name(v)),
    }
    .unwrap_or_else(|| {
        eprintln!("error: --spline takes \"interpolating\" or \"quasi-interpolating\"");
        std::process::exit(2)
    });
    let channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);
    let (s, a) = (Sampling::StreamFunction, Spreading::Adjoint);
    let reference = load_velocity(s, a, Load::TangentialCorrected, 3);
    let tangential = |u: &[f64; 2], th: f64| -th.sin() * u[0] + th.cos() * u[1];
    let normal = |u: &[f64; 2], th: f64| th.cos() * u[0] + th.sin() * u[1];
    let mut all = Vec::new();
    if !csv {
        println!("level ny: least-squares c, mean c ± std, min..max; max |e_n| / max |e_t|");
    }
    for level in 0..4usize {
        let u = load_velocity_on(s, spline, a, Load::Tangential, level, nx_per_ny);
        let ny = 9usize << level;
        let (mut eq, mut qq, mut ratios) = (0.0, 0.0, Vec::new());
        let (mut et_max, mut en_max) = (0.0_f64, 0.0_f64);
        for k in 1..COARSE_SEGMENTS {
            let th = PI * k as f64 / COARSE_SEGMENTS as f64;
            let (x, y) = (0.75e-3 + 0.2e-3 * th.cos(), 0.2e-3 * th.sin());
            let hx = 4.5e-3 / (nx_per_ny * ny) as f64;
            let hy = channel.height(x) / ny as f64;
            // The load's A over the fluid's μ: both 1e-3 in interface_order.rs.
            let f_over_mu = (2.0 * th).sin();
            let et = tangential(&u[k], th) - tangential(&reference[k], th);
            let en = normal(&u[k], th) - normal(&reference[k], th);
            (et_max, en_max) = (et_max.max(et.abs()), en_max.max(en.abs()));
            if csv {
                println!(
                    "{level},{th:.6},{x:.9e},{y:.9e},{hx:.9e},{hy:.9e},{f_over_mu:.9e},{:.9e},{et:.9e},{en:.9e}",
                    tangential(&reference[k], th)
                );
            }
            if f_over_mu.abs() < 0.2 {
                continue;
            }
            let q = (th.cos() * hx).hypot(th.sin() * hy) * f_over_mu;
            eq += et * q;
            qq += q * q;
            ratios.push(-et / q);
        }
        let n = ratios.len() as f64;
        let mean = ratios.iter().sum::<f64>() / n;
        let std = (ratios.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt();
        let lo = ratios.iter().cloned().fold(f64::MAX, f64::min);
        let hi = ratios.iter().cloned().fold(f64::MIN, f64::max);
        if !csv {
            println!(
                "{level} {ny}: c = {:.4}, mean {mean:.4} ± {std:.4}, {lo:.4}..{hi:.4}; {:.3}",
                -eq / qq,
                en_max / et_max
            );
        }
        all.push(-eq / qq);
    }
    if !csv {
        println!(
            "the two finest levels' mean: c = {:.4} (capsule-coupling's kink::COEFFICIENT)",
            0.5 * (all[2] + all[3])
        );
    }
}
