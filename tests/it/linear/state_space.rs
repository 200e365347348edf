//! The first-order form (`linear::state_space`) against the second-order solves it is derived
//! from: the drive FRF of `linear::frf`, a hammer FRF solved directly, the static spring
//! forces; and its refusals.

use super::{test_spec, twin_model};
use deltatwin::linear::{LinearError, LinearModel, frf, state_space};
use deltatwin::sim::BaseSupport;
use nalgebra::{Complex, DMatrix};

fn grid(from_hz: f64, to_hz: f64, lines: usize) -> Vec<f64> {
    (0..lines)
        .map(|k| from_hz + (to_hz - from_hz) * k as f64 / (lines - 1) as f64)
        .collect()
}

/// Largest |a − b| relative to the largest |b| of the same row of the same matrix.
fn rel_per_row(a: &DMatrix<Complex<f64>>, b: &DMatrix<Complex<f64>>) -> f64 {
    let mut worst = 0.0f64;
    for o in 0..b.nrows() {
        let scale = b.row(o).iter().map(|v| v.norm()).fold(0.0, f64::max);
        for i in 0..b.ncols() {
            worst = worst.max((a[(o, i)] - b[(o, i)]).norm() / scale.max(1e-300));
        }
    }
    worst
}

/// The integrators' part of the dynamic stiffness and of the set-points' forcing at `iω`,
/// `F (iω + Λ)⁻¹ R` and `F (iω + Λ)⁻¹ D` (both subtracted), solved here from the model's blocks
/// as the direct solves below need them (the twin's PI servo loops).
fn integrator_terms(
    model: &LinearModel,
    iw: Complex<f64>,
) -> (DMatrix<Complex<f64>>, DMatrix<Complex<f64>>) {
    let c = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
    let (fy, ty) = model.integrators_r();
    let r = DMatrix::from_diagonal(&model.integrator_leak.map(|l| (iw + l).inv()));
    let fr = c(&fy) * r;
    (&fr * c(&ty), &fr * c(&model.integrator_input))
}

fn drive_frf_agreement(model: &LinearModel) -> f64 {
    let ss = state_space(model, &test_spec(model)).unwrap();
    let f = grid(1.0, 100.0, 397);
    let h = ss.freq_response(&f).unwrap();
    let direct = frf(model, &f).unwrap();
    f.iter()
        .zip(h.iter().zip(&direct))
        .map(|(fk, (hk, dk))| {
            let w2 = (std::f64::consts::TAU * fk).powi(2);
            let ours = hk.view((0, 0), (3, 3)).map(|v| v * -w2);
            rel_per_row(&ours, &dk.rows(0, 3).into_owned())
        })
        .fold(0.0, f64::max)
}

#[test]
fn state_space_drive_frf_equals_the_second_order_frf() {
    for base in [BaseSupport::RubberFeet, BaseSupport::Anchored] {
        let worst = drive_frf_agreement(&twin_model(base));
        eprintln!("{base:?}: state-space vs linear::frf, max relative {worst:.1e}");
        assert!(worst < 1e-9, "{base:?}: {worst:e}");
    }
}

#[test]
fn state_space_hammer_frf_equals_a_direct_second_order_solve() {
    let model = twin_model(BaseSupport::RubberFeet);
    assert_eq!(
        model.integrator_count(),
        3 + 3 * 6,
        "the shipped servo's PI loops and the hysteretic feet's three Maxwell branches"
    );
    let spec = test_spec(&model);
    let ss = state_space(&model, &spec).unwrap();
    let f = grid(1.0, 200.0, 200);
    let h = ss.freq_response(&f).unwrap();
    let nu = model.input_stiffness.ncols();
    let c = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
    let bt = model.basis.transpose();
    let rows = c(&(model.coordinates.rows(0, 3) * &model.basis));
    let mut peak = 0.0f64;
    let mut worst = 0.0f64;
    for (fk, hk) in f.iter().zip(&h) {
        let w = std::f64::consts::TAU * fk;
        let z = c(&model.stiffness_r) + c(&model.damping_r) * Complex::new(0.0, w)
            - c(&model.mass_r) * Complex::new(w * w, 0.0)
            - integrator_terms(&model, Complex::new(0.0, w)).0;
        let lu = z.lu();
        for (j, force) in spec.forces.iter().enumerate() {
            let g = &bt
                * model.structure.point_force(
                    force.body,
                    &force.point_m,
                    &force.direction.normalize(),
                );
            let x = lu.solve(&c(&DMatrix::from_column_slice(g.len(), 1, g.as_slice())));
            let acc = &rows * x.unwrap() * Complex::new(-w * w, 0.0);
            for o in 0..3 {
                let d = (hk[(o, nu + j)] - acc[(o, 0)]).norm();
                peak = peak.max(acc[(o, 0)].norm());
                worst = worst.max(d);
            }
        }
    }
    eprintln!("hammer FRF: max |difference| {worst:.2e} of a peak {peak:.2e} m/s² per N");
    assert!(worst < 1e-9 * peak, "{worst:e} vs peak {peak:e}");
}

