//! From what the user typed ([`CaseFile`]) to the validated [`Case`]: defaults, the
//! exactly-one-of rules, every range check of `docs/CASE_FORMAT.md` and the derived
//! quantities of the module doc of `case`. The first failing check is reported.

use super::clearance::distance_to_wall;
use super::display::{approx, show};
use super::error::{CaseError, CaseErrorKind};
use super::file::{CapsuleFile, CaseFile, CouplingFile, FlowFile, FluidFile, OutputFile};
use super::{
    Capsule, Case, Coupling, CouplingScheme, Discretisation, Flow, Fluid, Inertia, InitialFlow,
    KinkCorrection, MembraneLaw, MeshSpec, Output, Predictor, Sampling, Spreading, StreamSpline,
    Time, TimeScheme, ViscousForm,
};
use crate::channel::Channel;
use std::path::{Path, PathBuf};

mod channel;
use crate::channel::Domain;
use channel::channel;

/// The paper's channel (§3): Hs = 0.5 mm, H0 = 0.215 mm, L = 4.5 mm.
pub const PAPER_CHANNEL: Channel = Channel::cosine(0.5e-3, 0.215e-3, 4.5e-3, 1);

pub(super) struct Checker<'a> {
    path: &'a Path,
    text: &'a str,
}

pub(super) type Checked<T> = Result<T, CaseError>;

impl Checker<'_> {
    pub(super) fn invalid(
        &self,
        key: &str,
        value: String,
        expected: impl Into<String>,
    ) -> CaseError {
        CaseError::at_key(
            self.path,
            self.text,
            CaseErrorKind::Invalid {
                key: key.to_string(),
                value,
                expected: expected.into(),
            },
        )
    }

    /// A finite `v > 0`; `what` says what the value is (with its unit).
    fn positive(&self, key: &str, v: f64, what: &str) -> Checked<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(key, show(v), format!("{what} > 0")))
        }
    }

    /// A finite `v ≥ 0`.
    fn non_negative(&self, key: &str, v: f64, what: &str) -> Checked<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(key, show(v), format!("{what} ≥ 0")))
        }
    }

    /// An integer `n ≥ min`.
    fn count(&self, key: &str, n: i64, min: i64, what: &str) -> Checked<usize> {
        if n >= min {
            Ok(n as usize)
        } else {
            Err(self.invalid(key, n.to_string(), format!("{what}: an integer ≥ {min}")))
        }
    }

    /// Exactly one of two alternatives.
    fn exactly_one<T>(
        &self,
        first: (&str, Option<T>),
        second: (&str, Option<T>),
    ) -> Checked<Alternative<T>> {
        match (first.1, second.1) {
            (Some(a), None) => Ok(Alternative::First(a)),
            (None, Some(b)) => Ok(Alternative::Second(b)),
            (a, _) => Err(CaseError::at_key(
                self.path,
                self.text,
                CaseErrorKind::ExactlyOne {
                    first: first.0.to_string(),
                    second: second.0.to_string(),
                    both: a.is_some(),
                },
            )),
        }
    }
}

enum Alternative<T> {
    First(T),
    Second(T),
}

