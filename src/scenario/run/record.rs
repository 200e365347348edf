//! A stage's channels into the recording: target and measured platform acceleration, the
//! per-chain slider, link and cardan channels, the edge accelerometers, body poses. Entity
//! paths are stable (`signals/...`, `machine/<URDF link>`, `payload/...`).

use super::{Channels, RunError};
use crate::record::Recorder;
use crate::signal::DriveTrajectory;

/// Log a simulated stretch: target and measured platform acceleration, slider set-points,
/// positions and forces, actuator accelerations, body poses.
pub(crate) fn log_channels(
    rec: &Recorder,
    ch: &Channels,
    traj: &DriveTrajectory,
    fs: f64,
    t0_s: f64,
) -> Result<(), RunError> {
    let n = ch.samples.min(traj.len());
    // Stages follow each other on the timeline: each starts where the previous ended.
    let t: Vec<f64> = (0..n).map(|k| t0_s + k as f64 / fs).collect();
    for (i, a) in ["x", "y", "z"].iter().enumerate() {
        rec.log_series(
            &format!("signals/target/accel_{a}"),
            &format!("target {a}"),
            &t,
            &traj.accel_mps2[i][..n],
        )?;
        if ch.platform_accel_mps2[i].len() >= n {
            rec.log_series(
                &format!("signals/platform/accel_{a}"),
                &format!("platform {a}"),
                &t,
                &ch.platform_accel_mps2[i][..n],
            )?;
        }
    }
    const CARDAN: [&str; 6] = ["fx", "fy", "fz", "mx", "my", "mz"];
    for i in 0..3 {
        let k = i + 1;
        // Per chain: (group, channel, label channel, samples); a channel the plant does not
        // provide (shorter than the run) is skipped.
        let mut chain: Vec<(&str, &str, &str, &Vec<f64>)> = vec![
            ("slider", "setpoint", "setpoint", &ch.slider_setpoint_m[i]),
            ("slider", "position", "position", &ch.slider_position_m[i]),
            ("slider", "force", "force", &ch.actuator_force_n[i]),
            ("slider", "accel", "accel", &ch.actuator_accel_mps2[i]),
            (
                "link",
                "axial_force",
                "axial force",
                &ch.link_axial_force_n[i],
            ),
        ];
        for (c, name) in CARDAN.iter().enumerate() {
            chain.push(("cardan", name, name, &ch.cardan_reaction[i][c]));
        }
        for (group, name, label, v) in chain {
            if v.len() >= n {
                rec.log_series(
                    &format!("signals/{group}/{k}/{name}"),
                    &format!("{group} {k} {label}"),
                    &t,
                    &v[..n],
                )?;
            }
        }
    }
    for (name, v) in &ch.edge_accel_mps2 {
        if v.len() >= n {
            let safe = name.replace('+', "p").replace('-', "m");
            rec.log_series(&format!("signals/edge/{safe}"), name, &t, &v[..n])?;
        }
    }
    if ch.pose_rate_hz > 0.0 {
        for (body, poses) in &ch.body_poses {
            // The plant records its first pose one pose interval after t = 0.
            let tp: Vec<f64> = (0..poses.len())
                .map(|k| t0_s + (k + 1) as f64 / ch.pose_rate_hz)
                .collect();
            let entity = if body.starts_with("payload/") {
                // Payload segments have no URDF visuals: draw each as a marker that moves with
                // its frame (logged static once; re-logging the same static data is harmless).
                rec.log_marker(&format!("{body}/marker"), 0.012, [0.9, 0.3, 0.3, 1.0])?;
                body.clone()
            } else {
                format!("machine/{body}")
            };
            rec.log_poses(&entity, &tp, poses)?;
        }
    }
    Ok(())
}
