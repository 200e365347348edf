//! The calibration's objective on the linear model: a parameter vector (log values of named
//! model-file parameters) → the compliant twin's linear model ([`twin_structure`], the same
//! builder as `deltatwin modal`) → its modes → each target paired with a mode by MAC against
//! the target's template shape (not by the mode's own label; the platform's pitch about the
//! point where the link lines meet) → residuals `w ln(f / f_target)`, `w w_ζ ln(ζ / ζ_target)`
//! for the targets that give a damping ratio, and `w w_MAC max(0, ln(min_mac / MAC))` for the
//! targets with a MAC floor.

use super::CalibrationError;
use super::targets::ModeTarget;
use crate::linear::{LinearOptions, Mode, SHAPE_RADIUS_M, Structure, TEMPLATES, assemble, modes};
use crate::model::Machine;
use crate::model::named::{ModelSource, NamedValue};
use crate::sim::linear::{LinearBuild, twin_structure};
use crate::sim::{BaseSupport, RigidPayload, SolverSettings, TwinConfig};
use nalgebra::{Matrix6x2, Vector3, Vector6};
use serde::Serialize;

/// Residual of a target no mode could be paired with (a 172 % miss in log terms).
const UNPAIRED_RESIDUAL: f64 = 1.0;

/// The linear twin's modes and, per mode, the share of its strain energy in the rubber feet
/// (which springs hold it: the base on its feet, or the mechanism), with the centre of the
/// platform's pitch the templates are taken about.
#[derive(Debug, Clone)]
pub struct TwinModes {
    pub modes: Vec<Mode>,
    pub feet_share: Vec<f64>,
    /// The platform's pitch centre relative to the TCP, `pivot − TCP`, world, m: where the link
    /// lines meet ([`crate::kinematics::Geometry::link_lines_meeting_point`]; ≈ 0.2 m above the
    /// TCP at home). `None`: pitch about the TCP.
    pub pitch_pivot_m: Option<Vector3<f64>>,
}

/// The platform's pitch centre relative to the TCP at `tcp_m` (see
/// [`TwinModes::pitch_pivot_m`]), from the machine's kinematic geometry.
pub fn pitch_pivot_m(machine: &Machine, tcp_m: &Vector3<f64>) -> Option<Vector3<f64>> {
    let meet = machine.geometry.link_lines_meeting_point(tcp_m).ok()??;
    Some(meet - tcp_m)
}

/// The linear twin's modes below `max_freq_hz` for the named `values` and the base support,
/// as `deltatwin modal` builds them (servo nuts, numerical damping of the compliant step, no
/// payload).
pub fn twin_modes(
    source: &ModelSource,
    values: &[NamedValue],
    base: BaseSupport,
    max_freq_hz: f64,
) -> Result<TwinModes, CalibrationError> {
    let machine = source.machine_with(values)?;
    // A digital cascade's lag puts a Padé spring `4c/τ − k` (tens of times the loop's k) in
    // the servo axis, which the strain-energy shares the pairing weighs by would count.
    let rate = machine
        .params
        .compliance
        .as_ref()
        .map_or(0.0, |c| c.servo.controller_rate_hz);
    if rate != 0.0 {
        return Err(CalibrationError::Bad {
            path: source.params_path.clone(),
            key: "compliance.servo.controller_rate_hz".into(),
            found: rate,
            expected: "0 to calibrate (a continuous cascade): the modes are paired by strain-energy shares, which a digital cascade's Padé spring distorts",
        });
    }
    let mut cfg = TwinConfig::full(&machine, RigidPayload::block(0.0, 0.5))?;
    cfg.payload = None;
    cfg.base = base;
    let s = twin_structure(&machine, &cfg, LinearBuild::default())?;
    let model = assemble(
        &s,
        LinearOptions {
            numerical_damping_step_s: Some(SolverSettings::COMPLIANT_DT_S),
        },
    )?;
    let modes = modes(&model, Some(max_freq_hz))?;
    let pivot = pitch_pivot_m(&machine, &machine.home_platform_m);
    Ok(TwinModes::new(&s, modes, pivot))
}

impl TwinModes {
    /// The modes of a model of `structure`, with their feet shares (springs named `foot N`).
    pub fn new(
        structure: &Structure,
        modes: Vec<Mode>,
        pitch_pivot_m: Option<Vector3<f64>>,
    ) -> Self {
        let feet: Vec<bool> = structure
            .springs
            .iter()
            .map(|sp| sp.name.starts_with("foot"))
            .collect();
        let feet_share = modes
            .iter()
            .map(|m| {
                m.energy_share
                    .iter()
                    .zip(&feet)
                    .filter(|(_, f)| **f)
                    .map(|(e, _)| e)
                    .sum()
            })
            .collect();
        Self {
            modes,
            feet_share,
            pitch_pivot_m,
        }
    }

