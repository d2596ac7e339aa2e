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

/// The observed order of the max-norm differences between levels 0–1 and 1–2.
fn order(sampling: Sampling, spreading: Spreading) -> f64 {
    let levels: Vec<Vec<[f64; 2]>> = (0..3)
        .map(|l| load_velocity(sampling, spreading, Load::Normal, l))
        .collect();
    let difference = |a: &[[f64; 2]], b: &[[f64; 2]]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x[0] - y[0]).hypot(x[1] - y[1]))
            .fold(0.0, f64::max)
    };
    (difference(&levels[1], &levels[0]) / difference(&levels[2], &levels[1])).log2()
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
