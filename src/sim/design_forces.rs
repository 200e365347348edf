//! The design-force study of thesis 2.2: 25 sets × 2 s three-axis multisine (0.5–30 Hz,
//! `10 m/s² / N_harmonics` per harmonic, vertical × 1.5, random phases, `Δf = 1/T`), exact double
//! integration, IK → slider set-points, rigid machine with a 20 kg platform and a 200 kg rigid
//! payload; outputs the max RMS actuator force (thesis 955 N), the max link axial force
//! (thesis 3.70 kN) and the maxima of the joint reactions (thesis Table 3).
//!
//! Reactions for Table 3 are taken at the slider-side cardan's outer revolute (carriage → cross,
//! the joint next to "the actuator"), as the force and torque the carriage applies to the cross,
//! in the actuator frame: x radial (outwards), y tangential (the revolute axis), z vertical.
//! The thesis does not say which joint or frame its Table 3 uses.
//!
//! Every set is independent: they run in parallel (rayon) and are collected in set order, so
//! the report is bit-identical whatever the thread count.

use super::config::{RigidPayload, TwinConfig};
use super::periodic::{PeriodicRecord, record_periodic, rms};
use super::{SimError, SolverSettings};
use crate::kinematics::dynamics::PlatformState;
use crate::model::Machine;
use crate::signal::analytic::Multisine;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::Serialize;

/// Thesis 2.2 figures the study is compared with.
pub const THESIS_MAX_RMS_ACTUATOR_N: f64 = 955.0;
pub const THESIS_MAX_LINK_AXIAL_N: f64 = 3700.0;
/// Table 3: Fx, Fy, Fz (N), Mx, My, Mz (N·m).
pub const THESIS_TABLE3: [f64; 6] = [1916.0, 1908.0, 282.0, 148.0, 181.0, 320.0];

/// Options of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignForceOptions {
    pub sets: usize,
    /// Seed of set `k` is `seed + k`.
    pub seed: u64,
    pub duration_s: f64,
    pub f_min_hz: f64,
    pub f_max_hz: f64,
    /// Fade-in before the recorded period, s.
    pub lead_in_s: f64,
    pub twin: TwinConfig,
    /// Evaluate the independent rigid inverse dynamics every `check_stride` samples (0: never).
    pub check_stride: usize,
}

impl DesignForceOptions {
    /// The thesis setting: 25 sets, 2 s, 0.5–30 Hz, 20 kg platform + 200 kg payload with its
    /// CoM assumed at the TCP (the Adams model's "additional mass" most plausibly sat on the
    /// platform; the height changes only cardan moments, see the module doc of
    /// [`crate::kinematics::dynamics`]).
    pub fn thesis() -> Self {
        Self {
            sets: 25,
            seed: 2_2,
            duration_s: 2.0,
            f_min_hz: 0.5,
            f_max_hz: 30.0,
            lead_in_s: 0.5,
            twin: TwinConfig::design(RigidPayload::block(200.0, 0.0)),
            check_stride: 16,
        }
    }
}

/// Maxima of |component| of the lower-cardan reaction (actuator frame), N and N·m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct ReactionMaxima {
    pub fx_n: f64,
    pub fy_n: f64,
    pub fz_n: f64,
    pub mx_nm: f64,
    pub my_nm: f64,
    pub mz_nm: f64,
}

impl ReactionMaxima {
    fn max(self, o: Self) -> Self {
        Self {
            fx_n: self.fx_n.max(o.fx_n),
            fy_n: self.fy_n.max(o.fy_n),
            fz_n: self.fz_n.max(o.fz_n),
            mx_nm: self.mx_nm.max(o.mx_nm),
            my_nm: self.my_nm.max(o.my_nm),
            mz_nm: self.mz_nm.max(o.mz_nm),
        }
    }
    fn as_array(&self) -> [f64; 6] {
        [
            self.fx_n, self.fy_n, self.fz_n, self.mx_nm, self.my_nm, self.mz_nm,
        ]
    }
}

