//! A stage's channels into the recording: target and measured platform acceleration, the
//! per-chain slider, link and cardan channels, the edge accelerometers, the feet's ankle, body
//! poses. Entity
//! paths are stable (`signals/...`, `machine/<URDF link>`, `payload/...`).

use super::{Channels, RunError};
use crate::record::Recorder;
use crate::signal::DriveTrajectory;
use crate::signal::resample::Decimator;

/// The per-chain channels (slider, link, cardan) are recorded at the lab rate divided by this
/// factor, after the anti-alias FIR of [`Decimator`] (flat to 0.4 × the recorded rate): at the
/// lab's 1024 Hz that is 256 Hz, flat to 102 Hz, which keeps the thesis's 1–100 Hz band whole and
/// quarters what these 33 channels cost in the recording. The platform, target and edge
/// accelerometers stay at the lab rate: their content above 100 Hz is Table 10's.
pub const CHAIN_CHANNEL_DECIMATION: usize = 4;
/// The per-chain channels are decimated only where the recorded rate stays at least this high.
pub const CHAIN_CHANNEL_MIN_RATE_HZ: f64 = 256.0;

/// Log a simulated stretch: target and measured platform acceleration, the per-chain slider,
/// link and cardan channels, the edge accelerometers, body poses. Series that share a time
/// base are one entity each (one time column): `signals/accel/x_mps2` (target and platform;
/// likewise y, z), `signals/slider/{setpoint_m, position_m, force_n,
/// accel_mps2}` and `signals/link/axial_force_n` (chains 1, 2, 3), `signals/cardan/<k>/force_n`
/// and `moment_nm` (x, y, z in the actuator frame), `signals/edge/accel_mps2` (every edge
/// accelerometer), `signals/ankle/accel_mps2` (the feet's ankle, with a foot-ankle payload).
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
        let target = &traj.accel_mps2[i][..n];
        let entity = format!("signals/accel/{a}_mps2");
        match ch.platform_accel_mps2[i].get(..n) {
            Some(platform) => {
                rec.log_series_group(&entity, &["target", "platform"], &t, &[target, platform])?
            }
            None => rec.log_series_group(&entity, &["target"], &t, &[target])?,
        }
    }
    log_chain_channels(rec, ch, n, fs, t0_s)?;
    let (names, edges): (Vec<&str>, Vec<&[f64]>) = ch
        .edge_accel_mps2
        .iter()
        .filter(|(_, v)| v.len() >= n)
        .map(|(name, v)| (name.as_str(), &v[..n]))
        .unzip();
    if !edges.is_empty() {
        rec.log_series_group("signals/edge/accel_mps2", &names, &t, &edges)?;
    }
    if let Some(ankle) = ch.ankle_accel_mps2.as_ref().and_then(|a| whole(a, n)) {
        rec.log_series_group("signals/ankle/accel_mps2", &["x", "y", "z"], &t, &ankle)?;
    }
    log_poses(rec, ch, t0_s)
}

/// The first `n` samples of each channel, or `None` when the plant does not provide one of them
/// (shorter than the run).
fn whole(channels: &[Vec<f64>], n: usize) -> Option<Vec<&[f64]>> {
    channels
        .iter()
        .map(|v| v.get(..n))
        .collect::<Option<Vec<_>>>()
}

/// The per-chain channels, decimated by [`CHAIN_CHANNEL_DECIMATION`] where the rate allows.
fn log_chain_channels(
    rec: &Recorder,
    ch: &Channels,
    n: usize,
    fs: f64,
    t0_s: f64,
) -> Result<(), RunError> {
    let factor = if fs / CHAIN_CHANNEL_DECIMATION as f64 >= CHAIN_CHANNEL_MIN_RATE_HZ {
        CHAIN_CHANNEL_DECIMATION
    } else {
        1
    };
    let dec = Decimator::new(factor)?;
    let t: Vec<f64> = (0..n.div_ceil(factor))
        .map(|k| t0_s + (k * factor) as f64 / fs)
        .collect();
    let down = |v: &[f64]| dec.apply(v);
    let chains = ["1", "2", "3"];
    let groups: [(&str, &[Vec<f64>; 3]); 5] = [
        ("signals/slider/setpoint_m", &ch.slider_setpoint_m),
        ("signals/slider/position_m", &ch.slider_position_m),
        ("signals/slider/force_n", &ch.actuator_force_n),
        ("signals/slider/accel_mps2", &ch.actuator_accel_mps2),
        ("signals/link/axial_force_n", &ch.link_axial_force_n),
    ];
    for (entity, channels) in groups {
        if let Some(v) = whole(channels, n) {
            let d: Vec<Vec<f64>> = v.iter().map(|x| down(x)).collect();
            let refs: Vec<&[f64]> = d.iter().map(Vec::as_slice).collect();
            rec.log_series_group(entity, &chains, &t, &refs)?;
        }
    }
    // The cardans' outer-axis friction torques (the Dahl elements), one series per joint.
    let friction = &ch.cardan_friction_torque_nm;
    if !friction.is_empty() && friction.iter().all(|(_, v)| v.len() >= n) {
        let names: Vec<&str> = friction.iter().map(|(name, _)| name.as_str()).collect();
        let d: Vec<Vec<f64>> = friction.iter().map(|(_, x)| down(&x[..n])).collect();
        let refs: Vec<&[f64]> = d.iter().map(Vec::as_slice).collect();
        rec.log_series_group("signals/cardan/friction_torque_nm", &names, &t, &refs)?;
    }
    for (i, reaction) in ch.cardan_reaction.iter().enumerate() {
        for (what, names, range) in [
            ("force_n", ["fx", "fy", "fz"], 0..3),
            ("moment_nm", ["mx", "my", "mz"], 3..6),
        ] {
            if let Some(v) = whole(&reaction[range], n) {
                let d: Vec<Vec<f64>> = v.iter().map(|x| down(x)).collect();
                let refs: Vec<&[f64]> = d.iter().map(Vec::as_slice).collect();
                rec.log_series_group(
                    &format!("signals/cardan/{}/{what}", i + 1),
                    &names,
                    &t,
                    &refs,
                )?;
            }
        }
    }
    Ok(())
}

/// Body poses at the plant's pose rate.
fn log_poses(rec: &Recorder, ch: &Channels, t0_s: f64) -> Result<(), RunError> {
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
