//! The calibration's objective on the linear model: a parameter vector (log values of named
//! model-file parameters) → the compliant twin's linear model ([`twin_structure`], the same
//! builder as `deltatwin modal`) → its modes → each target paired with a mode by MAC against
//! the target's template shape (not by the mode's own label) → residuals `w ln(f / f_target)`,
//! and `w w_ζ ln(ζ / ζ_target)` for the targets that give a damping ratio.

use super::CalibrationError;
use super::targets::ModeTarget;
use crate::linear::{LinearOptions, Mode, Structure, TEMPLATES, assemble, modes};
use crate::model::named::{ModelSource, NamedValue};
use crate::sim::linear::{LinearBuild, twin_structure};
use crate::sim::{BaseSupport, RigidPayload, SolverSettings, TwinConfig};
use serde::Serialize;

/// Residual of a target no mode could be paired with (a 172 % miss in log terms).
const UNPAIRED_RESIDUAL: f64 = 1.0;

/// The linear twin's modes and, per mode, the share of its strain energy in the rubber feet
/// (which springs hold it: the base on its feet, or the mechanism).
#[derive(Debug, Clone)]
pub struct TwinModes {
    pub modes: Vec<Mode>,
    pub feet_share: Vec<f64>,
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
    Ok(TwinModes::new(&s, modes))
}

impl TwinModes {
    /// The modes of a model of `structure`, with their feet shares (springs named `foot N`).
    pub fn new(structure: &Structure, modes: Vec<Mode>) -> Self {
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
        Self { modes, feet_share }
    }
}

/// Whether a template names the structure (the base on its feet) rather than the platform.
fn is_structure(template: &str) -> bool {
    template.starts_with("structure")
}

/// MAC of a mode's shape with a template subspace on the coordinates of the subsystem the
/// template names: the structure's six (base translation and rotation) for a structure mode,
/// the platform's six relative to the structure for a platform mode; the share of that block's
/// squared norm in the template's coordinates. On all twelve coordinates a structure mode of
/// this tall machine scores low (the platform on top swings more than the base it rides on).
pub fn template_mac(mode: &Mode, template: &str) -> f64 {
    let coords = TEMPLATES
        .iter()
        .find(|(n, _)| *n == template)
        .map_or(&[][..], |(_, c)| *c);
    let block = if is_structure(template) { 6..12 } else { 0..6 };
    let norm2: f64 = mode.shape[block]
        .iter()
        .map(|v| v * v)
        .sum::<f64>()
        .max(1e-300);
    coords
        .iter()
        .map(|&i| mode.shape[i] * mode.shape[i])
        .sum::<f64>()
        / norm2
}

/// The pairing score of a mode with a target's template: its MAC on the template's subsystem
/// times the share of the mode's strain energy held by that subsystem's springs (the feet for a
/// structure mode, the mechanism for a platform mode).
pub fn pairing_score(mode: &Mode, feet_share: f64, template: &str) -> f64 {
    let held = if is_structure(template) {
        feet_share
    } else {
        1.0 - feet_share
    };
    template_mac(mode, template) * held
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
            let mac = pairing_score(md, tm.feet_share[m], &tg.template);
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
            let mac = template_mac(&modes[m], &targets[t].template);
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
/// `w w_ζ ln(ζ / ζ_target)` (`w_ζ` = `damping_weight`, [`super::TargetsFile::damping_weight`]).
pub fn residuals(
    modes: &[Mode],
    targets: &[ModeTarget],
    pairs: &[Pairing],
    damping_weight: f64,
) -> Vec<f64> {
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
    frequency.chain(damping).collect()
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
