//! `capsule check`'s warning of cells in the throat much wider than high (docs/STUDIES.md §3,
//! "The error by direction"): given for a capsule case beyond the limit, not for the paper's
//! aspect, nor for a single-phase case; and its warning of the quasi-interpolating spline on
//! too few cells across.

use capsule_case::case::resolved::{Resolved, MAX_THROAT_ASPECT, QUASI_MIN_NY};
use capsule_case::case::Case;
use std::path::PathBuf;

fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(rel)
}

fn warnings(file: &str, nx: usize, ny: usize) -> Vec<String> {
    let text = std::fs::read_to_string(repo(file)).unwrap();
    let edited = text
        .replace("nx = 81 ", &format!("nx = {nx} "))
        .replace("ny = 9 ", &format!("ny = {ny} "));
    assert!(
        edited.contains(&format!("ny = {ny} ")),
        "{file}: mesh keys moved"
    );
    let case = Case::from_str(&edited, repo(file)).unwrap();
    Resolved::new(&case).warnings
}

fn aspect(w: &[String]) -> Option<&String> {
    w.iter().find(|m| m.contains("wider than high"))
}

#[test]
fn cells_much_wider_than_high_in_the_throat_are_warned_of_with_the_nx_that_cures_it() {
    let case = "cases/ci/fig3_coarse.toml";
    // 81×9 is the paper's aspect, 2.33: no warning; 81×18 is 4.65.
    assert!(aspect(&warnings(case, 81, 9)).is_none());
    let w = warnings(case, 81, 18);
    let m = aspect(&w).expect("81×18 warned");
    assert!(m.contains("4.7 times wider"), "{m}");
    // L/nx ≤ 2.3·H0/ny: nx ≥ 4.5/(2.3·0.215/18) = 163.8.
    assert!(m.contains("mesh.nx ≥ 164"), "{m}");
    assert!(aspect(&warnings(case, 164, 18)).is_none());
    // Just beyond the limit, and just within it.
    let ny = 9;
    let nx_at_limit = (4.5e-3 / (MAX_THROAT_ASPECT * 0.215e-3 / ny as f64)).ceil() as usize;
    assert!(aspect(&warnings(case, nx_at_limit, ny)).is_none());
    assert!(aspect(&warnings(case, nx_at_limit - 1, ny)).is_some());
}

#[test]
fn a_single_phase_case_is_not_warned_of_the_aspect() {
    assert!(aspect(&warnings("cases/ci/single_phase_coarse.toml", 81, 27)).is_none());
}

#[test]
fn the_quasi_interpolating_spline_on_few_cells_across_is_warned_of() {
    let quasi = |ny: usize| -> Vec<String> {
        let text = std::fs::read_to_string(repo("cases/ci/fig3_coarse.toml")).unwrap();
        let edited = text.replace("ny = 9 ", &format!("ny = {ny} ")).replace(
            "[output]",
            "[coupling]\nstream_spline = \"quasi-interpolating\"\n[output]",
        );
        let case = Case::from_str(&edited, repo("cases/ci/fig3_coarse.toml")).unwrap();
        Resolved::new(&case).warnings
    };
    let spline = |w: &[String]| w.iter().any(|m| m.contains("stream_spline"));
    let w = quasi(QUASI_MIN_NY - 1);
    assert!(spline(&w), "{w:?}");
    assert!(!spline(&quasi(QUASI_MIN_NY)));
    // The interpolating spline (the default) on the same mesh: no such warning.
    assert!(!spline(&warnings("cases/ci/fig3_coarse.toml", 81, 9)));
}
