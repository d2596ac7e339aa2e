//! The resolved case: what `capsule check CASE --json` prints and what the FEniCSx fluid is
//! configured with (protocol/README.md, `configure.case`). It is the validated [`Case`] (the
//! keys of docs/CASE_FORMAT.md, every default filled in, SI units) plus `derived` (the
//! derived parameters of docs/PHYSICS.md §2, the explicit-membrane stability estimate, the
//! resolved inertia and the resolved domain) and `warnings`, under a [`SCHEMA_VERSION`].
//!
//! Rust owns the case: a reader in another language (`fenicsx_fluid.case`) takes these
//! values as they are and refuses a JSON of another schema version, instead of validating
//! or deriving anything itself.

use super::{
    approx, capsules, distance_to_wall, show, significant, Case, ContactModel, CouplingScheme,
    Discretisation, Inertia, MembraneLaw, Sampling, StreamSpline,
};
use crate::channel::{Domain, Profile};
use serde::Serialize;

/// The version of the JSON layout of [`Resolved`]: bumped whenever a key is added, removed,
/// renamed, re-typed or changes its unit or meaning (docs/CASE_FORMAT.md "The resolved
/// case as JSON").
pub const SCHEMA_VERSION: u32 = 6;

/// Below this many cells across, `capsule check` warns of the quasi-interpolating spline:
/// measured worse than the interpolating one on ny = 9, better on every ny from 13 to 56
/// (docs/STUDIES.md §3, "The smoothing spline, landed").
pub const QUASI_MIN_NY: usize = 13;

/// What `capsule check --json` prints.
#[derive(Debug, Serialize)]
pub struct Resolved<'a> {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    #[serde(flatten)]
    pub case: &'a Case,
    pub derived: Derived,
    pub warnings: Vec<String>,
}

/// Derived parameters that are not fields of [`Case`] already (SI units).
#[derive(Debug, Serialize)]
pub struct Derived {
    /// `β = H0/Hs`.
    pub beta: f64,
    pub nodes: usize,
    pub cells: usize,
    /// Smallest and largest cell size (m), `QuadMesh::cell_size_range`.
    pub cell_size_m: [f64; 2],
    /// Time steps to `time.end`.
    pub steps: usize,
    /// `ρHs²/μ` (s).
    pub viscous_time_s: f64,
    /// `L/V̄` (s).
    pub transit_time_s: f64,
    /// Lubrication estimate of the single-phase inlet pressure (Pa), a sanity check.
    pub lubrication_pressure_pa: f64,
    pub inertia: Inertia,
    pub inertia_reason: String,
    /// The simulated domain, `"half"` or `"full"` (`channel.domain` resolved).
    pub domain: Domain,
    pub domain_reason: String,
    /// One per capsule of `capsules`, in the same order.
    pub capsules: Vec<CapsuleDerived>,
}

/// Derived parameters of the capsule (SI units).
#[derive(Debug, Serialize)]
pub struct CapsuleDerived {
    /// The law's line modulus at small strain, `h·dT/dλ(1)` (N/m): `K` for Hooke, `4G_s` for
    /// neo-Hooke, `2G_s(1+C)` for Skalak.
    pub small_strain_line_stiffness_n_per_m: f64,
    /// The law's tangent line modulus at the initial stretch `1+α`, `h·dT/dλ(1+α)` (N/m): the
    /// `K` of the explicit estimate.
    pub tangent_line_stiffness_n_per_m: f64,
    /// `T0·h` (N/m).
    pub pre_tension_n_per_m: f64,
    /// `T0·h/a` (Pa).
    pub laplace_pressure_pa: f64,
    /// `μa/G_s` (s).
    pub membrane_time_s: f64,
    /// Spacing of the Lagrangian points on the initial half circle, `πa/(points−1)` (m).
    pub point_spacing_m: f64,
    /// Distance from the capsule to the wall at t = 0, `d − a` (m).
    pub wall_clearance_m: f64,
    /// `centre_x − a` (m).
    pub inlet_clearance_m: f64,
    /// The gap between this capsule's initial circle and the nearest other capsule's (m);
    /// null for a lone capsule.
    pub capsule_clearance_m: Option<f64>,
    /// `(8/π)·μ·Δx/K` (with a bending modulus `8μ/(K k + κ k³)`, `k = π/Δx`) for the
    /// smallest and the largest cell (s), `K` the tangent line modulus.
    pub explicit_stability_dt_s: [f64; 2],
    /// Where `time.dt` is against that range: `"below"`, `"within"` or `"above"`.
    pub dt_against_explicit_estimate: &'static str,
}

