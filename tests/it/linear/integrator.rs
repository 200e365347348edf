//! `linear::Integrator` (a PI servo's integral action) on a case with a closed form: a mass on a
//! guided spring-damper whose ground end is a displacement input, plus an integrator on the
//! spring's axis. Force on the mass `f = −k d − c ḋ − g y`, `ẏ = d`, `d = x − u`:
//! `m s³ + c s² + k s + g = 0` at rest input, `X/U = (c s + k + g/s) / (m s² + c s + k + g/s)`.
//! The poles are checked against the companion matrix of that cubic, the FRF against the ratio,
//! the statics against the equilibrium (the integrator holds `d = 0` and carries the load), and
//! the state-space and discrete forms against the same ratio.

use deltatwin::linear::state_space::{Output, Quantity, Signal, StateSpaceSpec};
use deltatwin::linear::{
    DiscreteModel, LinearError, LinearOptions, Structure, assemble, frf, modes, state_space,
};
use nalgebra::{Complex, DMatrix, DVector, Vector3};
use std::f64::consts::TAU;

const M_KG: f64 = 4.0;
const K_NPM: f64 = 4.0e4;
const C_NSPM: f64 = 200.0;
const G_NPMS: f64 = 1.0e6;

fn structure() -> Structure {
    super::guided_mass(K_NPM, C_NSPM, 0.0, true)
}

/// The structure with its integrator: the spring's axis, gain `gain`, leak `leak_per_s`.
fn with_integrator(gain: f64, leak_per_s: f64) -> Structure {
    let mut s = structure();
    let mut i = s.spring_axis_integrator("integral", 0, 2, gain).unwrap();
    i.leak_per_s = leak_per_s;
    s.integrators.push(i);
    s
}

fn model() -> deltatwin::linear::LinearModel {
    assemble(&with_integrator(G_NPMS, 0.0), LinearOptions::default()).unwrap()
}

/// X/U of the closed form at `w` rad/s.
fn ratio(w: f64) -> Complex<f64> {
    let s = Complex::new(0.0, w);
    let num = s * C_NSPM + K_NPM + G_NPMS / s;
    num / (s * s * M_KG + num)
}

#[test]
fn integrator_poles_are_the_roots_of_the_cubic() {
    // Companion matrix of s³ + (c/m) s² + (k/m) s + g/m.
    let a = DMatrix::from_row_slice(
        3,
        3,
        &[
            0.0,
            1.0,
            0.0,
            0.0,
            0.0,
            1.0,
            -G_NPMS / M_KG,
            -K_NPM / M_KG,
            -C_NSPM / M_KG,
        ],
    );
    let roots = a.complex_eigenvalues();
    let pair = roots.iter().find(|r| r.im > 0.0).expect("a complex pair");
    let real = roots.iter().find(|r| r.im == 0.0).expect("a real root");
    assert!(real.re < 0.0 && pair.re < 0.0, "the closed form is stable");
    let md = modes(&model(), None).unwrap();
    assert_eq!(
        md.len(),
        1,
        "one oscillating mode (the real pole is not a mode)"
    );
    let (f_hz, zeta) = (pair.norm() / TAU, -pair.re / pair.norm());
    eprintln!(
        "pair {f_hz:.6} Hz ζ {zeta:.6}, real root {:.3} 1/s; ours {:.6} Hz ζ {:.6}",
        real.re, md[0].freq_hz, md[0].damping_ratio
    );
    assert!((md[0].freq_hz / f_hz - 1.0).abs() < 1e-9);
    assert!((md[0].damping_ratio / zeta - 1.0).abs() < 1e-9);
}

#[test]
fn integrator_frf_is_the_closed_form() {
    let m = model();
    let f: Vec<f64> = (0..60).map(|k| 0.5 + 2.0 * k as f64).collect();
    let h = frf(&m, &f).unwrap();
    for (fk, hk) in f.iter().zip(&h) {
        let w = TAU * fk;
        let want = ratio(w) * -(w * w);
        let got = hk[(2, 0)];
        assert!(
            (got - want).norm() < 1e-10 * want.norm(),
            "{fk} Hz: {got} vs {want}"
        );
    }
    // DC: an acceleration response is 0 (the integrator's 1/(iω) is not evaluated).
    let dc = frf(&m, &[0.0, 1.0]).unwrap();
    assert_eq!(dc[0][(2, 0)], Complex::new(0.0, 0.0));
}

#[test]
fn integrator_holds_the_static_deformation_at_zero_and_carries_the_load() {
    let m = model();
    let s = &m.structure;
    let f_n = 50.0;
    let f = s.point_force(Some(0), &s.bodies[0].com_m, &Vector3::new(0.0, 0.0, f_n));
    let (q, y) = m.static_state(&f, &[1.0e-3]).unwrap();
    let z = (s.point_rows(Some(0), &s.bodies[0].com_m) * &q)[2];
    // d = x − u = 0; the load f = g y (the spring carries nothing).
    assert!((z - 1.0e-3).abs() < 1e-15, "x {z}");
    assert!((y[0] - f_n / G_NPMS).abs() < 1e-15, "y {}", y[0]);
    // A leaky integrator carries part: d = λ y, f = k d + g y.
    let leak = 10.0;
    let ml = assemble(&with_integrator(G_NPMS, leak), LinearOptions::default()).unwrap();
    let (q, y) = ml.static_state(&f, &[0.0]).unwrap();
    let z = (s.point_rows(Some(0), &s.bodies[0].com_m) * &q)[2];
    let d_want = f_n / (K_NPM + G_NPMS / leak);
    assert!((z - d_want).abs() < 1e-12 * d_want, "d {z} vs {d_want}");
    assert!((y[0] - d_want / leak).abs() < 1e-12 * d_want / leak);
}

