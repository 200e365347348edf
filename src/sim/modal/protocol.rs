//! The virtual EMA's protocol (thesis 3.1.3; the lab's EMA of 2.3/3.1): the hammer hits, the
//! settings, the response coordinates (the platform's and the structure's rigid-body
//! coordinates) and one simulated test: the machine at rest under the servo's home set-points,
//! then a half-sine force pulse at a point of the platform or the base (see [`super`] for how the
//! protocol differs from the lab's); at home or at a pose of the workspace
//! ([`ModalOptions::pose_offset_m`]).
//!
//! Owns the hit set, [`ModalOptions`] and the steps of one run. Uses [`super::super::Twin`],
//! [`super::super::payload::PointForce`] and [`super::super::pose`] (the move to a pose).

use super::super::payload::PointForce;
use super::super::pose::{PoseMove, move_to_pose};
use super::super::{SimError, Twin, TwinConfig};
use crate::model::Machine;
use nalgebra::Vector3;
use serde::Serialize;

/// The struck body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Struck {
    Platform,
    Base,
}

/// One hammer hit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hit {
    pub name: String,
    pub body: Struck,
    /// Impact point, world, at home, m.
    pub point_m: [f64; 3],
    /// Force direction, world (normalised before use).
    pub direction: [f64; 3],
}

impl Hit {
    /// The default hit set: two oblique hits at the platform edge (they excite its six rigid-body
    /// motions), and two on the structure (at the top of actuator 1's column and on a base corner).
    pub fn default_set(machine: &Machine) -> Vec<Hit> {
        let p = machine.home_platform_m;
        vec![
            Hit {
                name: "platform edge +x, oblique".into(),
                body: Struck::Platform,
                point_m: [p.x + 0.25, p.y + 0.10, p.z],
                direction: [0.4, 1.0, -0.8],
            },
            Hit {
                name: "platform edge +y, oblique".into(),
                body: Struck::Platform,
                point_m: [p.x - 0.10, p.y + 0.25, p.z],
                direction: [1.0, -0.3, -0.6],
            },
            Hit {
                name: "structure, column top".into(),
                body: Struck::Base,
                point_m: [0.51, 0.05, 0.70],
                direction: [0.3, 1.0, -0.2],
            },
            Hit {
                name: "structure, base corner".into(),
                body: Struck::Base,
                point_m: [-0.55, -0.55, 0.03],
                direction: [1.0, 0.6, -0.5],
            },
        ]
    }
}