impl<'a> Resolved<'a> {
    pub fn new(case: &'a Case) -> Self {
        let mesh = case.quad_mesh();
        let (dx_min, dx_max) = mesh.cell_size_range();
        let (inertia, inertia_reason) = case.resolved_inertia();
        let (domain, domain_reason) = case.resolved_domain();
        let mut warnings = wall_warnings(case);
        warnings.extend(aspect_warning(case));
        let stiffest = case.capsules.iter().min_by(|a, b| {
            case.capsule_stability_dt(a)
                .0
                .total_cmp(&case.capsule_stability_dt(b).0)
        });
        let (lo, hi) = case.explicit_stability_dt();
        let dt = case.time.dt;
        let position = if dt > hi {
            "above"
        } else if dt > lo {
            "within"
        } else {
            "below"
        };
        if let (Some(c), true) = (stiffest, dt > lo) {
            let scheme = case.coupling.scheme;
            let consequence = if scheme == CouplingScheme::Explicit {
                "coupling.scheme = \"explicit\" will likely blow up: choose a strongly \
                 coupled scheme or a smaller dt"
                    .to_string()
            } else {
                format!(
                    "the strongly coupled scheme ({}) does not need it (docs/PHYSICS.md §6)",
                    CouplingScheme::name(scheme)
                )
            };
            let formula = if c.bending_modulus > 0.0 {
                "8μ/(K_t k + κk³), k = π/Δx,"
            } else if c.law != MembraneLaw::Hookean {
                "(8/π)μΔx/K_t"
            } else {
                "(8/π)μΔx/K"
            };
            warnings.push(format!(
                "dt = {} s is {} the explicit-membrane stability estimate \
                 {formula} = {} … {} s: {consequence}",
                show(dt),
                if position == "above" {
                    "above"
                } else {
                    "within"
                },
                significant(lo, 3),
                significant(hi, 3)
            ));
        }
        if !case.capsules.is_empty()
            && case.coupling.sampling == Sampling::StreamFunction
            && case.fluid.discretisation != Discretisation::Q2P1disc
        {
            warnings.push(format!(
                "coupling.sampling = \"stream-function\" with fluid.discretisation = \"{}\": \
                 the stream function is the discrete velocity's only when every cell \
                 conserves mass (q2-p1disc); with this element the membrane's velocity has a \
                 spurious normal component at the wall and the peak can be far off on \
                 coarse meshes (docs/STUDIES.md §5): prefer sampling = \"basis\"",
                case.fluid.discretisation.name()
            ));
        }
        if !case.capsules.is_empty()
            && case.coupling.sampling == Sampling::StreamFunction
            && case.coupling.stream_spline == StreamSpline::QuasiInterpolating
            && case.mesh.ny < QUASI_MIN_NY
        {
            warnings.push(format!(
                "coupling.stream_spline = \"quasi-interpolating\" on mesh.ny = {} (< {QUASI_MIN_NY} \
                 cells across): its kernel spans four cells, and on 81×9 its peak ΔP was 2–4 \
                 times further from the sharp reference than the interpolating spline's; from \
                 {QUASI_MIN_NY} cells across on it was closer (docs/STUDIES.md §3, \"The \
                 smoothing spline, landed\"): prefer stream_spline = \"interpolating\" here",
                case.mesh.ny
            ));
        }
        let one = case.capsules.len() == 1;
        let name = |k: usize| {
            if one {
                "capsule".to_string()
            } else {
                capsules::prefix(k)
            }
        };
        let mut capsule_derived = Vec::new();
        for (k, c) in case.capsules.iter().enumerate() {
            let (lo, hi) = case.capsule_stability_dt(c);
            let spacing = std::f64::consts::PI * c.radius / (c.points - 1) as f64;
            if spacing > dx_max {
                warnings.push(format!(
                    "the Lagrangian points of {} are {} µm apart, more than the largest cell \
                     ({} µm): the fluid may leak through the membrane; use more \
                     `{}.points`",
                    name(k),
                    significant(spacing * 1e6, 3),
                    significant(dx_max * 1e6, 3),
                    name(k)
                ));
            }
            if let Some(contact) = case.contact.filter(|ct| ct.model != ContactModel::None) {
                if spacing > contact.range {
                    warnings.push(format!(
                        "the Lagrangian points of {} are {} µm apart, more than the contact \
                         range `contact.range` ({} µm): a node of another membrane can pass \
                         between two of its nodes unrepelled (the crossing check then stops \
                         the run); use more `{}.points` or a longer range",
                        name(k),
                        significant(spacing * 1e6, 3),
                        significant(contact.range * 1e6, 3),
                        name(k)
                    ));
                }
            }
            let gap = case
                .capsules
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != k)
                .map(|(_, o)| capsules::circle_gap(c, o))
                .reduce(f64::min);
            if let (Some(g), Some(contact)) = (gap, case.contact) {
                if g < contact.range && contact.model != ContactModel::None && k > 0 {
                    warnings.push(format!(
                        "{} starts {} µm from another capsule, within the contact range ({} \
                         µm): they repel from t = 0",
                        name(k),
                        significant(g * 1e6, 3),
                        significant(contact.range * 1e6, 3)
                    ));
                }
            }
            let (distance, _) = distance_to_wall(&case.channel, c.centre_x, c.centre_y);
            capsule_derived.push(CapsuleDerived {
                small_strain_line_stiffness_n_per_m: c.small_strain_line_stiffness(),
                tangent_line_stiffness_n_per_m: c.tangent_line_stiffness(),
                pre_tension_n_per_m: c.pre_tension(),
                laplace_pressure_pa: c.laplace_pressure(),
                membrane_time_s: case.fluid.viscosity * c.radius / c.shear_modulus,
                point_spacing_m: spacing,
                wall_clearance_m: distance - c.radius,
                inlet_clearance_m: c.centre_x - c.radius,
                capsule_clearance_m: gap,
                explicit_stability_dt_s: [lo, hi],
                dt_against_explicit_estimate: if dt > hi {
                    "above"
                } else if dt > lo {
                    "within"
                } else {
                    "below"
                },
            });
        }
        let derived = Derived {
            beta: case.channel.beta(),
            nodes: mesh.nodes.len(),
            cells: mesh.cells.len(),
            cell_size_m: [dx_min, dx_max],
            steps: (case.time.end / case.time.dt - 1e-9).ceil() as usize,
            viscous_time_s: case.viscous_time(),
            transit_time_s: case.transit_time(),
            lubrication_pressure_pa: case
                .channel
                .lubrication_pressure_drop(case.fluid.viscosity, case.flow.mean_velocity),
            inertia,
            inertia_reason,
            domain,
            domain_reason,
            capsules: capsule_derived,
        };
        Resolved {
            schema_version: SCHEMA_VERSION,
            case,
            derived,
            warnings,
        }
    }

    /// As pretty JSON text (what `capsule check --json` prints, without the final newline).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a resolved case serialises")
    }
}

