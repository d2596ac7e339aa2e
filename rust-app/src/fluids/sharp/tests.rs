//! The sharp fluid's refusals and its load's mirror.

use super::*;

fn case(extra_fluid: &str, extra: &str) -> Case {
    let text = format!(
        "[mesh]\nnx = 54\nny = 6\n[fluid]\ndensity = 1000.0\nviscosity = 1.0e-3\n{extra_fluid}\n\
         [flow]\nreynolds = 1.0\n[capsule]\nradius_ratio = 1.63\ncapillary_number = 0.06\npoisson_ratio = 0.499\nthickness = 1.0e-5\npre_inflation = 0.1\npoints = 40\ncentre_x = 0.75e-3\n[time]\ndt = 1.0e-3\nend = 0.01\n{extra}"
    );
    Case::from_str(&text, "sharp_test.toml").expect("valid case")
}

#[test]
fn a_case_with_inertia_or_the_kink_correction_or_fields_is_refused_by_key() {
    for (fluid, extra, key) in [
        ("inertia = \"unsteady\"", "", "fluid.inertia"),
        (
            "inertia = \"none\"",
            "[coupling]\nsampling = \"stream-function\"\nspreading = \"adjoint\"\nkink_correction = \"local\"\n",
            "coupling.kink_correction",
        ),
        ("inertia = \"none\"", "[output]\nfields_every = 10\n", "output.fields_every"),
    ] {
        let c = case(fluid, extra);
        let err = SharpStokes::new(&c).err().expect("refused").to_string();
        assert!(err.contains(key) && err.contains("sharp_test.toml"), "{err}");
    }
}

/// The half ring's load is mirrored into the whole capsule's: the pre-inflated circle (uniform
/// tension, a uniform inward load) is a pure pressure jump, so the load adds (next to nothing)
/// to the node velocities. Without the mirror, or with the axis nodes' y loads kept, the
/// half ring's load would have a net force and move the nodes by a fair part of the base flow.
#[test]
fn a_pre_inflated_circle_is_a_pure_pressure_jump() {
    let c = case("inertia = \"none\"", "[output]\nfields_every = 0\n");
    let mut f = SharpStokes::new(&c).unwrap();
    let (membrane, x) = MembraneSet::from_case(&c);
    let forces = membrane.nodal_forces(&x);
    let loaded = f.solve_step(1e-3, &x, &forces).unwrap();
    let zero = vec![Vector2::zeros(); x.len()];
    let base = f.solve_step(1e-3, &x, &zero).unwrap();
    let scale = base.velocities.iter().map(|u| u.norm()).fold(0.0, f64::max);
    let added = loaded
        .velocities
        .iter()
        .zip(&base.velocities)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    println!("added {:.3e} of the base flow", added / scale);
    assert!(scale > 0.0);
    assert!(
        added < 1e-4 * scale,
        "added {added:e} against the base flow's {scale:e}"
    );
    // The axis nodes stay on the axis.
    let n = x.len();
    for k in [0, n - 1] {
        assert!(loaded.velocities[k].y.abs() < 1e-12 * scale, "node {k}");
    }
}
