//! `summary.json`: what a run found (peak inlet pressure, blocking factor, area drift) and
//! what it cost. It is written when the run starts (`complete: false`), rewritten at the end
//! (`complete: true`), and on an error rewritten with `complete: false` and the message, so it
//! always describes the files beside it. Writes go to a temporary file renamed over the old
//! one: a reader never sees half a summary.
//!
//! **Blocking factor** (paper, §3, after Cobos et al. 2009): `f = ΔP_single / max ΔP_capsule`
//! at the same Re, with `ΔP_single` the steady single-phase inlet pressure and the maximum
//! taken over `t ≥ startup_excluded_until_s` (see `run::startup`).

use super::output::io_error;
use super::RunError;
use capsule_protocol::ErrorKind;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Relative change of the enclosed area `A(t)/A(0) − 1`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AreaDrift {
    /// At the last accepted step.
    #[serde(rename = "final")]
    pub last: f64,
    /// Largest `|A(t)/A(0) − 1|` over the run.
    pub max_abs: f64,
}

impl AreaDrift {
    pub fn record(&mut self, area: f64, initial: f64) {
        self.last = area / initial - 1.0;
        self.max_abs = self.max_abs.max(self.last.abs());
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub case: String,
    pub fluid: String,
    pub complete: bool,
    /// The error that stopped the run, if any.
    pub error: Option<String>,
    /// Its kind (protocol/README.md "Error kinds"), for programs: classify by this, not by
    /// the text of `error`.
    #[serde(default)]
    pub error_kind: Option<ErrorKind>,
    /// For a step that failed after its dt/2 retries: how many attempts it made (the kind is
    /// that of the last, smallest-dt one).
    #[serde(default)]
    pub error_attempts: Option<usize>,
    /// For `point_outside`: where the point was (m).
    #[serde(default)]
    pub error_point_m: Option<[f64; 2]>,
    /// Largest inlet pressure over `t ≥ startup_excluded_until_s` (Pa).
    pub peak_pressure_pa: Option<f64>,
    pub peak_time_s: Option<f64>,
    /// The peak's step is a short step of a retry (a rejected step redone with dt/2, or the
    /// step back to the time grid) or the step right after one: its pressure may be the
    /// transient of the step-size change rather than the flow's maximum (seen with
    /// `q1-q1-gls`, docs/STUDIES.md §3); check it against `timeseries.csv`.
    #[serde(default)]
    pub peak_after_retry: bool,
    pub single_phase_pressure_pa: Option<f64>,
    /// `single_phase_pressure_pa / peak_pressure_pa`.
    pub blocking_factor: Option<f64>,
    /// The start-up transient excluded from the peak: `t` below this is not searched.
    pub startup_excluded_until_s: Option<f64>,
    /// How `startup_excluded_until_s` was found.
    pub startup_rule: String,
    pub area_drift: AreaDrift,
    /// Largest discrete curvature `max_i |c_i|` of the membrane over the accepted steps
    /// (`capsule_membrane::max_curvature`: turning angle over dual length), 1/m, and when.
    #[serde(default)]
    pub max_curvature_per_m: Option<f64>,
    #[serde(default)]
    pub max_curvature_time_s: Option<f64>,
    /// Accepted time steps.
    pub steps: usize,
    /// Attempts rejected and retried with dt/2.
    pub rejected_steps: usize,
    /// Fluid solves of the coupled run (every coupling iteration, rejected ones included).
    pub fluid_solves: usize,
    /// Fluid solves of the single-phase start-up probe.
    pub startup_probe_solves: usize,
    /// Coupling iterations per accepted step.
    pub mean_coupling_iterations: Option<f64>,
    pub max_coupling_iterations: usize,
    /// Time reached (s).
    pub t_s: f64,
    /// Why the run ended before `time.end`, when it did without an error (the capsule's
    /// front reached the last cell column before the outlet).
    #[serde(default)]
    pub ended_early: Option<String>,
    pub wall_time_s: f64,
    /// Per capsule (run::capsules): its state at the last step, area drift, largest tension
    /// and the peak of each passage through each throat.
    #[serde(default)]
    pub capsules: Vec<super::capsules::CapsuleSummary>,
    /// The domain the fluid solved (`"half"` or `"full"`, `channel.domain` resolved) and why
    /// (`Case::resolved_domain`): the capsules are half rings in the first, closed rings in
    /// the second.
    #[serde(default)]
    pub domain: String,
    #[serde(default)]
    pub domain_reason: String,
    /// The resolved case.
    pub settings: serde_json::Value,
}

impl Summary {
    pub fn new(case: &capsule_case::case::Case, fluid: String) -> Self {
        Summary {
            case: case.name.clone(),
            fluid,
            complete: false,
            error: None,
            error_kind: None,
            error_attempts: None,
            error_point_m: None,
            peak_pressure_pa: None,
            peak_time_s: None,
            peak_after_retry: false,
            single_phase_pressure_pa: None,
            blocking_factor: None,
            startup_excluded_until_s: None,
            startup_rule: String::new(),
            area_drift: AreaDrift::default(),
            max_curvature_per_m: None,
            max_curvature_time_s: None,
            steps: 0,
            rejected_steps: 0,
            fluid_solves: 0,
            startup_probe_solves: 0,
            mean_coupling_iterations: None,
            max_coupling_iterations: 0,
            t_s: 0.0,
            ended_early: None,
            wall_time_s: 0.0,
            capsules: Vec::new(),
            domain: match case.resolved_domain().0 {
                capsule_case::channel::Domain::Full => "full".into(),
                _ => "half".into(),
            },
            domain_reason: case.resolved_domain().1,
            settings: serde_json::to_value(case).unwrap_or(serde_json::Value::Null),
        }
    }

