//! Tensor Gauss–Legendre quadrature on the reference square `[0, 1]²` and the reference
//! interval `[0, 1]` (docs/ARCHITECTURE.md, "Discretisation details": 4×4 points per cell,
//! 4 points per facet, the rule dolfinx uses with `quadrature_degree = 6`).
//!
//! The 4-point rule integrates polynomials of degree 7 exactly in each variable. On an affine
//! cell every integrand of the Q2–Q1 mass, viscous and divergence blocks is integrated exactly;
//! on the bilinear cells of the cosine channel the rational factors `1/det J` are not, which is
//! why both solvers must use the same rule to solve the same discrete equations.

/// Gauss–Legendre points of the 4-point rule on `[0, 1]`.
pub const GAUSS_POINTS: [f64; 4] = [
    0.5 - 0.5 * 0.861_136_311_594_052_6,
    0.5 - 0.5 * 0.339_981_043_584_856_3,
    0.5 + 0.5 * 0.339_981_043_584_856_3,
    0.5 + 0.5 * 0.861_136_311_594_052_6,
];

/// Weights of the 4-point rule on `[0, 1]` (they sum to 1).
pub const GAUSS_WEIGHTS: [f64; 4] = [
    0.5 * 0.347_854_845_137_453_9,
    0.5 * 0.652_145_154_862_546_1,
    0.5 * 0.652_145_154_862_546_1,
    0.5 * 0.347_854_845_137_453_9,
];

/// A quadrature point on the reference square with its weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadraturePoint {
    pub xi: f64,
    pub eta: f64,
    pub weight: f64,
}

/// The 16 points of the 4×4 tensor rule on `[0, 1]²`.
pub fn cell_rule() -> [QuadraturePoint; 16] {
    let mut rule = [QuadraturePoint {
        xi: 0.0,
        eta: 0.0,
        weight: 0.0,
    }; 16];
    for (b, (&eta, &we)) in GAUSS_POINTS.iter().zip(&GAUSS_WEIGHTS).enumerate() {
        for (a, (&xi, &wx)) in GAUSS_POINTS.iter().zip(&GAUSS_WEIGHTS).enumerate() {
            rule[4 * b + a] = QuadraturePoint {
                xi,
                eta,
                weight: wx * we,
            };
        }
    }
    rule
}

/// The 6-point rule of degree 4 on a triangle (Dunavant): barycentric points, weights
/// summing to 1.
pub const TRIANGLE_RULE: [([f64; 3], f64); 6] = [
    (
        [0.108103018168070, 0.445948490915965, 0.445948490915965],
        0.223381589678011,
    ),
    (
        [0.445948490915965, 0.108103018168070, 0.445948490915965],
        0.223381589678011,
    ),
    (
        [0.445948490915965, 0.445948490915965, 0.108103018168070],
        0.223381589678011,
    ),
    (
        [0.816847572980459, 0.091576213509771, 0.091576213509771],
        0.109951743655322,
    ),
    (
        [0.091576213509771, 0.816847572980459, 0.091576213509771],
        0.109951743655322,
    ),
    (
        [0.091576213509771, 0.091576213509771, 0.816847572980459],
        0.109951743655322,
    ),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interval_rule_is_exact_to_degree_seven() {
        for k in 0..=7 {
            let q: f64 = GAUSS_POINTS
                .iter()
                .zip(&GAUSS_WEIGHTS)
                .map(|(x, w)| w * x.powi(k))
                .sum();
            assert!((q - 1.0 / (k as f64 + 1.0)).abs() < 1e-15, "degree {k}");
        }
        // Degree 8 is not integrated exactly: the rule is a true 4-point rule.
        let q8: f64 = GAUSS_POINTS
            .iter()
            .zip(&GAUSS_WEIGHTS)
            .map(|(x, w)| w * x.powi(8))
            .sum();
        assert!((q8 - 1.0 / 9.0).abs() > 1e-6);
    }

    #[test]
    fn cell_rule_integrates_tensor_monomials() {
        let rule = cell_rule();
        let q: f64 = rule
            .iter()
            .map(|p| p.weight * p.xi.powi(7) * p.eta.powi(5))
            .sum();
        assert!((q - 1.0 / 48.0).abs() < 1e-15);
    }
}