    /// [`template_mac`] of mode `m` with this twin's pitch centre.
    pub fn template_mac(&self, m: usize, template: &str) -> f64 {
        template_mac(&self.modes[m], template, self.pitch_pivot_m.as_ref())
    }
}

/// Whether a template names the structure (the base on its feet) rather than the platform.
fn is_structure(template: &str) -> bool {
    template.starts_with("structure")
}

/// MAC of a mode's shape with a template subspace on the coordinates of the subsystem the
/// template names: the structure's six (base translation and rotation) for a structure mode,
/// the platform's six relative to the structure for a platform mode; the share of that block's
/// squared norm in the template's subspace. On all twelve coordinates a structure mode of this
/// tall machine scores low (the platform on top swings more than the base it rides on).
///
/// The platform's pitch is the rotation about horizontal axes through `pitch_pivot_m` (relative
/// to the TCP): the mechanism pitches about the point where the link lines meet, ≈ 0.2 m above
/// the TCP, so its TCP moves sideways by ≈ 0.2 θ as it tilts by θ. The thesis's MAC 0.99 is
/// against the FEM's pitch of the same mechanism, not against a tilt about the TCP: about the
/// TCP (`None`, and `deltatwin modal`'s label column) the twin's pitch reads 0.70 whatever its
/// stiffness, the 0.30 being that sideways motion.
pub fn template_mac(mode: &Mode, template: &str, pitch_pivot_m: Option<&Vector3<f64>>) -> f64 {
    let coords = TEMPLATES
        .iter()
        .find(|(n, _)| *n == template)
        .map_or(&[][..], |(_, c)| *c);
    let block = if is_structure(template) { 6..12 } else { 0..6 };
    let norm2: f64 = mode.shape[block.clone()]
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .max(1e-300);
    if template == "platform pitch"
        && let Some(r) = pitch_pivot_m
    {
        let s = Vector6::from_column_slice(&mode.shape[block]);
        return pitch_projection(&s, r) / norm2;
    }
    coords
        .iter()
        .map(|&i| mode.shape[i] * mode.shape[i])
        .sum::<f64>()
        / norm2
}

/// Squared norm of the projection of a platform shape (x, y, z, rotations × radius) on the
/// rotations about the x and y axes through `pivot_m` (relative to the TCP): a rotation θ about
/// axis e moves the TCP by `θ e × (−pivot)`.
fn pitch_projection(s: &Vector6<f64>, pivot_m: &Vector3<f64>) -> f64 {
    let column = |e: Vector3<f64>| {
        let t = e.cross(&(-pivot_m));
        let r = e * SHAPE_RADIUS_M;
        Vector6::new(t.x, t.y, t.z, r.x, r.y, r.z)
    };
    let v = Matrix6x2::from_columns(&[column(Vector3::x()), column(Vector3::y())]);
    let vts = v.transpose() * s;
    // The two columns are independent (each has its own rotation): the Gram matrix inverts.
    let gram = v.transpose() * v;
    gram.try_inverse()
        .map_or(0.0, |g| (vts.transpose() * g * vts)[(0, 0)])
}

/// The pairing score of a mode with a target's template: its MAC on the template's subsystem
/// times the share of the mode's strain energy held by that subsystem's springs (the feet for a
/// structure mode, the mechanism for a platform mode).
pub fn pairing_score(tm: &TwinModes, m: usize, template: &str) -> f64 {
    let held = if is_structure(template) {
        tm.feet_share[m]
    } else {
        1.0 - tm.feet_share[m]
    };
    tm.template_mac(m, template) * held
}

/// One target's pairing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pairing {
    /// Index into the mode list, `None` when no mode was left.
    pub mode: Option<usize>,
    /// [`template_mac`] of the paired mode.
    pub mac: f64,
    /// [`pairing_score`] of the paired mode.
    pub score: f64,
}

