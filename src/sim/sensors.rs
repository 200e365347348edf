//! Sensors of the twin (thesis 3.1, 3.2): the platform-centre triaxial accelerometer, single-axis
//! accelerometers at the platform edges (X_y±, Y_x±, Z_x±, Z_y± of Tables 21–23), vertical
//! accelerometers on the three actuators, actuator and link axial forces — resampled from the
//! simulation rate to a lab rate (1024 or 2048 Hz) with an anti-alias filter.
//!
//! Edge positions are an assumption (Fig. 48 is not in the text): ±0.30 m from the centre on
//! the x and y axes, in the platform plane (the platform joints sit at 0.25 m).
//!
//! Anti-aliasing: a linear-phase windowed-sinc FIR (Blackman window) with its cut-off at 0.4 ×
//! the lab rate, applied at the simulation rate (zero-phase: the filter delay is removed), then
//! the filtered channels are sampled at the lab instants by linear interpolation (the filtered
//! content is below 0.4 f_lab ≪ f_sim, so interpolation adds < 1e-4 relative error).

use super::SimError;
use super::run::Run;
use nalgebra::{Rotation3, Vector3};
use serde::Serialize;

/// Assumed edge accelerometer distance from the platform centre, m.
pub const EDGE_OFFSET_M: f64 = 0.30;

/// Channels at the lab rate.
#[derive(Debug, Clone, Serialize)]
pub struct LabChannels {
    pub rate_hz: f64,
    pub time_s: Vec<f64>,
    /// Platform-centre triaxial accelerometer, m/s².
    pub centre_accel_mps2: Vec<[f64; 3]>,
    /// Edge accelerometers, m/s²: [X at y+, X at y−, Y at x+, Y at x−, Z at y+, Z at y−, Z at x+,
    /// Z at x−] (the naming of thesis Tables 21–23).
    pub edge_accel_mps2: Vec<[f64; 8]>,
    /// Vertical accelerometers on the three carriages, m/s².
    pub actuator_accel_mps2: Vec<[f64; 3]>,
    pub actuator_force_n: Vec<[f64; 3]>,
    pub link_axial_force_n: Vec<[f64; 3]>,
}

/// Blackman-windowed sinc low-pass, `taps` odd, cut-off `fc/fs` (normalised), unit DC gain.
fn lowpass(taps: usize, fc_over_fs: f64) -> Vec<f64> {
    let m = (taps - 1) as f64;
    let mut h: Vec<f64> = (0..taps)
        .map(|n| {
            let x = n as f64 - m / 2.0;
            let sinc = if x == 0.0 {
                2.0 * fc_over_fs
            } else {
                (std::f64::consts::TAU * fc_over_fs * x).sin() / (std::f64::consts::PI * x)
            };
            let w = 0.42 - 0.5 * (std::f64::consts::TAU * n as f64 / m).cos()
                + 0.08 * (2.0 * std::f64::consts::TAU * n as f64 / m).cos();
            sinc * w
        })
        .collect();
    let s: f64 = h.iter().sum();
    h.iter_mut().for_each(|v| *v /= s);
    h
}

/// Zero-phase FIR filtering (centred kernel, edges held at the end values).
fn filter(x: &[f64], h: &[f64]) -> Vec<f64> {
    let half = h.len() / 2;
    let n = x.len();
    (0..n)
        .map(|i| {
            let mut acc = 0.0;
            for (k, hk) in h.iter().enumerate() {
                let j = (i + k).saturating_sub(half).min(n - 1);
                acc += hk * x[j];
            }
            acc
        })
        .collect()
}

fn resample(t_sim: &[f64], x: &[f64], t_lab: &[f64]) -> Vec<f64> {
    let dt = t_sim[1] - t_sim[0];
    t_lab
        .iter()
        .map(|t| {
            let u = (t - t_sim[0]) / dt;
            let i = (u.floor() as usize).min(x.len() - 2);
            let f = u - i as f64;
            x[i] * (1.0 - f) + x[i + 1] * f
        })
        .collect()
}