/// Results of one set.
#[derive(Debug, Clone, Serialize)]
pub struct SetResult {
    pub set: usize,
    pub seed: u64,
    pub rms_actuator_force_n: [f64; 3],
    pub max_abs_actuator_force_n: f64,
    pub max_abs_link_axial_force_n: f64,
    /// Actuator frame: x radial, y tangential (the pin axis), z vertical.
    pub lower_cardan_max: ReactionMaxima,
    /// Pin frame: z along the outer pin (tangential), x along the link's projection on the plane
    /// normal to the pin, y = z × x (the Adams convention of a revolute's J marker, z = axis).
    pub lower_cardan_pin_max: ReactionMaxima,
    /// RMS actuator forces of the independent rigid inverse dynamics (same samples, strided).
    pub id_rms_actuator_force_n: [f64; 3],
    /// RMS of (twin − inverse dynamics) / RMS of inverse dynamics, per actuator, on the strided
    /// samples.
    pub id_relative_rms_error: [f64; 3],
    pub peak_displacement_m: [f64; 3],
    pub peak_stroke_m: [f64; 3],
    pub peak_swing_deg: [f64; 3],
    pub max_platform_rotation_rad: f64,
    pub max_anchor_error_m: f64,
}

/// The study's report.
#[derive(Debug, Clone, Serialize)]
pub struct DesignForceReport {
    pub options: DesignForceOptions,
    pub solver: SolverSettings,
    pub platform_body_mass_kg: f64,
    pub sets: Vec<SetResult>,
    pub max_rms_actuator_force_n: f64,
    pub max_link_axial_force_n: f64,
    /// Maxima at the slider-side cardan, actuator frame (Fx, Fy, Fz N; Mx, My, Mz N·m).
    pub table3_twin: [f64; 6],
    /// The same maxima in the pin frame (see [`SetResult::lower_cardan_pin_max`]).
    pub table3_twin_pin_frame: [f64; 6],
    pub thesis_max_rms_actuator_force_n: f64,
    pub thesis_max_link_axial_force_n: f64,
    pub thesis_table3: [f64; 6],
    pub max_id_relative_rms_error: f64,
}

/// Evaluate one set from its recorded run.
fn evaluate(
    machine: &Machine,
    set: usize,
    seed: u64,
    sig: &Multisine,
    run: &PeriodicRecord,
    opts: &DesignForceOptions,
    twin_delta: &crate::kinematics::dynamics::RigidDelta,
) -> Result<SetResult, SimError> {
    let mut lower = ReactionMaxima::default();
    let mut pin = ReactionMaxima::default();
    for (k, sample) in run.lower_cardan.iter().enumerate() {
        for (i, r) in sample.iter().enumerate() {
            let [ex, ey, ez] = machine.geometry.actuator_frame(i);
            let f = Vector3::from(r.force_n);
            let t = Vector3::from(r.torque_nm);
            let u = Vector3::from(run.link_unit[k][i]);
            let px = (u - ey * u.dot(&ey)).normalize();
            let py = ey.cross(&px);
            pin = pin.max(ReactionMaxima {
                fx_n: f.dot(&px).abs(),
                fy_n: f.dot(&py).abs(),
                fz_n: f.dot(&ey).abs(),
                mx_nm: t.dot(&px).abs(),
                my_nm: t.dot(&py).abs(),
                mz_nm: t.dot(&ey).abs(),
            });
            lower = lower.max(ReactionMaxima {
                fx_n: f.dot(&ex).abs(),
                fy_n: f.dot(&ey).abs(),
                fz_n: f.dot(&ez).abs(),
                mx_nm: t.dot(&ex).abs(),
                my_nm: t.dot(&ey).abs(),
                mz_nm: t.dot(&ez).abs(),
            });
        }
    }
    let rms_f: [f64; 3] = std::array::from_fn(|i| rms(run.actuator_force_n.iter().map(|f| f[i])));
    let max_f = run
        .actuator_force_n
        .iter()
        .flat_map(|f| f.iter().map(|v| v.abs()))
        .fold(0.0, f64::max);
    let max_link = run
        .link_axial_force_n
        .iter()
        .flat_map(|f| f.iter().map(|v| v.abs()))
        .fold(0.0, f64::max);
    let mut id_rms = [0.0; 3];
    let mut id_err = [0.0; 3];
    if opts.check_stride > 0 {
        let home = machine.home_platform_m;
        let mut ref_sq = [0.0; 3];
        let mut err_sq = [0.0; 3];
        let mut n = 0usize;
        for k in (0..run.time_s.len()).step_by(opts.check_stride) {
            let t = run.time_s[k];
            let s = PlatformState {
                p_m: home + sig.displacement_m(t),
                v_mps: sig.velocity_mps(t),
                a_mps2: sig.accel_mps2(t),
            };
            let f = twin_delta
                .actuator_forces_n(&s)
                .map_err(|source| SimError::Trajectory { time_s: t, source })?;
            for i in 0..3 {
                ref_sq[i] += f[i] * f[i];
                err_sq[i] += (run.actuator_force_n[k][i] - f[i]).powi(2);
            }
            n += 1;
        }
        for i in 0..3 {
            id_rms[i] = (ref_sq[i] / n as f64).sqrt();
            id_err[i] = (err_sq[i] / ref_sq[i]).sqrt();
        }
    }
    let max_rot = run
        .platform_rotation_rad
        .iter()
        .map(|r| Vector3::from(*r).norm())
        .fold(0.0, f64::max);
    Ok(SetResult {
        set,
        seed,
        rms_actuator_force_n: rms_f,
        max_abs_actuator_force_n: max_f,
        max_abs_link_axial_force_n: max_link,
        lower_cardan_max: lower,
        lower_cardan_pin_max: pin,
        id_rms_actuator_force_n: id_rms,
        id_relative_rms_error: id_err,
        peak_displacement_m: run.peak_displacement_m,
        peak_stroke_m: run.peak_stroke_m,
        peak_swing_deg: run.peak_swing_rad.map(f64::to_degrees),
        max_platform_rotation_rad: max_rot,
        max_anchor_error_m: run.max_anchor_error_m,
    })
}

