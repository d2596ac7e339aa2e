//! `capsule check CASE [--json]`: validate a case and print its inputs and the derived
//! parameters of docs/PHYSICS.md §2 (V̄, G_s, E, K, a, a0, T0, T0·h, the Laplace jump T0·h/a, ...), the
//! explicit-membrane stability estimate, the resolved inertia and domain, as a table or as JSON.
//!
//! The JSON is the resolved case of `capsule_case::case::resolved` (its `schema_version`, the
//! validated case with every default filled in, SI units, `derived` and `warnings`): what the
//! FEniCSx fluid is configured with, and what the launcher reads `output.dir` from.

use capsule_case::case::resolved::Resolved;
use capsule_case::case::{
    approx, show, significant, Case, ContactModel, CouplingScheme, Inertia, KinkCorrection,
    MembraneLaw, Sampling,
};
use capsule_case::channel::Profile;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `capsule check`.
#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    /// The case file (TOML).
    pub case: PathBuf,
    /// Print the validated case, its derived parameters and warnings as JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn execute(args: &CheckArgs) -> anyhow::Result<()> {
    let case = Case::from_file(&args.case)?;
    let report = Resolved::new(&case);
    if args.json {
        super::print(&(report.to_json() + "\n"))
    } else {
        super::print(&report.table())
    }
}

/// The human-readable table of `capsule check` (without `--json`).
trait AsTable {
    fn table(&self) -> String;
}

