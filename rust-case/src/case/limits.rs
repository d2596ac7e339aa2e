//! What a case costs, estimated from its keys before anything is allocated, and the cases that
//! cannot run at all: refused with the key named (exit 2) instead of exhausting the memory,
//! running for ever, or computing with infinities.
//!
//! The estimates ([`Estimate`]) are deliberately simple and documented:
//!
//! - unknowns of the fluid: `2(2nx+1)(2ny+1)` velocity + `3·nx·ny` pressure (Q2–P1disc);
//! - the sparse `LDLᵀ` factor: measured 5.69 M entries for the paper mesh (6561 cells, 73 253
//!   unknowns) and 25.6 M for 486×54 (26 244 cells): about `870·cells·(1 + 0.19·log₂(cells/6561))`
//!   entries of 8 bytes (nested-dissection fill grows like `N log N`), the factor of the
//!   semi-implicit LU (`inertia = "full"`) twice that; the memory is the factor, its
//!   symbolic part and the matrix, about 2.5× the factor's bytes;
//! - IQN-IMVJ's inverse Jacobian: `(2N)²` doubles for N membrane points;
//! - steps `⌈end/dt⌉`; a step costs about 2.5 back-solves (the coupling iterations), each
//!   reading the factor twice at the ~5 GB/s seen on this project's 2-core machine.
//!
//! Refused ([`check`]): a mesh over [`MAX_CELLS`] cells or whose estimated memory exceeds the
//! machine's (`/proc/meminfo`), more than [`MAX_STEPS`] steps, more than [`MAX_POINTS`]
//! membrane points or an IMVJ matrix over a quarter of the memory, a mean inflow that
//! crosses the channel within one step, and a derived quantity that is not finite.

use super::display::show;
use super::{Capsule, Case, CouplingScheme, Inertia};

/// The most cells a case may have (the Rust fluid would need ~40 GB of factor beyond).
pub const MAX_CELLS: usize = 4_000_000;
/// The most time steps of a run.
pub const MAX_STEPS: f64 = 1.0e8;
/// The most membrane points.
pub const MAX_POINTS: usize = 20_000;

/// Bytes per second read by a back-solve (both triangular passes), measured order.
const BACK_SOLVE_BYTES_PER_S: f64 = 5.0e9;

/// The estimated size and cost of a case.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Estimate {
    pub cells: usize,
    pub unknowns: usize,
    /// Entries of the fluid's factorisation.
    pub factor_entries: f64,
    /// The fluid's memory (factor, symbolic part, matrix), bytes.
    pub fluid_bytes: f64,
    /// IQN-IMVJ's matrix, bytes (0 for the other schemes or without a capsule).
    pub coupling_bytes: f64,
    pub steps: f64,
    /// Wall time of the time loop, s (order of magnitude).
    pub seconds: f64,
}

impl Estimate {
    pub fn of(case: &Case) -> Estimate {
        estimate(
            case.mesh.nx,
            case.resolved_domain().0.rows(case.mesh.ny),
            case,
            case.time.end / case.time.dt,
        )
    }
}

fn estimate(nx: usize, ny: usize, case: &Case, steps: f64) -> Estimate {
    let cells = nx.saturating_mul(ny);
    let unknowns = 2 * (2 * nx + 1) * (2 * ny + 1) + 3 * cells;
    let growth = 1.0 + 0.19 * (cells as f64 / 6561.0).max(1.0).log2();
    let lu = if case.fluid.inertia == Inertia::Full {
        2.0
    } else {
        1.0
    };
    let factor_entries = 870.0 * cells as f64 * growth * lu;
    let fluid_bytes = 2.5 * 8.0 * factor_entries;
    let points: usize = case.capsules.iter().map(|c| c.points).sum();
    let coupling_bytes = match (case.coupling.scheme, points) {
        (CouplingScheme::IqnImvj, n) if n > 0 => 8.0 * (2.0 * n as f64).powi(2),
        _ => 0.0,
    };
    let solve = 2.0 * 8.0 * factor_entries / BACK_SOLVE_BYTES_PER_S;
    let per_step = if points > 0 { 2.5 * solve } else { 0.0 };
    Estimate {
        cells,
        unknowns,
        factor_entries,
        fluid_bytes,
        coupling_bytes,
        steps,
        seconds: per_step * steps,
    }
}

/// The machine's memory in bytes (`MemTotal` of `/proc/meminfo`), if it can be read.
pub fn machine_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// `1.2 GB`, `340 MB`.
pub fn bytes(b: f64) -> String {
    if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", b / 1e6)
    }
}

/// A refusal: the key, its value as written, and what was expected.
pub struct Refusal {
    pub key: String,
    pub value: String,
    pub expected: String,
}

fn refuse(key: impl Into<String>, value: impl ToString, expected: String) -> Result<(), Refusal> {
    Err(Refusal {
        key: key.into(),
        value: value.to_string(),
        expected,
    })
}

