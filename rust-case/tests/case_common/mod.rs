//! Shared fixtures of the case-file tests: the repository's files, the paper case, a small
//! valid case with edits applied (`text`, `parse`, `error`, `set`) and the `rejects!` test
//! of a check's message.

#![allow(dead_code)]

use capsule_case::case::Case;
use std::path::{Path, PathBuf};

pub fn repo_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(rel)
}

pub fn fig3() -> Case {
    Case::from_file(repo_file("cases/paper/fig3.toml")).expect("fig3 is valid")
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

// A small valid case, and edits of it.

pub const BASE: &[(&str, &str, &str)] = &[
    ("mesh", "nx", "24"),
    ("mesh", "ny", "4"),
    ("fluid", "density", "1000.0"),
    ("fluid", "viscosity", "1.0e-3"),
    ("flow", "reynolds", "1.0"),
    ("capsule", "radius_ratio", "1.63"),
    ("capsule", "capillary_number", "0.06"),
    ("time", "dt", "1.0e-3"),
    ("time", "end", "0.01"),
];

/// The base case with `edits` applied: `("capsule.poisson_ratio", Some("0.6"))` sets a key
/// (adding it if new), `("flow.reynolds", None)` removes it.
pub fn text(edits: &[(&str, Option<&str>)]) -> String {
    let mut entries: Vec<(String, String, String)> = BASE
        .iter()
        .map(|(t, k, v)| (t.to_string(), k.to_string(), v.to_string()))
        .collect();
    for (dotted, value) in edits {
        let (table, key) = dotted.rsplit_once('.').unwrap_or(("", dotted));
        let pos = entries.iter().position(|(t, k, _)| t == table && k == key);
        match (pos, value) {
            (Some(p), Some(v)) => entries[p].2 = v.to_string(),
            (Some(p), None) => {
                entries.remove(p);
            }
            (None, Some(v)) => entries.push((table.into(), key.into(), v.to_string())),
            (None, None) => panic!("no key {dotted} to remove"),
        }
    }
    let mut out = String::new();
    for (_, k, v) in entries.iter().filter(|(t, _, _)| t.is_empty()) {
        out += &format!("{k} = {v}\n");
    }
    let mut tables: Vec<&str> = Vec::new();
    for (t, _, _) in &entries {
        if !t.is_empty() && !tables.contains(&t.as_str()) {
            tables.push(t);
        }
    }
    for t in tables {
        out += &format!("\n[{t}]\n");
        for (_, k, v) in entries.iter().filter(|(tt, _, _)| tt == t) {
            out += &format!("{k} = {v}\n");
        }
    }
    out
}

pub fn parse(edits: &[(&str, Option<&str>)]) -> Result<Case, capsule_case::case::CaseError> {
    Case::from_str(&text(edits), "cases/test_case.toml")
}

/// The message of the error of `edits`; it names the file.
pub fn error(edits: &[(&str, Option<&str>)]) -> String {
    let e = parse(edits).expect_err("the case should be rejected");
    let msg = e.to_string();
    assert!(msg.starts_with("cases/test_case.toml"), "{msg}");
    msg
}

pub fn set(key: &'static str, value: &'static str) -> Vec<(&'static str, Option<&'static str>)> {
    vec![(key, Some(value))]
}

pub fn assert_names(msg: &str, key: &str, value: &str) {
    assert!(msg.contains(&format!("`{key}`")), "key {key} not in: {msg}");
    assert!(msg.contains(value), "value {value} not in: {msg}");
    assert!(msg.contains("expected"), "no expectation in: {msg}");
}

#[macro_export]
macro_rules! rejects {
    ($name:ident, $edits:expr, $key:expr, $value:expr) => {
        #[test]
        fn $name() {
            let msg = error(&$edits);
            assert_names(&msg, $key, $value);
        }
    };
}