/// Protocol settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModalOptions {
    pub peak_force_n: f64,
    pub pulse_s: f64,
    /// Rest before the hit (the static sag on the feet and the servo settle), s.
    pub settle_s: f64,
    /// Record after the hit, s (resolution 1/record).
    pub record_s: f64,
    /// Band of the modes reported, Hz.
    pub band_hz: [f64; 2],
    /// Highest line of the modal fit, Hz (from `band_hz[0]`; at least `band_hz[1]`): the fit
    /// reaches past the band so that the heavily damped modes above it are fitted as poles
    /// instead of leaking into the residues of the band's own heavily damped modes. On the
    /// calibrated feet the modes just above 200 Hz (240 / 243 Hz, ζ 0.15–0.19) are 40–50 Hz
    /// wide. The rapier twin against its linear model (`sim::linear::modes_match_rapier_ema_on_
    /// feet`), residues channel by channel: fitted to 200 Hz the rocking pair's shapes (85 /
    /// 91 Hz, ζ 0.21) read MAC 0.48 / 0.07 and the 148 Hz mode's 0.66, with the same poles to
    /// 1e-5; to 500 Hz 1.000 / 1.000 / 1.000. With the participations
    /// (`modal_fit::lsfd_with_participation`, the default since): to 200 Hz 0.997 / 0.995 /
    /// 0.901, to 500 Hz ≥ 0.998 for every mode below 150 Hz.
    pub fit_top_hz: f64,
    /// Characteristic radius converting rotations to displacements for peak picking and
    /// labels, m (the platform edge accelerometers sit at 0.30 m).
    pub radius_m: f64,
    /// The pose tested: the platform's offset from home, m (inside the nominal workspace).
    /// Away from home the settling time is spent moving there (a quintic ramp over its first
    /// half, [`super::super::pose`]) and resting; the platform hits move with the platform.
    pub pose_offset_m: [f64; 3],
    /// Highest model order (denominator degree) of the fit: 44 with the poly-reference
    /// estimator (four hits: 176 roots; on the calibrated feet the ζ 0.48 pitch pair is
    /// stable over 16 orders at 44, not over 10 at 30), 80 with the scalar one
    /// ([`ModalOptions::scalar`]; the heavily damped 25–39 Hz cluster separates only above
    /// order 60 on the linear model's exact FRFs).
    pub max_order: usize,
    /// Consecutive stable orders a pole needs to be a mode (10, over 20 model orders; the
    /// estimator's selection keeps its default 4 and the poles stable over 4–9 orders stay in
    /// its LSFD as residual terms). Why longer here: the virtual EMA's FRFs are noise-free, so a
    /// physical pole stays put over most of the orders (measured 16–19 of 22 with the
    /// poly-reference fit, 25–30 of 40 with the scalar one on the calibrated feet), while the
    /// poles the scalar fit places in the broad response of the ζ 0.48 pitch wander and last
    /// 4–8 (54, 62, 67, 76 and 119 Hz, ζ 0.02–0.08, all with the pitch's shape: none is a mode
    /// of the linear model, which matches every physical pole within 0.2 %).
    pub min_stable_orders: usize,
    /// The poly-reference estimator (`FitOptions::poly_reference`: a matrix denominator over
    /// the hits; the default) instead of the scalar common denominator. Why: it separates the
    /// repeated pairs and holds the heavily damped modes — on the calibrated feet it finds the
    /// pitch pair at 47.83 / 47.89 Hz, ζ 0.476 / 0.483 (the linear model 48.00 / 48.06 Hz,
    /// ζ 0.480 / 0.477) and the 148 Hz mode (ζ 0.315), which the scalar fit missed or merged.
    pub poly_reference: bool,
    /// Most damped pole the fit selects (`StabilityThresholds::max_damping_ratio`): 0.7 with
    /// the poly-reference estimator (the calibrated pitch is ζ 0.48; on the calibrated feet
    /// every pole it then reports is a mode of the linear model, within 0.5 %), 0.3 with the
    /// scalar one.
    pub max_damping_ratio: f64,
}

impl Default for ModalOptions {
    fn default() -> Self {
        Self {
            peak_force_n: 200.0,
            pulse_s: 5.0e-4,
            settle_s: 0.6,
            record_s: 2.0,
            band_hz: [5.0, 200.0],
            fit_top_hz: 500.0,
            radius_m: 0.30,
            pose_offset_m: [0.0; 3],
            max_order: 44,
            min_stable_orders: 10,
            poly_reference: true,
            max_damping_ratio: 0.7,
        }
    }
}

impl ModalOptions {
    /// The scalar common-denominator LSCF (the estimator before the poly-reference one):
    /// orders to 80, poles damped at most 0.3 (above it its numerical poles gather).
    pub fn scalar() -> Self {
        Self {
            max_order: 80,
            poly_reference: false,
            max_damping_ratio: 0.3,
            // Its order and damping limit were set on a fit to 200 Hz; the wider band is the
            // poly-reference fit's (`fit_top_hz`).
            fit_top_hz: 200.0,
            ..Self::default()
        }
    }
}

/// Response coordinates, in this order.
pub const COORDINATES: [&str; 12] = [
    "platform x",
    "platform y",
    "platform z",
    "platform rx",
    "platform ry",
    "platform rz",
    "structure x",
    "structure y",
    "structure z",
    "structure rx",
    "structure ry",
    "structure rz",
];