impl AsTable for Resolved<'_> {
    fn table(&self) -> String {
        let (case, d) = (self.case, &self.derived);
        let mut t = Table::default();
        t.line(&format!(
            "case `{}` ({}): valid",
            case.name,
            case.source.display()
        ));

        let ch = &case.channel;
        t.section("channel");
        match &ch.profile {
            Profile::Cosine { throats } => t.text(
                "wall",
                "cosine",
                &if *throats == 1 {
                    "Eq. 1, one throat".to_string()
                } else {
                    format!(
                        "Eq. 1 repeated {throats} times: period ℓ = L/{throats} = {} mm",
                        significant(ch.period() * 1e3, 4)
                    )
                },
            ),
            Profile::Table(w) => t.text(
                "wall",
                "table",
                &format!(
                    "{} rows of {} (monotone cubic Hermite); throats at x = {} mm",
                    w.x.len(),
                    w.file.display(),
                    throat_list(&ch.throats())
                ),
            ),
        }
        t.row(
            "Hs",
            mm(ch.hs, None),
            "mm",
            "half height at the inlet, H(0)",
            m(ch.hs),
        );
        t.row(
            "H0",
            mm(ch.h0, None),
            "mm",
            "half height at the throat, min H",
            m(ch.h0),
        );
        t.row(
            "L",
            mm(ch.length, None),
            "mm",
            "channel length",
            m(ch.length),
        );
        t.row(
            "β",
            approx(d.beta),
            "",
            "constriction ratio H0/Hs",
            show(d.beta),
        );
        t.text("domain", &kebab(&d.domain), &d.domain_reason);

        t.section("mesh");
        t.text(
            "cells",
            &format!("{} × {}", case.mesh.nx, case.mesh.ny),
            &format!(
                "nx × ny (ny between the axis and the wall): {} nodes, {} cells",
                d.nodes, d.cells
            ),
        );
        t.row(
            "Δ",
            format!(
                "{} … {}",
                significant(d.cell_size_m[0] * 1e6, 4),
                significant(d.cell_size_m[1] * 1e6, 4)
            ),
            "µm",
            "cell sizes, L/nx and H0/ny … Hs/ny",
            format!("{} … {} m", show(d.cell_size_m[0]), show(d.cell_size_m[1])),
        );

        let fl = &case.fluid;
        t.section("fluid");
        t.row(
            "ρ",
            approx(fl.density),
            "kg/m³",
            "density",
            format!("{} kg/m³", show(fl.density)),
        );
        t.row(
            "μ",
            approx(fl.viscosity),
            "Pa·s",
            "viscosity",
            format!("{} Pa·s", show(fl.viscosity)),
        );
        t.text("discretisation", &kebab(&fl.discretisation), "");
        t.text("viscous form", &kebab(&fl.viscous_form), "");
        t.text(
            "inertia",
            &kebab(&d.inertia),
            &if fl.inertia == Inertia::Auto {
                d.inertia_reason.clone()
            } else {
                "as set in the case file".to_string()
            },
        );
        t.text("time scheme", &kebab(&fl.time_scheme), "");

        let flow = &case.flow;
        t.section("flow");
        t.row(
            "Re",
            approx(flow.reynolds),
            "",
            "Reynolds number ρV̄·2Hs/μ",
            show(flow.reynolds),
        );
        t.row(
            "V̄",
            significant(flow.mean_velocity, 2),
            "m/s",
            "mean inlet velocity Re·μ/(ρ·2Hs)",
            format!("{} m/s", show(flow.mean_velocity)),
        );
        t.text("initial", &kebab(&flow.initial), "state at t = 0");
        t.row(
            "ΔP_lub",
            significant(d.lubrication_pressure_pa, 4),
            "Pa",
            "lubrication estimate 3μq∫dx/H³ (single phase)",
            format!("{} Pa", show(d.lubrication_pressure_pa)),
        );

        let one = case.capsules.len() == 1;
        for (k, (c, cd)) in case.capsules.iter().zip(&d.capsules).enumerate() {
            if one {
                t.section("capsule");
            } else {
                t.section(&format!(
                    "capsule {} of {} ([[capsule]])",
                    k + 1,
                    case.capsules.len()
                ));
            }
            t.row(
                "ā",
                approx(c.radius_ratio),
                "",
                "radius ratio a/H0",
                show(c.radius_ratio),
            );
            t.row("a", mm(c.radius, Some(4)), "mm", "radius ā·H0", m(c.radius));
            t.row(
                "a0",
                mm(c.unstressed_radius, Some(4)),
                "mm",
                "unstressed radius a/(1+α)",
                m(c.unstressed_radius),
            );
            t.row(
                "α",
                approx(c.pre_inflation),
                "",
                "pre-inflation a/a0 − 1",
                show(c.pre_inflation),
            );
            t.row(
                "Ca_s",
                approx(c.capillary_number),
                "",
                "surface capillary number μV̄/G_s",
                show(c.capillary_number),
            );
            t.row(
                "G_s",
                significant(c.shear_modulus, 4),
                "N/m",
                "surface shear modulus μV̄/Ca_s",
                format!("{} N/m", show(c.shear_modulus)),
            );
            t.row(
                "E",
                significant(c.youngs_modulus, 2),
                "Pa",
                "Young's modulus 2(1+ν)G_s/h",
                format!("{} Pa", show(c.youngs_modulus)),
            );
            t.row(
                "ν",
                approx(c.poisson_ratio),
                "",
                "Poisson ratio",
                show(c.poisson_ratio),
            );
            t.row(
                "h",
                mm(c.thickness, None),
                "mm",
                "membrane thickness",
                m(c.thickness),
            );
            t.row(
                "K",
                significant(c.line_stiffness, 3),
                "N/m",
                "line stiffness Eh/(1−ν²)",
                format!("{} N/m", show(c.line_stiffness)),
            );
            let hookean = c.law == MembraneLaw::Hookean;
            t.text(
                "law",
                c.law.name(),
                match c.law {
                    MembraneLaw::Hookean => "T = E/(1−ν²)(λ−1), Eqs. 8–10 (docs/PHYSICS.md §3)",
                    MembraneLaw::NeoHookean => {
                        "T = (G_s/h)(λ − λ⁻³), line neo-Hooke (docs/PHYSICS.md §3)"
                    }
                    MembraneLaw::Skalak => {
                        "T = (G_s/h)(1+C)λ(λ²−1), line Skalak (docs/PHYSICS.md §3)"
                    }
                },
            );
            if c.law == MembraneLaw::Skalak {
                t.row(
                    "C",
                    approx(c.skalak_c),
                    "",
                    "Skalak's constant (area-dilation modulus G_s(1+2C))",
                    show(c.skalak_c),
                );
            }
            if !hookean {
                t.row(
                    "K_0",
                    significant(cd.small_strain_line_stiffness_n_per_m, 4),
                    "N/m",
                    &format!(
                        "the law's small-strain line modulus ({} K)",
                        significant(cd.small_strain_line_stiffness_n_per_m / c.line_stiffness, 4)
                    ),
                    format!("{} N/m", show(cd.small_strain_line_stiffness_n_per_m)),
                );
                t.row(
                    "K_t",
                    significant(cd.tangent_line_stiffness_n_per_m, 4),
                    "N/m",
                    "the law's tangent line modulus h·dT/dλ at λ = 1+α",
                    format!("{} N/m", show(cd.tangent_line_stiffness_n_per_m)),
                );
            }
            t.row(
                "T0",
                significant(c.pre_stress, 4),
                "Pa",
                if hookean {
                    "pre-stress αE/(1−ν²) (Eq. 10)"
                } else {
                    "pre-stress T(1+α) of the law"
                },
                format!("{} Pa", show(c.pre_stress)),
            );
            t.row(
                "T0·h",
                significant(cd.pre_tension_n_per_m, 4),
                "N/m",
                "pre-stress line tension",
                format!("{} N/m", show(cd.pre_tension_n_per_m)),
            );
            t.row(
                "T0·h/a",
                significant(cd.laplace_pressure_pa, 4),
                "Pa",
                "Laplace pressure jump at rest",
                format!("{} Pa", show(cd.laplace_pressure_pa)),
            );
            t.text(
                "points",
                &c.points.to_string(),
                &if case.resolved_domain().0 == capsule_case::channel::Domain::Full {
                    format!(
                        "on the half membrane, {} µm apart: the closed ring of the full channel \
                         has {} nodes at that spacing",
                        significant(cd.point_spacing_m * 1e6, 4),
                        2 * (c.points - 1)
                    )
                } else {
                    format!(
                        "on the half membrane, {} µm apart",
                        significant(cd.point_spacing_m * 1e6, 4)
                    )
                },
            );
            t.row(
                "x_c",
                mm(c.centre_x, Some(4)),
                "mm",
                "initial centre on the axis",
                m(c.centre_x),
            );
            t.row(
                "clear",
                format!(
                    "{} / {}",
                    significant(cd.inlet_clearance_m * 1e3, 3),
                    significant(cd.wall_clearance_m * 1e3, 3)
                ),
                "mm",
                "gap to the inlet / to the wall at t = 0",
                format!(
                    "{} / {} m",
                    show(cd.inlet_clearance_m),
                    show(cd.wall_clearance_m)
                ),
            );
            if c.bending_modulus > 0.0 {
                t.row(
                    "κ",
                    significant(c.bending_modulus, 4),
                    "N·m",
                    &format!(
                        "bending modulus; κ/(G_s a²) = {}",
                        significant(
                            c.bending_modulus / (c.shear_modulus * c.radius * c.radius),
                            3
                        )
                    ),
                    format!("{} N·m", show(c.bending_modulus)),
                );
            } else {
                t.text("κ", "0", "no bending energy");
            }
            if let Some(gap) = cd.capsule_clearance_m {
                t.row(
                    "clear_c",
                    significant(gap * 1e3, 3),
                    "mm",
                    "gap to the nearest other capsule at t = 0",
                    format!("{} m", show(gap)),
                );
            }
            t.text(
                "area correction",
                if c.area_correction { "on" } else { "off" },
                "",
            );
        }
        if let Some(ct) = &case.contact {
            t.section("contact (docs/PHYSICS.md §10)");
            t.text(
                "model",
                ct.model.name(),
                match ct.model {
                    ContactModel::Harmonic => {
                        "φ(r) = (k/2)(d − r)² for r < d between membranes and with the wall"
                    }
                    ContactModel::None => "no repulsion: only the crossing check",
                },
            );
            t.row(
                "d",
                mm(ct.range, Some(4)),
                "mm",
                "range (default: the smallest cell)",
                m(ct.range),
            );
            t.row(
                "k",
                significant(ct.strength, 4),
                "N/m²",
                &format!(
                    "strength: force k(d − r), {} N/m at r = 0 (default K_t/d)",
                    significant(ct.strength * ct.range, 4)
                ),
                format!("{} N/m²", show(ct.strength)),
            );
        }

        let time = &case.time;
        t.section("time");
        t.row("dt", approx(time.dt), "s", "time step", secs(time.dt));
        t.row(
            "end",
            approx(time.end),
            "s",
            &format!("end time: {} steps", d.steps),
            secs(time.end),
        );
        t.row(
            "t_ν",
            significant(d.viscous_time_s, 3),
            "s",
            "viscous time ρHs²/μ",
            secs(d.viscous_time_s),
        );
        if let Some(cd) = d
            .capsules
            .iter()
            .max_by(|a, b| a.membrane_time_s.total_cmp(&b.membrane_time_s))
        {
            t.row(
                "t_m",
                significant(cd.membrane_time_s, 3),
                "s",
                "membrane relaxation time μa/G_s",
                secs(cd.membrane_time_s),
            );
        }
        t.row(
            "L/V̄",
            significant(d.transit_time_s, 3),
            "s",
            "transit time",
            secs(d.transit_time_s),
        );
        if let Some((c, cd)) = case.capsules.iter().zip(&d.capsules).min_by(|a, b| {
            a.1.explicit_stability_dt_s[0].total_cmp(&b.1.explicit_stability_dt_s[0])
        }) {
            let [lo, hi] = cd.explicit_stability_dt_s;
            t.row(
                "dt_expl",
                format!("{} … {}", significant(lo, 3), significant(hi, 3)),
                "s",
                &format!(
                    "explicit estimate {}; dt is {} it",
                    match c {
                        c if c.bending_modulus > 0.0 => "8μ/(K_t k + κk³), k = π/Δx",
                        c if c.law != MembraneLaw::Hookean => "(8/π)μΔx/K_t",
                        _ => "(8/π)μΔx/K",
                    },
                    cd.dt_against_explicit_estimate
                ),
                format!("{} … {} s", show(lo), show(hi)),
            );
        }

        let co = &case.coupling;
        t.section("coupling (docs/PHYSICS.md §8)");
        if case.capsules.is_empty() {
            t.line("  not used: a single-phase case has no membrane to couple");
        }
        t.text(
            "scheme",
            CouplingScheme::name(co.scheme),
            &format!(
                "tolerance {}, ≤ {} iterations, relaxation {}, reuse {}, filter {}, \
                 ≤ {} retries",
                show(co.tolerance),
                co.max_iterations,
                show(co.relaxation),
                co.reuse,
                show(co.filter),
                co.max_retries
            ),
        );
        t.text(
            "transfer",
            &match co.sampling {
                Sampling::StreamFunction => format!(
                    "{} ({} spline) / {}",
                    co.sampling.name(),
                    co.stream_spline.name(),
                    co.spreading.name()
                ),
                Sampling::Basis => format!("{} / {}", co.sampling.name(), co.spreading.name()),
            },
            "membrane velocity (sampling) / forces into the fluid (spreading)",
        );
        t.text(
            "kink",
            co.kink_correction.name(),
            match co.kink_correction {
                KinkCorrection::None => "the tangential load's kink as the transfer smears it",
                KinkCorrection::Local => {
                    "local tangential self-mobility c·h_n·f_τ/μ added along the membrane"
                }
                KinkCorrection::Field => {
                    "the tangential load as a smooth body force in the membrane's frame \
                     (the Rust fluid only)"
                }
            },
        );

        let out = &case.output;
        t.section("output");
        t.text(
            "dir",
            &out.dir.display().to_string(),
            &format!(
                "fields every {}, membrane every {}, checkpoints every {} steps (0: never)",
                out.fields_every, out.snapshots_every, out.checkpoint_every
            ),
        );

        cost_section(&mut t, case);

        for w in &self.warnings {
            t.line("");
            t.line(&format!("warning: {w}"));
        }
        t.out
    }
}

