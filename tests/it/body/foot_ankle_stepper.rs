//! The discrete-time stepper against the analytic FRF (eq 4.11 and the apparent mass): a sine
//! ground displacement's steady-state response must equal T(Ω) and the ground force must equal
//! the analytic force within 1 % (complex relative error, so modulus and phase together).

use crate::common::table25_foot;
use deltatwin::body::foot_ankle::*;
use std::f64::consts::PI;

/// Steady-state complex amplitudes (per metre of ground displacement) of y1..y5 and of the
/// contact force, from a time run: settle, then project on sin/cos over whole periods.
fn stepped_response(m: &FootAnkleModel, freq_hz: f64, dt_s: f64) -> ([C64; 5], C64) {
    let mut s = FootAnkleStepper::new(m, dt_s).unwrap();
    let amp_m = 1e-4;
    let w = 2.0 * PI * freq_hz;
    let per_period = (1.0 / (freq_hz * dt_s)).round() as usize;
    assert!((per_period as f64 * freq_hz * dt_s - 1.0).abs() < 1e-9);
    let settle_steps = (3.0 / dt_s) as usize;
    let periods = (1.0 * freq_hz).ceil() as usize;
    let total = settle_steps + periods * per_period;
    let mut acc = [[0.0f64; 2]; 6];
    for k in 1..=total {
        let t = k as f64 * dt_s;
        let g = GroundMotion {
            disp_m: amp_m * (w * t).sin(),
            vel_m_per_s: amp_m * w * (w * t).cos(),
            acc_m_per_s2: -amp_m * w * w * (w * t).sin(),
        };
        let out = s.step(g);
        if k > settle_steps {
            let (sn, cs) = (w * t).sin_cos();
            for (i, v) in out
                .outputs_m
                .iter()
                .chain(std::iter::once(&out.contact_force_n))
                .enumerate()
            {
                acc[i][0] += v * sn;
                acc[i][1] += v * cs;
            }
        }
    }
    let n = (periods * per_period) as f64;
    // y = |T| A sin(ωt + φ) = Im(T A e^{iωt}) → T = (2/N)(Σ y sin + i Σ y cos) / A.
    let c = |i: usize| C64::new(acc[i][0], acc[i][1]) * (2.0 / n) / amp_m;
    ([c(0), c(1), c(2), c(3), c(4)], c(5))
}

#[test]
fn stepper_steady_state_equals_frf_within_1_percent() {
    for conv in [
        RelativeAngleConvention::SubtractedAnkle,
        RelativeAngleConvention::Geometric,
    ] {
        let m = table25_foot(ModelOptions {
            convention: conv,
            ..Default::default()
        });
        for freq_hz in [2.0, 5.0, 20.0, 50.0, 100.0] {
            let (t, force) = stepped_response(&m, freq_hz, 1e-4);
            let frf = m.frf(freq_hz).unwrap();
            for (k, (tk, fk)) in t.iter().zip(&frf.transmissibility).enumerate() {
                let err = (tk - fk).norm() / fk.norm();
                assert!(
                    err < 0.01,
                    "{conv:?} {freq_hz} Hz T{}: stepped {tk} vs FRF {fk} (rel {err:.2e})",
                    k + 1
                );
            }
            let t_err = t
                .iter()
                .zip(&frf.transmissibility)
                .map(|(a, b)| (a - b).norm() / b.norm())
                .fold(0.0, f64::max);
            let f_frf: C64 = frf.ground_force_per_m.iter().sum();
            let err = (force - f_frf).norm() / f_frf.norm();
            assert!(
                err < 0.01,
                "{conv:?} {freq_hz} Hz force: stepped {force} vs FRF {f_frf} (rel {err:.2e})"
            );
            // The apparent mass from the stepped force, as the coupling will measure it.
            let w = 2.0 * PI * freq_hz;
            let am = force / (-w * w * m.static_mass_kg());
            assert!((am - frf.apparent_mass).norm() / frf.apparent_mass.norm() < 0.01);
            eprintln!(
                "{conv:?} {freq_hz:>5} Hz: max T rel err {t_err:.2e}, force rel err {err:.2e}"
            );
        }
    }
}
