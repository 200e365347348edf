//! The bounded Levenberg–Marquardt on problems whose minimum is known in closed form.

use deltatwin::calibration::lsq::{LsqOptions, solve};
use proptest::prelude::*;

type R = Result<Vec<f64>, ()>;

/// Rosenbrock as residuals (10 (y − x²), 1 − x): minimum 0 at (1, 1).
fn rosenbrock(x: &[f64]) -> R {
    Ok(vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]])
}

#[test]
fn rosenbrock_minimum_is_found_inside_the_box() {
    let r = solve(
        rosenbrock,
        |x: &[f64], _: &[f64]| rosenbrock(x),
        &[-1.2, 1.0],
        &[-2.0, -2.0],
        &[2.0, 2.0],
        &LsqOptions::default(),
    )
    .unwrap();
    assert!(
        (r.x[0] - 1.0).abs() < 1e-6 && (r.x[1] - 1.0).abs() < 1e-6,
        "{:?}",
        r.x
    );
    assert!(r.cost < 1e-12, "{}", r.cost);
}

#[test]
fn an_active_bound_holds_the_solution_on_the_bound() {
    // Unconstrained minimum (1, 1); with x ≤ 0.5 the constrained minimum of the (linear in y)
    // problem is at x = 0.5, y = 0.25.
    let r = solve(
        rosenbrock,
        |x: &[f64], _: &[f64]| rosenbrock(x),
        &[0.0, 0.0],
        &[-2.0, -2.0],
        &[0.5, 2.0],
        &LsqOptions::default(),
    )
    .unwrap();
    assert!((r.x[0] - 0.5).abs() < 1e-9, "{:?}", r.x);
    assert!((r.x[1] - 0.25).abs() < 1e-6, "{:?}", r.x);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]
    /// A linear least-squares problem A x = b with a box around its solution: the solver
    /// returns the normal-equation solution.
    #[test]
    fn linear_problems_give_the_normal_equation_solution(
        a in proptest::collection::vec(-2.0f64..2.0, 6),
        b in proptest::collection::vec(-1.0f64..1.0, 3),
    ) {
        let m = nalgebra::DMatrix::from_row_slice(3, 2, &a);
        prop_assume!(m.clone().svd(false, false).singular_values.min() > 0.2);
        let bv = nalgebra::DVector::from_column_slice(&b);
        let exact = (m.transpose() * &m).try_inverse().unwrap() * m.transpose() * &bv;
        prop_assume!(exact.iter().all(|v| v.abs() < 50.0));
        let f = |x: &[f64]| -> R {
            let xv = nalgebra::DVector::from_column_slice(x);
            Ok((&m * xv - &bv).iter().copied().collect())
        };
        let r = solve(f, |x: &[f64], _: &[f64]| f(x), &[0.0, 0.0], &[-100.0, -100.0], &[100.0, 100.0],
            &LsqOptions::default()).unwrap();
        for k in 0..2 {
            prop_assert!((r.x[k] - exact[k]).abs() < 1e-5 * (1.0 + exact[k].abs()), "{:?} vs {:?}", r.x, exact);
        }
    }
}