/// Run the study (sets in parallel, collected in order).
pub fn design_force_study(
    machine: &Machine,
    opts: &DesignForceOptions,
) -> Result<DesignForceReport, SimError> {
    if opts.sets == 0
        || opts.duration_s.is_nan()
        || opts.duration_s <= 0.0
        || opts.f_max_hz.partial_cmp(&opts.f_min_hz) != Some(std::cmp::Ordering::Greater)
    {
        return Err(SimError::InvalidStudy {
            sets: opts.sets,
            duration_s: opts.duration_s,
            f_min_hz: opts.f_min_hz,
            f_max_hz: opts.f_max_hz,
        });
    }
    let probe = super::Twin::new(machine, &opts.twin)?;
    let delta = probe.rigid_delta().clone();
    let platform_mass = probe.rigid_delta().platform.mass_kg;
    drop(probe);
    let sets: Vec<SetResult> = (0..opts.sets)
        .into_par_iter()
        .map(|k| {
            let seed = opts.seed + k as u64;
            let sig = Multisine::design_2_2(seed, opts.duration_s, opts.f_min_hz, opts.f_max_hz);
            let run = record_periodic(
                machine,
                &opts.twin,
                &sig,
                opts.duration_s,
                1,
                opts.lead_in_s,
            )?;
            evaluate(machine, k, seed, &sig, &run, opts, &delta)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let max_rms = sets
        .iter()
        .flat_map(|s| s.rms_actuator_force_n)
        .fold(0.0, f64::max);
    let max_link = sets
        .iter()
        .map(|s| s.max_abs_link_axial_force_n)
        .fold(0.0, f64::max);
    let table = sets
        .iter()
        .map(|s| s.lower_cardan_max)
        .fold(ReactionMaxima::default(), ReactionMaxima::max);
    let table_pin = sets
        .iter()
        .map(|s| s.lower_cardan_pin_max)
        .fold(ReactionMaxima::default(), ReactionMaxima::max);
    let max_err = sets
        .iter()
        .flat_map(|s| s.id_relative_rms_error)
        .fold(0.0, f64::max);
    Ok(DesignForceReport {
        options: opts.clone(),
        solver: opts.twin.solver,
        platform_body_mass_kg: platform_mass,
        sets,
        max_rms_actuator_force_n: max_rms,
        max_link_axial_force_n: max_link,
        table3_twin: table.as_array(),
        table3_twin_pin_frame: table_pin.as_array(),
        thesis_max_rms_actuator_force_n: THESIS_MAX_RMS_ACTUATOR_N,
        thesis_max_link_axial_force_n: THESIS_MAX_LINK_AXIAL_N,
        thesis_table3: THESIS_TABLE3,
        max_id_relative_rms_error: max_err,
    })
}