/// Pair each target with a distinct mode: greedily by [`pairing_score`] with the target's
/// template (ties by the closer frequency, then by index), then, among targets sharing a template, the paired
/// modes in ascending frequency go to the targets in ascending frequency (the 25 and 30 Hz
/// translations are one template; which of the two modes is "25" is decided by frequency).
pub fn pair(tm: &TwinModes, targets: &[ModeTarget]) -> Vec<Pairing> {
    let modes = &tm.modes;
    let mut cand: Vec<(f64, f64, usize, usize)> = Vec::new();
    for (t, tg) in targets.iter().enumerate() {
        for (m, md) in modes.iter().enumerate() {
            let mac = pairing_score(tm, m, &tg.template);
            let dist = (md.freq_hz / tg.freq_hz).ln().abs();
            cand.push((mac, dist, t, m));
        }
    }
    cand.sort_by(|a, b| {
        b.0.total_cmp(&a.0)
            .then(a.1.total_cmp(&b.1))
            .then(a.2.cmp(&b.2))
            .then(a.3.cmp(&b.3))
    });
    let mut out = vec![
        Pairing {
            mode: None,
            mac: 0.0,
            score: 0.0,
        };
        targets.len()
    ];
    let mut used = vec![false; modes.len()];
    for (score, _, t, m) in cand {
        // A mode with nothing of the template (or held by none of its subsystem's springs,
        // e.g. a structure template on an anchored base) is not a candidate.
        if score > 0.0 && out[t].mode.is_none() && !used[m] {
            let mac = tm.template_mac(m, &targets[t].template);
            out[t] = Pairing {
                mode: Some(m),
                mac,
                score,
            };
            used[m] = true;
        }
    }
    // Within a template, frequency order.
    for (t0, tg) in targets.iter().enumerate() {
        let group: Vec<usize> = (t0..targets.len())
            .filter(|&t| targets[t].template == tg.template)
            .collect();
        if group[0] != t0 || group.len() < 2 {
            continue;
        }
        let mut ts = group.clone();
        ts.sort_by(|&a, &b| {
            targets[a]
                .freq_hz
                .total_cmp(&targets[b].freq_hz)
                .then(a.cmp(&b))
        });
        let mut ms: Vec<Pairing> = group.iter().map(|&t| out[t].clone()).collect();
        ms.sort_by(|a, b| match (a.mode, b.mode) {
            (Some(x), Some(y)) => modes[x]
                .freq_hz
                .total_cmp(&modes[y].freq_hz)
                .then(x.cmp(&y)),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => std::cmp::Ordering::Equal,
        });
        for (t, p) in ts.into_iter().zip(ms) {
            out[t] = p;
        }
    }
    out
}

/// The weighted log residuals for `modes` paired as `pairs`: each target's frequency
/// `w ln(f / f_target)`, then, for the targets with a damping ratio, in target order,
/// `w w_ζ ln(ζ / ζ_target)` (`w_ζ` = [`super::TargetsFile::damping_weight`]), then, for the
/// targets with a MAC floor, `w w_MAC max(0, ln(min_mac / MAC))` (`w_MAC` =
/// [`super::TargetsFile::mac_weight`]).
pub fn residuals(
    tm: &TwinModes,
    targets: &[ModeTarget],
    pairs: &[Pairing],
    (damping_weight, mac_weight): (f64, f64),
) -> Vec<f64> {
    let modes = &tm.modes;
    let frequency = targets.iter().zip(pairs).map(|(t, p)| match p.mode {
        Some(m) => t.weight * (modes[m].freq_hz / t.freq_hz).ln(),
        None => t.weight * UNPAIRED_RESIDUAL,
    });
    let damping = targets.iter().zip(pairs).filter_map(|(t, p)| {
        let target = t.damping_ratio?;
        let w = t.weight * damping_weight;
        Some(match p.mode {
            // A mode without damping (ζ = 0) counts as the unpaired miss, not −∞.
            Some(m) if modes[m].damping_ratio > 0.0 => w * (modes[m].damping_ratio / target).ln(),
            _ => w * UNPAIRED_RESIDUAL,
        })
    });
    // The MAC is taken on the mode itself (not `Pairing::mac`, which a tracked finite
    // difference carries over from its reference point).
    let shape = targets.iter().zip(pairs).filter_map(|(t, p)| {
        let floor = t.min_mac?;
        let w = t.weight * mac_weight;
        Some(match p.mode {
            Some(m) => {
                w * (floor / tm.template_mac(m, &t.template).max(1e-300))
                    .ln()
                    .max(0.0)
            }
            None => w * UNPAIRED_RESIDUAL,
        })
    });
    frequency.chain(damping).chain(shape).collect()
}

/// MAC of two real shapes on the 12 coordinates, |aᵀb|² / (|a|² |b|²).
pub fn shape_mac(a: &[f64; 12], b: &[f64; 12]) -> f64 {
    let ab: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let aa: f64 = a.iter().map(|x| x * x).sum();
    let bb: f64 = b.iter().map(|x| x * x).sum();
    ab * ab / (aa * bb).max(1e-300)
}

/// Track a pairing made at a reference point to the modes of a nearby point: each target takes
/// the free mode whose shape is closest (by [`shape_mac`]) to its reference mode's, so a finite
/// difference follows one mode instead of jumping where two targets' scores cross.
pub fn track(reference: &[Mode], pairs: &[Pairing], tm: &TwinModes) -> Vec<Pairing> {
    let mut used = vec![false; tm.modes.len()];
    pairs
        .iter()
        .map(|p| {
            let Some(r) = p.mode else {
                return p.clone();
            };
            let best = (0..tm.modes.len()).filter(|&m| !used[m]).max_by(|&a, &b| {
                shape_mac(&reference[r].shape, &tm.modes[a].shape)
                    .total_cmp(&shape_mac(&reference[r].shape, &tm.modes[b].shape))
                    .then(b.cmp(&a))
            });
            if let Some(m) = best {
                used[m] = true;
            }
            Pairing {
                mode: best,
                mac: p.mac,
                score: p.score,
            }
        })
        .collect()
}