/// The displacement and spring-force outputs per set-point against a direct second-order solve:
/// `z = Z⁻¹ (Bk + iω Bc − ω² Bm) u`, the rotation `R N z`, the spring force `−(k + iω c) d` with
/// `d = T N z − D_s u` (the screws carry no set-point in the servo model: `D_s = 0`). A
/// rotation is judged against 1 rad per m of set-point (it is ≤ 1e-4 of that here).
#[test]
fn state_space_displacement_and_force_outputs_equal_a_direct_solve() {
    use deltatwin::linear::state_space::Quantity;
    let model = twin_model(BaseSupport::RubberFeet);
    let spec = test_spec(&model);
    let ss = state_space(&model, &spec).unwrap();
    let c = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
    let bt = model.basis.transpose();
    let h_step = model.options.numerical_damping_step_s.unwrap_or(0.0);
    // Not below a few hertz: there a stiff spring's force per set-point is the inertial force
    // (a few N per m at 0.5 Hz) read as k × a deformation of 1e-8 m per m, which both solves
    // know to 8 digits only.
    for f in [5.0, 10.0, 41.5, 150.0] {
        let w = std::f64::consts::TAU * f;
        let iw = Complex::new(0.0, w);
        let h = &ss.freq_response(&[f]).unwrap()[0];
        let (zi, ri) = integrator_terms(&model, iw);
        let z = c(&model.stiffness_r) + c(&model.damping_r) * iw
            - c(&model.mass_r) * Complex::new(w * w, 0.0)
            - zi;
        let rhs = c(&(&bt * &model.input_stiffness)) + c(&(&bt * &model.input_damping)) * iw
            - c(&(&bt * &model.input_mass)) * Complex::new(w * w, 0.0)
            - ri;
        let q = c(&model.basis) * z.lu().solve(&rhs).unwrap();
        for (k, o) in spec.outputs.iter().enumerate() {
            let expected: Vec<Complex<f64>> = match &o.quantity {
                Quantity::Displacement(row) => {
                    let r = c(&DMatrix::from_row_slice(1, row.len(), row));
                    (&r * &q).iter().copied().collect()
                }
                Quantity::SpringForce { spring, axis } => {
                    let s = &model.structure.springs[*spring];
                    let t = model.structure.relative_rows(s.body1, s.body2, &s.frame);
                    let d = c(&t.rows(*axis, 1).into_owned()) * &q;
                    let kc = Complex::new(s.stiffness[*axis], 0.0)
                        + iw * (s.damping[*axis] + s.numerical_stiffness[*axis] * h_step);
                    d.iter().map(|v| -kc * v).collect()
                }
                Quantity::Acceleration(_) => continue,
            };
            let ours: Vec<Complex<f64>> = (0..3).map(|i| h[(k, i)] * -(w * w)).collect();
            let floor = if o.signal.unit == "rad" { 1.0 } else { 0.0 };
            let scale = expected.iter().map(|v| v.norm()).fold(floor, f64::max);
            for (a, b) in ours.iter().zip(&expected) {
                assert!(
                    (a - b).norm() <= 1e-9 * scale,
                    "{} at {f} Hz: {a} vs {b} (scale {scale:e})",
                    o.signal.name
                );
            }
        }
    }
}

#[test]
fn state_space_refuses_a_bad_step_and_a_bad_output_row() {
    let model = twin_model(BaseSupport::Anchored);
    let mut spec = test_spec(&model);
    let ss = state_space(&model, &spec).unwrap();
    for dt in [0.0, -1e-3, f64::NAN] {
        assert!(matches!(
            ss.discretize_zoh(dt),
            Err(LinearError::BadSamplingPeriod { .. })
        ));
    }
    let d = ss.discretize_zoh(1e-3).unwrap();
    assert!(matches!(
        d.discretize_zoh(1e-3),
        Err(LinearError::BadSamplingPeriod { .. })
    ));
    assert!(matches!(
        d.simulate(&[nalgebra::DVector::zeros(2)]),
        Err(LinearError::BadInputLength { .. })
    ));
    spec.outputs[0].quantity = deltatwin::linear::state_space::Quantity::Acceleration(vec![0.0; 5]);
    assert!(matches!(
        state_space(&model, &spec),
        Err(LinearError::BadOutputRow { .. })
    ));
}
