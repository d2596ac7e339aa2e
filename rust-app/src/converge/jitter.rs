//! The grid-position spread of a case (`capsule converge --jitter N`): the case's mesh and
//! its `N` neighbours across the channel, `ny + 1 … ny + N` cells with `nx` and the membrane
//! segments scaled by the same factor (the cells' shape kept), and per reported scalar the
//! mean and the sample standard deviation over those `N + 1` runs.
//!
//! **Why.** The immersed boundary's error has a part that depends on where the membrane sits
//! in its cells, not only on their size. A capsule squeezed through the throat has its long
//! sides along a row of cells (the cells follow the wall, and so does the capsule), so that
//! part does not average out along the membrane; as the capsule moves, the sides cross rows
//! and the error of ΔP(t) oscillates in time with a phase set by `ny`. On the quasi-steady
//! study scene the corrected peak error is +0.28, +0.06, −0.06, +0.02, +0.07, +0.10, +0.08 and
//! +0.01 % on ny = 13 … 20 (nx = 9·ny), a spread larger than its trend (docs/STUDIES.md §3,
//! "The error's grid-position part"). A refinement ladder samples that oscillation once per
//! level, so its observed order and GCI can say anything; the spread over neighbouring meshes
//! measures it directly, as an uncertainty of the case's mesh.
//!
//! It is reported beside the ladders, not folded into their combined uncertainty: the GCI is
//! an uncertainty of the finest level, the spread one of the case's (coarsest) mesh.

use super::{Level, ScalarSummaries};
use serde::Serialize;

/// Most neighbours `--jitter` takes.
pub const MAX_NEIGHBOURS: usize = 8;

/// One scalar over the case's mesh and its neighbours.
#[derive(Clone, Debug, Serialize)]
pub struct SpreadScalar {
    pub name: &'static str,
    /// The case's mesh first, then `ny + 1 … ny + N`.
    pub values: Vec<Option<f64>>,
    pub mean: Option<f64>,
    /// The sample standard deviation (`N` in the denominator, `N + 1` values).
    pub std: Option<f64>,
    /// The case's value minus the mean.
    pub case_minus_mean: Option<f64>,
}

/// The spread: its levels and its scalars.
#[derive(Clone, Debug, Serialize)]
pub struct SpreadReport {
    pub levels: Vec<Level>,
    pub scalars: Vec<SpreadScalar>,
}

/// The mean and the sample standard deviation of `values`; `None` when one is missing or
/// there are fewer than two.
pub fn mean_and_std(values: &[Option<f64>]) -> (Option<f64>, Option<f64>) {
    let known: Option<Vec<f64>> = values.iter().copied().collect();
    match known {
        Some(v) if v.len() >= 2 => {
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (Some(mean), Some(var.sqrt()))
        }
        _ => (None, None),
    }
}

impl SpreadReport {
    /// The report of `levels` (the case's mesh first) from their scalars.
    pub fn new(levels: Vec<Level>, scalars: ScalarSummaries) -> Self {
        let scalars = scalars
            .into_iter()
            .map(|(name, values)| {
                let (mean, std) = mean_and_std(&values);
                let case_minus_mean = values[0].zip(mean).map(|(v, m)| v - m);
                SpreadScalar {
                    name,
                    values,
                    mean,
                    std,
                    case_minus_mean,
                }
            })
            .collect();
        SpreadReport { levels, scalars }
    }

    /// The printed table.
    pub fn table(&self) -> String {
        let meshes: Vec<String> = self
            .levels
            .iter()
            .map(|v| {
                format!(
                    "{}×{}{}",
                    v.nx,
                    v.ny,
                    v.points.map_or(String::new(), |p| format!("/{p}"))
                )
            })
            .collect();
        let mut out = format!(
            "grid-position spread (the case's mesh and its neighbours in ny): {}\n",
            meshes.join(", ")
        );
        out += &format!(
            "  {:<26} {:>15} {:>11} {:>9} {:>13}\n",
            "quantity", "mean", "std", "std/mean", "case − mean"
        );
        let number = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("-".into(), f);
        for s in &self.scalars {
            let relative = s
                .mean
                .zip(s.std)
                .and_then(|(m, d)| (m != 0.0).then(|| format!("{:.3} %", 100.0 * d / m.abs())));
            out += &format!(
                "  {:<26} {:>15} {:>11} {:>9} {:>13}\n",
                s.name,
                number(s.mean, &|v| format!("{v:.8e}")),
                number(s.std, &|v| format!("{v:.2e}")),
                relative.unwrap_or_else(|| "-".into()),
                number(s.case_minus_mean, &|v| format!("{v:+.2e}")),
            );
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_std_of_known_values() {
        let (m, s) = mean_and_std(&[Some(1.0), Some(2.0), Some(4.0)]);
        assert!((m.unwrap() - 7.0 / 3.0).abs() < 1e-15);
        // Σ(x − m)² = 16/9 + 1/9 + 25/9 = 42/9, over N − 1 = 2.
        assert!((s.unwrap() - (21.0_f64 / 9.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn a_missing_value_or_a_single_one_gives_no_spread() {
        assert_eq!(mean_and_std(&[Some(1.0), None]), (None, None));
        assert_eq!(mean_and_std(&[Some(1.0)]), (None, None));
    }
}