/// Refuse a case that cannot run (module doc); `memory`: the machine's, if known.
pub fn check(case: &Case, memory: Option<f64>) -> Result<(), Refusal> {
    let (nx, ny) = (case.mesh.nx, case.mesh.ny);
    let rows = case.resolved_domain().0.rows(ny);
    let cells = nx.saturating_mul(rows);
    let mesh_key = if nx >= ny { "mesh.nx" } else { "mesh.ny" };
    let mesh_value = if nx >= ny { nx } else { ny };
    if cells > MAX_CELLS {
        return refuse(
            mesh_key,
            mesh_value,
            format!(
                "a mesh of at most {MAX_CELLS} cells (mesh.nx × mesh.ny = {nx} × {ny}, {rows} \
                 rows across: {cells} cells)"
            ),
        );
    }
    let steps = case.time.end / case.time.dt;
    if !(steps <= MAX_STEPS) {
        // An absurd dt, or else an absurd end.
        let (key, value) = if case.time.dt < 1e-9 {
            ("time.dt", show(case.time.dt))
        } else {
            ("time.end", show(case.time.end))
        };
        return refuse(
            key,
            value,
            format!(
                "time.end / time.dt at most {MAX_STEPS:e} steps (time.end = {} s, time.dt = {} \
                 s: {steps:.3e} steps)",
                show(case.time.end),
                show(case.time.dt)
            ),
        );
    }
    let e = estimate(nx, rows, case, steps);
    if let Some(memory) = memory {
        if e.fluid_bytes > memory {
            return refuse(
                mesh_key,
                mesh_value,
                format!(
                    "a mesh whose fluid fits in this machine's memory ({}): {nx} × {ny} cells \
                     need about {}",
                    bytes(memory),
                    bytes(e.fluid_bytes)
                ),
            );
        }
    }
    let one = case.capsules.len() == 1;
    let points_key = |k: usize| {
        if one {
            "capsule.points".to_string()
        } else {
            format!("{}.points", super::capsules::prefix(k))
        }
    };
    for (k, c) in case.capsules.iter().enumerate() {
        if c.points > MAX_POINTS {
            return refuse(
                points_key(k),
                c.points,
                format!("at most {MAX_POINTS} membrane points"),
            );
        }
        finite_capsule(c)?;
    }
    if let (Some(memory), Some(last)) = (memory, case.capsules.len().checked_sub(1)) {
        if e.coupling_bytes > 0.25 * memory {
            return refuse(
                points_key(last),
                case.capsules[last].points,
                format!(
                    "fewer points with coupling.scheme = \"iqn-imvj\", whose (2N)² matrix \
                     (N = {}, the points of all the capsules) would need {} of this \
                     machine's {} (or another scheme)",
                    case.capsules.iter().map(|c| c.points).sum::<usize>(),
                    bytes(e.coupling_bytes),
                    bytes(memory)
                ),
            );
        }
    }
    let crossing = case.flow.mean_velocity * case.time.dt;
    if crossing > case.channel.length {
        return refuse(
            "time.dt",
            show(case.time.dt),
            format!(
                "a step in which the mean inflow V̄ = {:e} m/s (from flow.reynolds or \
                 flow.mean_velocity, fluid.viscosity, fluid.density, channel.hs) moves less \
                 than the channel length L = {} m (it moves {crossing:e} m)",
                case.flow.mean_velocity,
                show(case.channel.length)
            ),
        );
    }
    let derived = [
        (
            "flow.reynolds",
            "the mean inlet velocity V̄",
            case.flow.mean_velocity,
        ),
        (
            "flow.mean_velocity",
            "the Reynolds number",
            case.flow.reynolds,
        ),
    ];
    for (key, what, v) in derived {
        if !v.is_finite() || v <= 0.0 {
            return refuse(
                key,
                "(as given)",
                format!("values for which {what} is finite and > 0 (it is {v:e})"),
            );
        }
    }
    Ok(())
}

/// The capsule's derived quantities must be finite (a viscosity of 1e300 makes `G_s` and
/// with it `T0·h/a` infinite).
fn finite_capsule(c: &Capsule) -> Result<(), Refusal> {
    let derived = [
        ("the shear modulus G_s", c.shear_modulus, true),
        ("Young's modulus E", c.youngs_modulus, true),
        ("the pre-stress T0", c.pre_stress, false),
        ("the line stiffness K", c.line_stiffness, true),
        ("the radius a", c.radius, true),
    ];
    for (what, v, positive) in derived {
        if !(v.is_finite() && (v > 0.0 || !positive && v == 0.0)) {
            return refuse(
                "capsule.capillary_number",
                "(with the fluid's viscosity and the flow rate)",
                format!("values for which {what} is finite and > 0 (it is {v:e})"),
            );
        }
    }
    Ok(())
}