/// Rigid-body coordinates of the twin now: platform TCP, platform rotation, base CoM, base
/// rotation (world).
fn coordinates(twin: &Twin) -> [f64; 12] {
    let p = twin.platform_position_m();
    let r = twin.platform_rotation_rad();
    let b = twin.base_position_m();
    let rb = twin.base_rotation_rad();
    [
        p.x, p.y, p.z, r.x, r.y, r.z, b.x, b.y, b.z, rb.x, rb.y, rb.z,
    ]
}

/// Steps of one test (settling and record).
pub(super) fn steps_of(options: &ModalOptions, dt: f64) -> (usize, usize) {
    (
        (options.settle_s / dt).round() as usize,
        (options.record_s / dt).round() as usize,
    )
}

/// The move to the tested pose: a ramp over the first half of the settling time, a rest over
/// the second.
pub(super) fn pose_move(options: &ModalOptions) -> PoseMove {
    PoseMove {
        offset_m: options.pose_offset_m,
        ramp_s: 0.5 * options.settle_s,
        hold_s: 0.5 * options.settle_s,
    }
}

/// Steps between two progress reports.
const PROGRESS_EVERY_STEPS: usize = 4096;

/// Run one test: `hit = None` is the reference run. Returns (force, coordinates per step) over
/// the record.
pub(super) fn run_one(
    machine: &Machine,
    config: &TwinConfig,
    options: &ModalOptions,
    hit: Option<&Hit>,
    stepped: &dyn Fn(usize),
) -> Result<(Vec<f64>, Vec<[f64; 12]>), SimError> {
    let mut twin = Twin::new(machine, config)?;
    let dt = config.solver.dt_s;
    let (settle, record) = steps_of(options, dt);
    let zero = [0.0; 3];
    let pose = pose_move(options);
    let q = if pose.is_home() {
        let q = machine.home_slider_m;
        for k in 0..settle {
            twin.step_with(&q, &zero, &zero);
            if (k + 1) % PROGRESS_EVERY_STEPS == 0 {
                stepped(PROGRESS_EVERY_STEPS);
            }
        }
        stepped(settle % PROGRESS_EVERY_STEPS);
        q
    } else {
        let q = move_to_pose(&mut twin, machine, &pose)?;
        stepped(settle);
        q
    };
    let dir = hit.map(|h| Vector3::from(h.direction).normalize());
    let offset = Vector3::from(options.pose_offset_m);
    let mut force = Vec::with_capacity(record);
    let mut coords = Vec::with_capacity(record);
    for n in 0..record {
        // Force at the middle of the step (the step integrates it over [t, t + dt]).
        let t = (n as f64 + 0.5) * dt;
        let f = if t < options.pulse_s {
            options.peak_force_n * (std::f64::consts::PI * t / options.pulse_s).sin()
        } else {
            0.0
        };
        if let (Some(h), Some(d)) = (hit, dir) {
            let moves = h.body == Struck::Platform;
            let pf = [PointForce {
                point_m: Vector3::from(h.point_m) + if moves { offset } else { Vector3::zeros() },
                force_n: d * f,
            }];
            match h.body {
                Struck::Platform => twin.apply_platform_forces(if f != 0.0 { &pf } else { &[] }),
                Struck::Base => twin.apply_base_forces(if f != 0.0 { &pf } else { &[] }),
            }
            force.push(f);
        } else {
            force.push(0.0);
        }
        twin.step_with(&q, &zero, &zero);
        coords.push(coordinates(&twin));
        if (n + 1) % PROGRESS_EVERY_STEPS == 0 {
            stepped(PROGRESS_EVERY_STEPS);
        }
    }
    stepped(record % PROGRESS_EVERY_STEPS);
    Ok((force, coords))
}
