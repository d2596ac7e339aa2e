//! The single-phase pressure of the wall profiles (docs/SCENES.md "Wall profiles"), with the
//! Rust fluid: the cosine given as a file is the built-in cosine, and N cosine throats in
//! series cost N times one throat.

use capsule::fluids::rust_fem::RustFem;
use capsule_case::case::Case;
use capsule_coupling::fluid::FluidSolver;
use std::path::PathBuf;

const L: f64 = 4.5e-3;

fn case(channel: &str, nx: usize, dir: &std::path::Path) -> Case {
    let text = format!(
        "[channel]\n{channel}\n[mesh]\nnx = {nx}\nny = 6\n[fluid]\ndensity = 1000.0\n\
         viscosity = 1.0e-3\n[flow]\nreynolds = 1.0\n[time]\ndt = 1.0e-3\nend = 0.01\n"
    );
    Case::from_str(&text, dir.join("case.toml")).expect("valid case")
}

fn single_phase(case: &Case) -> f64 {
    RustFem::new(case).unwrap().single_phase_pressure().unwrap()
}

fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("capsule-wall-dp-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const SEED: &str = "hs = 0.5e-3\nh0 = 0.215e-3\nlength = 4.5e-3";

#[test]
fn the_cosine_as_a_file_gives_the_same_single_phase_pressure() {
    let d = dir("file");
    let nx = 48;
    let cosine = case(SEED, nx, &d);
    // The file's rows at the mesh columns: the mesh (bilinear: straight chords between the
    // columns) is then the built-in one, and the single-phase solve sees nothing else.
    let mut s = String::from("x, H\n");
    for i in 0..=nx {
        let x = if i == nx { L } else { i as f64 * L / nx as f64 };
        s += &format!("{x:e}, {:e}\n", cosine.channel.height(x));
    }
    std::fs::write(d.join("cosine.csv"), s).unwrap();
    let table = case("profile_file = \"cosine.csv\"", nx, &d);
    let (a, b) = (single_phase(&cosine), single_phase(&table));
    assert!(
        ((b - a) / a).abs() < 1e-12,
        "cosine {a} Pa, as a file {b} Pa"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn two_throats_in_series_cost_twice_one_throat() {
    let d = dir("throats");
    let one = case(SEED, 48, &d);
    let two = case(
        "hs = 0.5e-3\nh0 = 0.215e-3\nlength = 9.0e-3\nthroats = 2",
        96,
        &d,
    );
    let (p1, p2) = (single_phase(&one), single_phase(&two));
    let lub = |c: &Case| {
        c.channel
            .lubrication_pressure_drop(c.fluid.viscosity, c.flow.mean_velocity)
    };
    // Lubrication: exactly additive. FEM: additive to the disturbance of the flow at the
    // junction of the two pores, where H = Hs and the flow is nearly Poiseuille again
    // (measured 2026-12-18 on 48×6 cells a pore: p2/(2 p1) − 1 = −3.0e-4).
    assert!((lub(&two) / (2.0 * lub(&one)) - 1.0).abs() < 1e-12);
    let r = p2 / (2.0 * p1) - 1.0;
    eprintln!("one throat {p1} Pa, two {p2} Pa, p2/(2 p1) − 1 = {r:e}");
    assert!(r.abs() < 6e-4, "{r}");
    // And each is within the lubrication estimate's 2 % (docs/PHYSICS.md §5).
    assert!((p1 / lub(&one) - 1.0).abs() < 0.03);
    assert!((p2 / lub(&two) - 1.0).abs() < 0.03);
    std::fs::remove_dir_all(&d).unwrap();
}
