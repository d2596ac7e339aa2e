//! The membrane velocity of a fixed half circle under a smooth **normal** load converges at
//! second order with the stream-function transfer and at first order with the Q2 basis pair
//! (docs/STUDIES.md §3, "Where the first order comes from"; the setting is the example's,
//! `examples/interface_order.rs`, on its levels ny = 9, 18, 36). A broken gauge, spreading
//! that is not the sampling's adjoint, or a sampling that is not C¹ would lose the second
//! order.

#[allow(dead_code)]
#[path = "../examples/interface_order.rs"]
mod example;

use capsule_case::case::{Sampling, Spreading};
use example::{load_velocity, Load};

fn difference(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x[0] - y[0]).hypot(x[1] - y[1]))
        .fold(0.0, f64::max)
}

/// The observed order of the max-norm differences between levels 0–1 and 1–2, and the finest
/// level.
fn order_of(sampling: Sampling, spreading: Spreading, load: Load) -> (f64, Vec<[f64; 2]>) {
    let levels: Vec<Vec<[f64; 2]>> = (0..3)
        .map(|l| load_velocity(sampling, spreading, load, l))
        .collect();
    let order = (difference(&levels[1], &levels[0]) / difference(&levels[2], &levels[1])).log2();
    (order, levels[2].clone())
}

fn order(sampling: Sampling, spreading: Spreading) -> f64 {
    order_of(sampling, spreading, Load::Normal).0
}

#[test]
fn the_stream_function_transfer_is_second_order_under_a_normal_load() {
    let stream = order(Sampling::StreamFunction, Spreading::Adjoint);
    let basis = order(Sampling::Basis, Spreading::Basis);
    println!("observed orders: stream function {stream:.3}, Q2 basis {basis:.3}");
    assert!(
        (1.8..2.3).contains(&stream),
        "stream function: order {stream:.3}, 2 expected"
    );
    assert!(
        (0.8..1.3).contains(&basis),
        "Q2 basis: order {basis:.3}, 1 expected"
    );
}

/// The kink field the fluid builds from the nodes (`transfer::kink_field`) removes the
/// tangential load's first order as the analytic correction of the same circle does: order
/// above 2.5 (3.3 measured) where the point forces give 1, and the same velocities on ny = 36
/// within 1e-3 of the largest (4e-6 measured). A wrong sign, spline or cut-cell rule in the
/// field would leave the order at 1 or converge elsewhere.
#[test]
fn the_kink_field_from_the_nodes_removes_the_tangential_first_order() {
    let stream = (Sampling::StreamFunction, Spreading::Adjoint);
    let (field, finest) = order_of(stream.0, stream.1, Load::TangentialKinkField);
    let (point, _) = order_of(stream.0, stream.1, Load::Tangential);
    let analytic = load_velocity(stream.0, stream.1, Load::TangentialCorrected, 2);
    let scale = analytic
        .iter()
        .map(|u| u[0].hypot(u[1]))
        .fold(0.0, f64::max);
    let gap = difference(&finest, &analytic) / scale;
    println!("orders: kink field {field:.3}, point forces {point:.3}; gap to the analytic field {gap:.2e}");
    assert!(
        field > 2.5,
        "kink field: order {field:.3}, 3 or more expected"
    );
    assert!(
        (0.8..1.3).contains(&point),
        "point forces: order {point:.3}, 1 expected"
    );
    assert!(
        gap < 1e-3,
        "kink field against the analytic one on ny = 36: {gap:.2e}"
    );
}

/// The kink field in the membrane's own frame (`KinkFrame::Normal`: the signed distance to
/// the nodes' spline, a smooth label along it, the heat-kernel profile under the envelope
/// `(1 − s²)⁴`, a depth that follows the curvature and the axis) removes the tangential first
/// order on the circle: order above 2.5 on ny = 18, 36, 72 (3.30 measured; 1.72 on the
/// coarser 9, 18, 36, where the band is 2 cells deep) where the point forces give 1.02, and
/// within 1e-2 of the analytic field on ny = 36 (5.3e-3 measured, mostly the field's own
/// error there; the point forces are 2.9e-2 off). A wrong sign, label or envelope
/// derivative would leave the first order or converge elsewhere.
#[test]
fn the_kink_field_in_the_membranes_frame_removes_the_tangential_first_order() {
    let stream = (Sampling::StreamFunction, Spreading::Adjoint);
    let levels: Vec<Vec<[f64; 2]>> = (1..4)
        .map(|l| load_velocity(stream.0, stream.1, Load::TangentialKinkNormal, l))
        .collect();
    let field = (difference(&levels[1], &levels[0]) / difference(&levels[2], &levels[1])).log2();
    let analytic = load_velocity(stream.0, stream.1, Load::TangentialCorrected, 2);
    let scale = analytic
        .iter()
        .map(|u| u[0].hypot(u[1]))
        .fold(0.0, f64::max);
    let gap = difference(&levels[1], &analytic) / scale;
    println!(
        "order: kink field in the membrane's frame {field:.3}; gap to the analytic field {gap:.2e}"
    );
    assert!(
        field > 2.5,
        "kink field (membrane's frame): order {field:.3}, 3 expected"
    );
    assert!(
        gap < 1e-2,
        "kink field (membrane's frame) against the analytic one on ny = 36: {gap:.2e}"
    );
}