/// What the run will cost, estimated from the keys before anything is allocated (the
/// estimate `capsule run` refuses a case by: `capsule_case::case::limits`).
fn cost_section(t: &mut Table, case: &Case) {
    use capsule_case::case::limits::{bytes, machine_memory, Estimate};
    let e = Estimate::of(case);
    t.section("cost (estimated from the keys, before anything is allocated)");
    t.text(
        "fluid",
        &format!("{} cells, {} unknowns", e.cells, e.unknowns),
        &format!(
            "LDLᵀ factor ≈ {:.1} M entries, memory ≈ {}",
            e.factor_entries / 1e6,
            bytes(e.fluid_bytes)
        ),
    );
    if e.coupling_bytes > 0.0 {
        t.text(
            "coupling",
            &bytes(e.coupling_bytes),
            "IQN-IMVJ's inverse Jacobian, (2N)² doubles",
        );
    }
    let memory = machine_memory().map_or("unknown".to_string(), bytes);
    t.text(
        "time loop",
        &format!("{:.0} steps", e.steps),
        &format!(
            "≈ {} of wall time with the Rust fluid (order of magnitude; machine memory {})",
            duration(e.seconds),
            memory
        ),
    );
}

/// `45 s`, `12 min`, `3.2 h`: an estimate's duration, rounded as it deserves.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// The case-file spelling of an enum value.
fn kebab(v: &impl Serialize) -> String {
    serde_json::to_value(v)
        .ok()
        .and_then(|j| j.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// A length in mm: to `digits` significant digits, or as given (6 digits, trimmed).
/// The throats' x in mm, at most eight of them.
fn throat_list(xs: &[f64]) -> String {
    if xs.is_empty() {
        return "none (no local minimum inside)".into();
    }
    let mut v: Vec<String> = xs.iter().take(8).map(|x| significant(x * 1e3, 4)).collect();
    if xs.len() > 8 {
        v.push(format!("… ({} in all)", xs.len()));
    }
    v.join(", ")
}

fn mm(v: f64, digits: Option<usize>) -> String {
    match digits {
        Some(n) => significant(v * 1e3, n),
        None => approx(v * 1e3),
    }
}

fn m(v: f64) -> String {
    format!("{} m", show(v))
}

fn secs(v: f64) -> String {
    format!("{} s", show(v))
}

/// Display width: combining marks (the bar of V̄) take no column.
fn width(s: &str) -> usize {
    s.chars()
        .filter(|c| !('\u{300}'..='\u{36f}').contains(c))
        .count()
}

/// `s` padded to `w` columns, with at least two spaces after it.
fn pad_right(s: &str, w: usize) -> String {
    format!("{s}{}", " ".repeat(w.saturating_sub(width(s)).max(2)))
}

fn pad_left(s: &str, w: usize) -> String {
    format!("{}{s}", " ".repeat(w.saturating_sub(width(s))))
}

/// Rows `symbol = value unit   description   (full precision)`.
#[derive(Default)]
struct Table {
    out: String,
}

impl Table {
    const SYMBOL: usize = 15;
    const LEFT: usize = 40;
    const WHAT: usize = 48;

    fn line(&mut self, s: &str) {
        self.out.push_str(s.trim_end());
        self.out.push('\n');
    }

    fn section(&mut self, title: &str) {
        self.line("");
        self.line(title);
    }

    fn row(&mut self, symbol: &str, value: String, unit: &str, what: &str, full: String) {
        let left = format!("{} = {value} {unit}", pad_left(symbol, Self::SYMBOL));
        let line = format!(
            "{}{}{full}",
            pad_right(left.trim_end(), Self::LEFT),
            pad_right(what, Self::WHAT)
        );
        self.line(&line);
    }

    fn text(&mut self, label: &str, value: &str, what: &str) {
        let left = format!("{} = {value}", pad_left(label, Self::SYMBOL));
        self.line(&format!("{}{what}", pad_right(&left, Self::LEFT)));
    }
}