/// Platform point acceleration from the recorded pose: second difference of
/// `tcp(t) + R(t) r0` (exact rigid-body kinematics of the sampled motion).
fn point_accel(run: &Run, r0: Vector3<f64>) -> Vec<[f64; 3]> {
    let dt = run.solver.dt_s;
    let pos: Vec<Vector3<f64>> = run
        .platform_displacement_m
        .iter()
        .zip(&run.platform_rotation_rad)
        .map(|(d, r)| Vector3::from(*d) + Rotation3::new(Vector3::from(*r)) * r0)
        .collect();
    let n = pos.len();
    (0..n)
        .map(|i| {
            let (a, b, c) = (pos[i.saturating_sub(1)], pos[i], pos[(i + 1).min(n - 1)]);
            ((a - b * 2.0 + c) / (dt * dt)).into()
        })
        .collect()
}

/// Build the lab-rate channels of a run.
pub fn lab_channels(run: &Run, rate_hz: f64) -> Result<LabChannels, SimError> {
    let f_sim = 1.0 / run.solver.dt_s;
    if !(rate_hz > 0.0 && rate_hz * 2.5 < f_sim) || run.time_s.len() < 4 {
        return Err(SimError::InvalidConfig {
            what: format!(
                "lab rate {rate_hz} Hz must be > 0 and below 0.4 × the simulation rate {f_sim} Hz, with ≥ 4 samples"
            ),
        });
    }
    // Kernel length: ~8 lab periods, odd.
    let taps = ((8.0 * f_sim / rate_hz) as usize) | 1;
    let h = lowpass(taps, 0.4 * rate_hz / f_sim);
    let t = &run.time_s;
    let duration = t[t.len() - 1] - t[0];
    let n_lab = (duration * rate_hz).floor() as usize + 1;
    let t_lab: Vec<f64> = (0..n_lab).map(|k| t[0] + k as f64 / rate_hz).collect();
    let chan = |x: Vec<f64>| resample(t, &filter(&x, &h), &t_lab);
    let cols3 = |v: &[[f64; 3]]| -> [Vec<f64>; 3] {
        std::array::from_fn(|k| chan(v.iter().map(|s| s[k]).collect()))
    };
    let rows3 = |c: [Vec<f64>; 3]| -> Vec<[f64; 3]> {
        (0..n_lab).map(|i| [c[0][i], c[1][i], c[2][i]]).collect()
    };
    let centre = rows3(cols3(&run.platform_accel_mps2));
    let e = EDGE_OFFSET_M;
    let pts = [
        (Vector3::new(0.0, e, 0.0), 0usize),
        (Vector3::new(0.0, -e, 0.0), 0),
        (Vector3::new(e, 0.0, 0.0), 1),
        (Vector3::new(-e, 0.0, 0.0), 1),
        (Vector3::new(0.0, e, 0.0), 2),
        (Vector3::new(0.0, -e, 0.0), 2),
        (Vector3::new(e, 0.0, 0.0), 2),
        (Vector3::new(-e, 0.0, 0.0), 2),
    ];
    let edges: Vec<Vec<f64>> = pts
        .iter()
        .map(|(r0, axis)| chan(point_accel(run, *r0).iter().map(|a| a[*axis]).collect()))
        .collect();
    let edge_rows = (0..n_lab)
        .map(|i| std::array::from_fn(|k| edges[k][i]))
        .collect();
    let dt = run.solver.dt_s;
    let zc = &run.carriage_z_m;
    let nz = zc.len();
    let carriage_acc: Vec<[f64; 3]> = (0..nz)
        .map(|i| {
            let (a, b, c) = (zc[i.saturating_sub(1)], zc[i], zc[(i + 1).min(nz - 1)]);
            std::array::from_fn(|k| (a[k] - 2.0 * b[k] + c[k]) / (dt * dt))
        })
        .collect();
    let actuator_accel_mps2 = rows3(cols3(&carriage_acc));
    let actuator_force_n = rows3(cols3(&run.actuator_force_n));
    let link_axial_force_n = rows3(cols3(&run.link_axial_force_n));
    Ok(LabChannels {
        rate_hz,
        time_s: t_lab.clone(),
        centre_accel_mps2: centre,
        edge_accel_mps2: edge_rows,
        actuator_accel_mps2,
        actuator_force_n,
        link_axial_force_n,
    })
}