/// The widest cell in the throat against its height, `(L/nx)/(H0/ny)`, above which a case
/// with a capsule is warned: on the coarse Fig. 3 scene the peak ΔP is converged along the
/// channel at 2.3 (the paper's 243×27) and errs low beyond it, by more the finer ny is
/// (docs/STUDIES.md §3, "The error by direction": −0.27 % at 81×18, −0.74 % at 81×54), an
/// error that cancels part of the one across the channel and makes such meshes look accurate.
pub const MAX_THROAT_ASPECT: f64 = 3.0;

/// The aspect the cells in the throat should not exceed, advised in the warning.
const ADVISED_THROAT_ASPECT: f64 = 2.3;

fn aspect_warning(case: &Case) -> Option<String> {
    if case.capsules.is_empty() {
        return None;
    }
    let (nx, ny) = (case.mesh.nx, case.mesh.ny);
    let (dx, dy) = (case.channel.length / nx as f64, case.channel.h0 / ny as f64);
    let aspect = dx / dy;
    (aspect > MAX_THROAT_ASPECT).then(|| {
        let advised = (case.channel.length / (ADVISED_THROAT_ASPECT * dy)).ceil();
        format!(
            "mesh.nx = {nx} and mesh.ny = {ny} make the cells in the throat {} times wider \
             than high ({} µm × {} µm): the peak ΔP then errs low along the channel, by more \
             the finer ny is, and partly cancels its error across it (docs/STUDIES.md §3, \
             \"The error by direction\"); mesh.nx ≥ {advised} keeps them within {}",
            significant(aspect, 2),
            significant(dx * 1e6, 3),
            significant(dy * 1e6, 3),
            ADVISED_THROAT_ASPECT
        )
    })
}

/// What the mesh makes of the wall: a period of the cosine on fewer than 16 cells, or pores
/// meshed differently (`nx` not a multiple of `throats`); a table whose rows are closer than
/// the cells are wide is only sampled at the columns by the mesh.
fn wall_warnings(case: &Case) -> Vec<String> {
    let nx = case.mesh.nx;
    let mut out = Vec::new();
    match &case.channel.profile {
        Profile::Cosine { throats } if *throats > 1 => {
            let per = nx as f64 / *throats as f64;
            if per < 16.0 {
                out.push(format!(
                    "mesh.nx = {nx} gives {} cells a period of the wall ({throats} throats): \
                     the cosine is poorly resolved (16 or more advised)",
                    approx(per)
                ));
            }
            if !nx.is_multiple_of(*throats) {
                out.push(format!(
                    "mesh.nx = {nx} is not a multiple of channel.throats = {throats}: the pores \
                     are meshed differently (use {} or {})",
                    nx / throats * throats,
                    (nx / throats + 1) * throats
                ));
            }
        }
        Profile::Table(t) => {
            let dx = case.channel.length / nx as f64;
            let finest =
                t.x.windows(2)
                    .map(|w| w[1] - w[0])
                    .fold(f64::INFINITY, f64::min);
            if finest < 0.5 * dx {
                out.push(format!(
                    "the wall file's rows are as close as {} m, the cells {} m wide: the mesh \
                     follows the wall only at its columns (chords between them)",
                    show(finest),
                    show(dx)
                ));
            }
        }
        Profile::Cosine { .. } => {}
    }
    out
}

/// The resolved case as a fluid is configured with it (protocol/README.md
/// `configure.case`): [`Resolved::to_json`] with `source` made absolute, since the fluid and
/// a replay of a recording run in other working directories.
pub fn wire_json(case: &Case) -> String {
    let mut case = case.clone();
    if let Ok(abs) = std::path::absolute(&case.source) {
        case.source = abs;
    }
    Resolved::new(&case).to_json()
}