/// Validate `raw`, read from `path` whose text is `text` (for the line numbers of errors).
pub(super) fn validate(raw: CaseFile, path: &Path, text: &str) -> Checked<Case> {
    let c = Checker { path, text };
    let name = match raw.name {
        Some(n) => n,
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    if name.trim().is_empty() || name.contains(['/', '\\']) {
        return Err(c.invalid(
            "name",
            format!("{name:?}"),
            "a non-empty case name without path separators (it names the run directory)",
        ));
    }

    let channel = match &raw.channel {
        None => PAPER_CHANNEL.with_domain(Domain::Auto),
        Some(ch) => channel(&c, ch)?,
    };

    let mesh = MeshSpec {
        nx: c.count("mesh.nx", raw.mesh.nx, 1, "cells along x")?,
        ny: c.count("mesh.ny", raw.mesh.ny, 1, "cells across the half channel")?,
    };
    let fluid = fluid(&c, &raw.fluid)?;
    let flow = flow(&c, &raw.flow, &channel, &fluid)?;
    let capsules = super::capsules::capsules(&c, raw.capsule.as_ref(), &channel, &fluid, &flow)?;

    let dt = c.positive("time.dt", raw.time.dt, "a time step in s")?;
    let end = c.positive("time.end", raw.time.end, "an end time in s")?;
    if end < dt {
        return Err(c.invalid(
            "time.end",
            show(end),
            format!(
                "an end time of at least one time step (time.dt = {} s)",
                show(dt)
            ),
        ));
    }

    let coupling = coupling(&c, &raw.coupling, fluid.discretisation)?;
    stream_function_mesh(&c, &mesh, &coupling)?;
    let output = output(&c, &raw.output, &name)?;
    let case = Case {
        name,
        source: path.to_path_buf(),
        channel,
        mesh,
        fluid,
        flow,
        capsules,
        contact: None,
        time: Time { dt, end },
        coupling,
        output,
    };
    kink_field_scene(&c, &case)?;
    super::limits::check(&case, super::limits::machine_memory())
        .map_err(|r| c.invalid(&r.key, r.value, r.expected))?;
    // After the limits: the defaults need the mesh's smallest cell, and a mesh the limits
    // refuse must not be built.
    let (dx_min, _) = case.quad_mesh().cell_size_range();
    let invalid = |key: &str, value: String, expected: String| c.invalid(key, value, expected);
    let contact = super::contact::contact(&invalid, raw.contact.as_ref(), &case.capsules, dx_min)?;
    Ok(Case { contact, ..case })
}

fn fluid(c: &Checker, f: &FluidFile) -> Checked<Fluid> {
    Ok(Fluid {
        density: c.positive("fluid.density", f.density, "a density ρ in kg/m³")?,
        viscosity: c.positive("fluid.viscosity", f.viscosity, "a viscosity μ in Pa·s")?,
        discretisation: f.discretisation.unwrap_or(Discretisation::Q2P1disc),
        viscous_form: f.viscous_form.unwrap_or(ViscousForm::Gradient),
        inertia: f.inertia.unwrap_or(Inertia::Unsteady),
        time_scheme: f.time_scheme.unwrap_or(TimeScheme::Bdf1),
    })
}

/// `Re = ρ V̄ 2Hs/μ` from whichever of the two is given.
fn flow(c: &Checker, f: &FlowFile, channel: &Channel, fluid: &Fluid) -> Checked<Flow> {
    let scale = fluid.density * 2.0 * channel.hs / fluid.viscosity;
    let (reynolds, mean_velocity) = match c.exactly_one(
        ("flow.reynolds", f.reynolds),
        ("flow.mean_velocity", f.mean_velocity),
    )? {
        Alternative::First(re) => {
            let re = c.positive("flow.reynolds", re, "a Reynolds number Re = ρV̄·2Hs/μ")?;
            (re, re / scale)
        }
        Alternative::Second(v) => {
            let v = c.positive("flow.mean_velocity", v, "a mean inlet velocity V̄ in m/s")?;
            (v * scale, v)
        }
    };
    Ok(Flow {
        reynolds,
        mean_velocity,
        initial: f.initial.unwrap_or(InitialFlow::Rest),
    })
}

/// One capsule table; `prefix` names its keys in messages (`capsule` or `capsule[k]`).
pub(super) fn capsule(
    c: &Checker,
    prefix: &str,
    f: &CapsuleFile,
    channel: &Channel,
    fluid: &Fluid,
    flow: &Flow,
) -> Checked<Capsule> {
    let k = |key: &str| format!("{prefix}.{key}");
    let nu = f.poisson_ratio.unwrap_or(0.499);
    if !(nu > -1.0 && nu < 0.5) {
        return Err(c.invalid(
            &k("poisson_ratio"),
            show(nu),
            "a Poisson ratio ν in (−1, 0.5), the range of an isotropic elastic material \
             (positive shear and bulk moduli; 0.5 is the incompressible limit)",
        ));
    }
    let h = c.positive(
        &k("thickness"),
        f.thickness.unwrap_or(1.0e-5),
        "a membrane thickness h in m",
    )?;
    let alpha = c.non_negative(
        &k("pre_inflation"),
        f.pre_inflation.unwrap_or(0.1),
        "a pre-inflation α = a/a0 − 1",
    )?;
    let points = c.count(
        &k("points"),
        f.points.unwrap_or(238),
        8,
        "Lagrangian points on the half membrane",
    )?;

    let (radius_ratio, radius) = match c.exactly_one(
        (&k("radius_ratio"), f.radius_ratio),
        (&k("radius"), f.radius),
    )? {
        Alternative::First(r) => {
            let r = c.positive(&k("radius_ratio"), r, "a radius ratio ā = a/H0")?;
            (r, r * channel.h0)
        }
        Alternative::Second(a) => {
            let a = c.positive(&k("radius"), a, "a capsule radius a in m")?;
            (a / channel.h0, a)
        }
    };

    // G_s = E h/(2(1+ν)) and Ca_s = μV̄/G_s.
    let mu_v = fluid.viscosity * flow.mean_velocity;
    let (capillary_number, shear_modulus, youngs_modulus) = match c.exactly_one(
        (&k("capillary_number"), f.capillary_number),
        (&k("youngs_modulus"), f.youngs_modulus),
    )? {
        Alternative::First(ca) => {
            let ca = c.positive(
                &k("capillary_number"),
                ca,
                "a surface capillary number Ca_s = μV̄/G_s",
            )?;
            let gs = mu_v / ca;
            (ca, gs, 2.0 * (1.0 + nu) * gs / h)
        }
        Alternative::Second(e) => {
            let e = c.positive(&k("youngs_modulus"), e, "a Young's modulus E in Pa")?;
            let gs = e * h / (2.0 * (1.0 + nu));
            (mu_v / gs, gs, e)
        }
    };

    let centre_x = f.centre_x.unwrap_or(channel.period() / 6.0);
    let centre_note = if f.centre_x.is_some() {
        ""
    } else {
        " (the default, ℓ/6: a sixth of the first period of the wall)"
    };
    let centre_y = f.centre_y.unwrap_or(0.0);
    if !centre_y.is_finite() {
        return Err(c.invalid(
            &k("centre_y"),
            show(centre_y),
            "a finite position across the axis in m",
        ));
    }
    if centre_y != 0.0 && channel.domain == Domain::Half {
        return Err(c.invalid(
            &k("centre_y"),
            show(centre_y),
            "0 with `channel.domain = \"half\"`: the half channel 0 ≤ y ≤ H(x) holds a \
             capsule on the axis only (a half ring, mirror-symmetric about y = 0); a capsule \
             off the axis needs the full channel (`channel.domain = \"full\"` or \"auto\")",
        ));
    }
    let key = &k("centre_x");
    if !centre_x.is_finite() || centre_x - radius <= 0.0 {
        return Err(c.invalid(
            key,
            format!("{}{centre_note}", show(centre_x)),
            format!(
                "a capsule clear of the inlet at t = 0: centre_x − a > 0 with a = {} m",
                approx(radius)
            ),
        ));
    }
    if centre_x + radius >= channel.length {
        return Err(c.invalid(
            key,
            format!("{}{centre_note}", show(centre_x)),
            format!(
                "a capsule clear of the outlet at t = 0: centre_x + a < L = {} m with a = {} m",
                show(channel.length),
                approx(radius)
            ),
        ));
    }
    // Off the axis, first the vertical reach (on it, the distance below says it all, naming
    // `centre_x` as before the full channel).
    let h_centre = channel.height(centre_x);
    if centre_y != 0.0 && centre_y.abs() + radius >= h_centre {
        return Err(c.invalid(
            &k("centre_y"),
            show(centre_y),
            format!(
                "a capsule inside the channel at t = 0: |centre_y| + a < H(centre_x) = {} m \
                 (a = {} m; the walls are y = ±H(x))",
                approx(h_centre),
                approx(radius)
            ),
        ));
    }
    let (distance, at_x) = distance_to_wall(channel, centre_x, centre_y);
    if distance <= radius {
        let key_y = k("centre_y");
        return Err(c.invalid(
            if centre_y == 0.0 { key } else { &key_y },
            if centre_y == 0.0 {
                format!("{}{centre_note}", show(centre_x))
            } else {
                show(centre_y)
            },
            format!(
                "a capsule clear of the wall at t = 0: the distance from its centre \
                 ({}, {}) m to the nearer wall y = ±H(x) is {} m (nearest at x = {} m), not \
                 more than its radius a = {} m",
                approx(centre_x),
                approx(centre_y),
                approx(distance),
                approx(at_x),
                approx(radius)
            ),
        ));
    }

    let skalak_c = f.skalak_c.unwrap_or(1.0);
    if !(skalak_c.is_finite() && skalak_c > -0.5) {
        return Err(c.invalid(
            &k("skalak_c"),
            show(skalak_c),
            "Skalak's constant C > −1/2 (the area-dilation modulus G_s(1+2C) must be positive)",
        ));
    }
    let bending_modulus = c.non_negative(
        &k("bending_modulus"),
        f.bending_modulus.unwrap_or(0.0),
        "a bending modulus κ in N·m",
    )?;

    let stiffness = youngs_modulus / (1.0 - nu * nu);
    let law = f.law.unwrap_or(MembraneLaw::Hookean);
    // The paper's pre-stress is geometric (initial stretch 1+α) for every law: T0 = T(1+α).
    let pre_stress = match law {
        MembraneLaw::Hookean => alpha * stiffness,
        law => law.tension(1.0 + alpha, shear_modulus / h, stiffness, skalak_c),
    };
    Ok(Capsule {
        radius_ratio,
        radius,
        unstressed_radius: radius / (1.0 + alpha),
        capillary_number,
        shear_modulus,
        youngs_modulus,
        poisson_ratio: nu,
        thickness: h,
        pre_inflation: alpha,
        pre_stress,
        line_stiffness: stiffness * h,
        points,
        centre_x,
        centre_y,
        area_correction: f.area_correction.unwrap_or(false),
        law,
        skalak_c,
        bending_modulus,
    })
}

fn coupling(c: &Checker, f: &CouplingFile, discretisation: Discretisation) -> Checked<Coupling> {
    let relaxation = f.relaxation.unwrap_or(0.5);
    if !(relaxation > 0.0 && relaxation <= 1.0) {
        return Err(c.invalid(
            "coupling.relaxation",
            show(relaxation),
            "a relaxation factor in (0, 1]",
        ));
    }
    // The stream function needs an element whose cells conserve mass (Q2–P1disc).
    let sampling = f
        .sampling
        .unwrap_or(if discretisation == Discretisation::Q2P1disc {
            Sampling::StreamFunction
        } else {
            Sampling::Basis
        });
    let stream_spline = f.stream_spline.unwrap_or(StreamSpline::Interpolating);
    if stream_spline != StreamSpline::Interpolating && sampling != Sampling::StreamFunction {
        return Err(c.invalid(
            "coupling.stream_spline",
            format!("\"{}\"", stream_spline.name()),
            format!(
                "no stream_spline with sampling = \"{}\": the spline is the stream \
                 function's, used with sampling = \"stream-function\" only",
                sampling.name()
            ),
        ));
    }
    let spreading = f.spreading.unwrap_or(Spreading::Adjoint);
    let kink_correction = f.kink_correction.unwrap_or(KinkCorrection::None);
    if kink_correction != KinkCorrection::None
        && (sampling, spreading) != (Sampling::StreamFunction, Spreading::Adjoint)
    {
        return Err(c.invalid(
            "coupling.kink_correction",
            format!("\"{}\"", kink_correction.name()),
            format!(
                "\"none\" with sampling = \"{}\" and spreading = \"{}\": the kink \
                 corrections are built for sampling = \"stream-function\" with spreading = \
                 \"adjoint\" only",
                sampling.name(),
                spreading.name()
            ),
        ));
    }
    Ok(Coupling {
        scheme: f.scheme.unwrap_or(CouplingScheme::IqnImvj),
        tolerance: c.positive(
            "coupling.tolerance",
            f.tolerance.unwrap_or(1.0e-3),
            "a tolerance relative to the step's displacement",
        )?,
        max_iterations: c.count(
            "coupling.max_iterations",
            f.max_iterations.unwrap_or(50),
            1,
            "coupling iterations per step",
        )?,
        relaxation,
        reuse: c.count(
            "coupling.reuse",
            f.reuse.unwrap_or(8),
            0,
            "past steps reused by IQN-ILS",
        )?,
        filter: c.non_negative(
            "coupling.filter",
            f.filter.unwrap_or(1.0e-10),
            "a QR filter threshold",
        )?,
        max_retries: c.count(
            "coupling.max_retries",
            f.max_retries.unwrap_or(4),
            0,
            "dt halvings of a step that does not converge",
        )?,
        sampling,
        stream_spline,
        spreading,
        kink_correction,
        predictor: f.predictor.unwrap_or(Predictor::ConstantVelocity),
    })
}

/// The stream function's splines need nodes enough for their ends: the interpolating one's
/// not-a-knot ends along x four columns of vertices (nx ≥ 3), the quasi-interpolating one's
/// ghost rules three nodes each way (nx ≥ 2, ny ≥ 2).
fn stream_function_mesh(c: &Checker, mesh: &MeshSpec, coupling: &Coupling) -> Checked<()> {
    if coupling.sampling != Sampling::StreamFunction {
        return Ok(());
    }
    let (min_nx, min_ny) = match coupling.stream_spline {
        StreamSpline::Interpolating => (3, 1),
        StreamSpline::QuasiInterpolating => (2, 2),
    };
    for (key, value, min) in [("mesh.nx", mesh.nx, min_nx), ("mesh.ny", mesh.ny, min_ny)] {
        if value < min {
            return Err(c.invalid(
                key,
                value.to_string(),
                format!(
                    "at least {min} cells for the {} spline of sampling = \"stream-function\" \
                     (or sampling = \"basis\")",
                    coupling.stream_spline.name()
                ),
            ));
        }
    }
    Ok(())
}

fn output(c: &Checker, f: &OutputFile, name: &str) -> Checked<Output> {
    // Times after time.end are kept and never reached (a sweep may shorten the end of a
    // case that lists the instants of a figure).
    let mut fields_at = f.fields_at.clone().unwrap_or_default();
    if let Some(bad) = fields_at.iter().find(|t| !(t.is_finite() && **t >= 0.0)) {
        return Err(c.invalid("output.fields_at", show(*bad), "times ≥ 0 in s"));
    }
    fields_at.sort_by(f64::total_cmp);
    Ok(Output {
        fields_at,
        dir: f
            .dir
            .clone()
            .unwrap_or_else(|| PathBuf::from("results").join(name)),
        fields_every: c.count(
            "output.fields_every",
            f.fields_every.unwrap_or(100),
            0,
            "steps between fluid field outputs (0: never)",
        )?,
        snapshots_every: c.count(
            "output.snapshots_every",
            f.snapshots_every.unwrap_or(10),
            0,
            "steps between membrane snapshots (0: never)",
        )?,
        checkpoint_every: c.count(
            "output.checkpoint_every",
            f.checkpoint_every.unwrap_or(0),
            0,
            "steps between checkpoints (0: never)",
        )?,
    })
}

/// `coupling.kink_correction = "field"` carries the tangential load of one half ring on the
/// axis, in quasi-steady Stokes flow (its load has no `ρ∂u_J/∂t`).
fn kink_field_scene(c: &Checker, case: &Case) -> Checked<()> {
    if case.coupling.kink_correction != KinkCorrection::Field {
        return Ok(());
    }
    let refuse = |why: String| {
        Err(c.invalid(
            "coupling.kink_correction",
            "\"field\"".into(),
            format!("\"none\" or \"local\" here: {why}"),
        ))
    };
    if case.capsules.len() != 1 {
        return refuse(format!(
            "the kink field carries one capsule's load, and the case has {}",
            case.capsules.len()
        ));
    }
    let (domain, _) = case.resolved_domain();
    if domain != Domain::Half {
        return refuse(
            "the kink field needs the capsule on the axis of the half channel (centre_y = 0, \
             channel.domain = \"half\" or \"auto\")"
                .into(),
        );
    }
    let (inertia, _) = case.resolved_inertia();
    if inertia != Inertia::None {
        return refuse(format!(
            "the kink field is built for quasi-steady Stokes flow (fluid.inertia = \"none\"), \
             and the case resolves to {}",
            format!("{inertia:?}").to_lowercase()
        ));
    }
    Ok(())
}