    /// Take the inlet pressure `p` at time `t` into the peak if `t` is past the start-up;
    /// `after_retry`: the step is a retry's short step or follows one (see
    /// [`Summary::peak_after_retry`]).
    pub fn record_pressure(&mut self, t: f64, p: f64, after_retry: bool) {
        let Some(t_startup) = self.startup_excluded_until_s else {
            return;
        };
        let higher = !matches!(self.peak_pressure_pa, Some(peak) if p <= peak);
        if t >= t_startup && higher {
            self.peak_pressure_pa = Some(p);
            self.peak_time_s = Some(t);
            self.peak_after_retry = after_retry;
            self.blocking_factor = self.single_phase_pressure_pa.map(|s| s / p);
        }
    }

    /// Take the membrane's largest curvature `c` (1/m) at time `t` into the maximum.
    pub fn record_curvature(&mut self, t: f64, c: f64) {
        if !matches!(self.max_curvature_per_m, Some(m) if c <= m) {
            self.max_curvature_per_m = Some(c);
            self.max_curvature_time_s = Some(t);
        }
    }

    /// Record the error that stopped the run: its text (the whole chain) and its facts.
    pub fn record_error(&mut self, e: &RunError) {
        let facts = e.facts();
        self.error = Some(super::error_chain(e));
        self.error_kind = Some(facts.kind);
        self.error_attempts = facts.attempts;
        self.error_point_m = facts.point;
    }

    /// Record a stop that is not an error of the run (`--stop-after`, as if killed).
    pub fn record_stop(&mut self, why: String) {
        self.error = Some(why);
        self.error_kind = Some(ErrorKind::Interrupted);
        self.error_attempts = None;
        self.error_point_m = None;
    }

    /// Count an accepted step of `iterations` coupling iterations.
    pub fn record_step(&mut self, iterations: usize, t: f64) {
        let total = self.mean_coupling_iterations.unwrap_or(0.0) * self.steps as f64;
        self.steps += 1;
        self.mean_coupling_iterations = Some((total + iterations as f64) / self.steps as f64);
        self.max_coupling_iterations = self.max_coupling_iterations.max(iterations);
        self.t_s = t;
    }

    /// `dir/summary.json`, or `None` when there is none; an unreadable one is an error naming
    /// it.
    pub fn read(dir: &Path) -> Result<Option<Summary>, RunError> {
        let path = dir.join("summary.json");
        let text = match std::fs::read_to_string(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            other => other.map_err(io_error(&path))?,
        };
        Summary::parse(&text)
            .map(Some)
            .map_err(|reason| RunError::Io {
                path,
                source: std::io::Error::other(reason),
            })
    }

    /// A summary from its text, or why it is not one of `capsule run`.
    pub fn parse(text: &str) -> Result<Summary, String> {
        serde_json::from_str(text).map_err(|e| format!("not a summary.json of capsule run: {e}"))
    }

    /// The final area drift of a capsule run (`None` for a single-phase case).
    pub fn capsule_area_drift(&self) -> Option<f64> {
        (self.steps > 0).then_some(self.area_drift.last)
    }

    /// Write `dir/summary.json` atomically.
    pub fn write(&self, dir: &Path) -> Result<(), RunError> {
        let path = dir.join("summary.json");
        let tmp = dir.join("summary.json.tmp");
        let mut text = serde_json::to_string_pretty(self).map_err(|e| RunError::Io {
            path: path.clone(),
            source: std::io::Error::other(e),
        })?;
        text.push('\n');
        std::fs::write(&tmp, text).map_err(io_error(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io_error(&path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_peak_says_whether_it_came_from_a_retry() {
        let case = capsule_case::case::Case::from_str(
            include_str!("../../../cases/ci/fig3_coarse.toml"),
            "fig3_coarse.toml",
        )
        .unwrap();
        let mut s = Summary::new(&case, "test".into());
        s.startup_excluded_until_s = Some(0.05);
        s.record_pressure(0.04, 9.0, true); // in the start-up: not searched
        assert_eq!(s.peak_pressure_pa, None);
        s.record_pressure(0.1, 1.0, false);
        s.record_pressure(0.2, 2.0, true);
        assert_eq!((s.peak_pressure_pa, s.peak_after_retry), (Some(2.0), true));
        s.record_pressure(0.3, 1.5, false); // lower: the flagged peak stands
        assert!(s.peak_after_retry);
        s.record_pressure(0.4, 3.0, false);
        assert_eq!((s.peak_time_s, s.peak_after_retry), (Some(0.4), false));
    }
}