fn accel_spec(m: &deltatwin::linear::LinearModel) -> StateSpaceSpec {
    let row: Vec<f64> = m.coordinates.row(2).iter().copied().collect();
    StateSpaceSpec {
        forces: vec![],
        outputs: vec![
            Output {
                signal: Signal::new("x accel", "m/s^2"),
                quantity: Quantity::Acceleration(row),
            },
            Output {
                signal: Signal::new("loop force", "N"),
                quantity: Quantity::SpringForce { spring: 0, axis: 2 },
            },
        ],
    }
}

#[test]
fn integrator_state_space_is_the_closed_form() {
    let m = model();
    let ss = state_space(&m, &accel_spec(&m)).unwrap();
    assert_eq!(ss.a.nrows(), 2 + 2 + 1, "w, ẇ, u, u̇ and the integrator");
    assert_eq!(ss.states.last().unwrap(), "integral state");
    let f: Vec<f64> = (1..40).map(|k| 1.5 * k as f64).collect();
    let h = ss.freq_response(&f).unwrap();
    for (fk, hk) in f.iter().zip(&h) {
        let w = TAU * fk;
        // Input: the set-point's acceleration, so U = A / (−ω²).
        let x_per_a = ratio(w) / -(w * w);
        let got = hk[(0, 0)];
        let want = x_per_a * -(w * w);
        assert!((got - want).norm() < 1e-9 * want.norm(), "{fk} Hz accel");
        // The loop's force on the mass −(k + iωc + g/(iω)) (X − U) = m ẍ.
        let force = hk[(1, 0)];
        let want_f = want * M_KG;
        assert!(
            (force - want_f).norm() < 1e-9 * want_f.norm(),
            "{fk} Hz force"
        );
    }
}

#[test]
fn integrator_discrete_model_follows_a_sine_as_the_closed_form() {
    let m = model();
    let h = 1.0e-3;
    let dm = DiscreteModel::new(&m, h).unwrap();
    assert_eq!(dm.state_len(), 3);
    let w = TAU * 5.0;
    let sample = |t: f64| {
        DVector::from_row_slice(&[(w * t).sin(), w * (w * t).cos(), -w * w * (w * t).sin()])
    };
    let pos = dm.position(&m.coordinates.rows(2, 1).into_owned());
    let mut x = dm.state_at_rest(&DVector::zeros(6), &DVector::zeros(1), &[0.0]);
    let mut tmp = x.clone();
    let n = 4000;
    let mut worst: f64 = 0.0;
    let want = ratio(w);
    let mut out = DVector::zeros(1);
    for k in 0..n {
        let (s0, s1) = (sample(k as f64 * h), sample((k + 1) as f64 * h));
        dm.step(&mut x, &s0, &s1, &mut tmp);
        let t = (k + 1) as f64 * h;
        if t > 2.0 {
            pos.eval_into(&x, &s1, &mut out);
            let steady = (want * Complex::from_polar(1.0, w * t)).im;
            worst = worst.max((out[0] - steady).abs());
        }
    }
    eprintln!("discrete vs closed form, steady state: worst {worst:.1e} m per m");
    assert!(worst < 1e-7, "{worst:e}");
}

#[test]
fn integrator_with_a_bad_axis_leak_or_row_is_refused() {
    let s = structure();
    let e = s.spring_axis_integrator("i", 3, 2, 1.0).unwrap_err();
    assert!(
        matches!(
            e,
            LinearError::BadIntegrator {
                field: "spring axis",
                ..
            }
        ),
        "{e}"
    );
    let e = s.spring_axis_integrator("i", 0, 6, 1.0).unwrap_err();
    assert!(
        matches!(
            e,
            LinearError::BadIntegrator {
                field: "spring axis",
                ..
            }
        ),
        "{e}"
    );
    let bad_leak = with_integrator(G_NPMS, -1.0);
    let e = assemble(&bad_leak, LinearOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            LinearError::BadIntegrator {
                field: "leak_per_s",
                ..
            }
        ),
        "{e}"
    );
    let mut short = with_integrator(G_NPMS, 0.0);
    short.integrators[0].force.pop();
    let e = assemble(&short, LinearOptions::default()).unwrap_err();
    assert!(
        matches!(e, LinearError::BadIntegrator { field: "force", .. }),
        "{e}"
    );
    let mut nan = with_integrator(f64::NAN, 0.0);
    nan.integrators[0].output = None;
    let e = assemble(&nan, LinearOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            LinearError::BadIntegrator {
                field: "a value",
                ..
            }
        ),
        "{e}"
    );
}
