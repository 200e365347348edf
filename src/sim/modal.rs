//! Virtual experimental modal analysis of the twin (thesis 3.1.3; the EMA of 2.3/3.1: platform
//! yaw 43 Hz, pitch 65 Hz, structure modes 25–129 Hz on the feet): hammer hits on the machine
//! at rest, H1 impact FRFs of the platform's and the structure's rigid-body
//! coordinates, peak picking, and a label for each mode in the words of the thesis's EMA table
//! (platform rotation about vertical, platform pitch, structure translation / rotation /
//! roto-translation on the supports).
//!
//! Owns: the hit protocol, the response coordinates, peak picking and labelling. Uses
//! [`super::Twin`] and [`crate::analysis::frf_impact`].
//!
//! Protocol and its differences from the lab's:
//! - The machine stands at rest with the servo holding the home set-points (the thesis does not
//!   say whether the drives were powered during the EMA: an assumption).
//! - Each hit is a half-sine force pulse (default 200 N, 0.5 ms: flat force spectrum well past
//!   200 Hz) at a point of the platform or the base, after a settling time. The twin is
//!   deterministic and noise-free, so one hit per test replaces the lab's ten averaged ones, and
//!   the settling transient is removed exactly by subtracting an identical run without the hit.
//! - Responses are the rigid-body displacements of the platform (TCP translation, rotation
//!   vector) and of the structure (base CoM translation, rotation vector) at the simulation
//!   rate; the FRFs are receptances (m/N, rad/N), whose peaks sit where the accelerances' do
//!   for these lightly damped modes. No exponential window: the record is long enough for the
//!   responses to decay.
//! - Peaks: local maxima of one curve per kind of motion (sum over hits of |H| of the platform's
//!   relative horizontal / vertical translation, pitch, yaw; the structure's horizontal /
//!   vertical translation, rocking, yaw; rotations scaled by a radius so that metres compare
//!   with metres), merged within 3 % and labelled by the curve on which the peak is largest
//!   relative to that curve's maximum (peaks under 5 % of it are dropped as noise);
//!   damping from the half-power width on that curve.

use super::payload::PointForce;
use super::{SimError, Twin, TwinConfig};
use crate::analysis::{ImpactWindows, frf_impact};
use crate::model::Machine;
use nalgebra::Vector3;
use rayon::prelude::*;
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
    /// Band searched for peaks, Hz.
    pub band_hz: [f64; 2],
    /// Characteristic radius converting rotations to displacements for peak picking and
    /// labels, m (the platform edge accelerometers sit at 0.30 m).
    pub radius_m: f64,
}

impl Default for ModalOptions {
    fn default() -> Self {
        Self {
            peak_force_n: 200.0,
            pulse_s: 5.0e-4,
            settle_s: 0.6,
            record_s: 2.0,
            band_hz: [5.0, 200.0],
            radius_m: 0.30,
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

/// One identified mode.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    pub freq_hz: f64,
    /// Half-power damping ratio of the summed FRF (includes the integrator's numerical damping).
    pub damping_ratio: f64,
    /// Share of each coordinate in the mode (|H| at the peak, rotations × radius, platform
    /// coordinates relative to the structure; max over hits), normalised to a maximum of 1.
    pub participation: [f64; 12],
    /// Thesis-table words for the mode: the kind of motion on whose curve it stands highest.
    pub label: String,
}

/// The result of a virtual EMA.
#[derive(Debug, Clone, Serialize)]
pub struct ModalTest {
    pub config: TwinConfig,
    pub options: ModalOptions,
    pub hits: Vec<Hit>,
    pub freq_hz: Vec<f64>,
    /// Sum over hits and coordinates of |H| (m/N; rotations × radius, platform relative to the
    /// structure), per bin.
    pub summed_frf: Vec<f64>,
    /// The platform's part of it (relative coordinates) and the structure's, per bin.
    pub platform_frf: Vec<f64>,
    pub structure_frf: Vec<f64>,
    /// |H| per hit and coordinate ([`COORDINATES`], platform relative to the structure), m/N or
    /// rad/N, at the bins `freq_hz` inside the band.
    pub band_freq_hz: Vec<f64>,
    pub hit_frf: Vec<Vec<Vec<f64>>>,
    pub modes: Vec<Mode>,
}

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

/// Run one test: `hit = None` is the reference run. Returns (force, coordinates per step) over
/// the record.
fn run_one(
    machine: &Machine,
    config: &TwinConfig,
    options: &ModalOptions,
    hit: Option<&Hit>,
) -> Result<(Vec<f64>, Vec<[f64; 12]>), SimError> {
    let mut twin = Twin::new(machine, config)?;
    let dt = config.solver.dt_s;
    let settle = (options.settle_s / dt).round() as usize;
    let record = (options.record_s / dt).round() as usize;
    let q = machine.home_slider_m;
    let zero = [0.0; 3];
    for _ in 0..settle {
        twin.step_with(&q, &zero, &zero);
    }
    let dir = hit.map(|h| Vector3::from(h.direction).normalize());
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
            let pf = [PointForce {
                point_m: Vector3::from(h.point_m),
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
    }
    Ok((force, coords))
}

/// Run the virtual EMA (see the module doc). The runs are independent and deterministic, so
/// the result does not depend on the thread count.
pub fn virtual_ema(
    machine: &Machine,
    config: &TwinConfig,
    hits: &[Hit],
    options: &ModalOptions,
) -> Result<ModalTest, SimError> {
    if hits.is_empty()
        || !(options.peak_force_n > 0.0
            && options.pulse_s > 0.0
            && options.record_s > options.pulse_s
            && options.settle_s >= 0.0
            && options.band_hz[0] >= 0.0
            && options.band_hz[1] > options.band_hz[0]
            && options.radius_m > 0.0)
    {
        return Err(SimError::InvalidModalOptions {
            hits: hits.len(),
            options: Box::new(options.clone()),
        });
    }
    let jobs: Vec<Option<&Hit>> = std::iter::once(None).chain(hits.iter().map(Some)).collect();
    let runs: Vec<(Vec<f64>, Vec<[f64; 12]>)> = jobs
        .par_iter()
        .map(|h| run_one(machine, config, options, *h))
        .collect::<Result<_, _>>()?;
    let (_, reference) = &runs[0];
    let fs = 1.0 / config.solver.dt_s;
    let windows = ImpactWindows {
        force_width_s: None,
        exp_tau_s: None,
    };
    // FRF per hit and coordinate. Platform coordinates relative to the structure (the lab's
    // platform accelerometers see absolute motion, but the labels need the relative share).
    let mut frfs: Vec<Vec<Vec<nalgebra::Complex<f64>>>> = Vec::new();
    let mut freq_hz = Vec::new();
    for (force, coords) in &runs[1..] {
        let mut per_coord = Vec::with_capacity(12);
        for c in 0..12 {
            let y: Vec<f64> = coords
                .iter()
                .zip(reference)
                .map(|(a, r)| a[c] - r[c])
                .collect();
            let frf = frf_impact(&[(force, &y)], fs, &windows)
                .map_err(|source| SimError::ImpactFrf { source })?;
            freq_hz = frf.freq_hz.clone();
            per_coord.push(
                frf.h1
                    .iter()
                    .map(|z| nalgebra::Complex::new(z.re, z.im))
                    .collect::<Vec<_>>(),
            );
        }
        frfs.push(per_coord);
    }
    let bins = freq_hz.len();
    // Lever from the structure's CoM to the TCP, at rest.
    let r0 = reference[0];
    let lever = Vector3::new(r0[0] - r0[6], r0[1] - r0[7], r0[2] - r0[8]);
    // Rotations become displacements at the platform edge (platform) or the base corner
    // (structure: twice the platform radius).
    let scale = |c: usize| match c {
        3..=5 => options.radius_m,
        9..=11 => 2.0 * options.radius_m,
        _ => 1.0,
    };
    // Platform coordinates relative to the structure: translation minus the structure's motion
    // at the TCP (rotation × lever), rotation minus the structure's rotation.
    let relative =
        |h: &Vec<Vec<nalgebra::Complex<f64>>>, k: usize| -> [nalgebra::Complex<f64>; 12] {
            let v = |c: usize| h[c][k];
            let rb = Vector3::new(v(9), v(10), v(11));
            let tb = Vector3::new(v(6), v(7), v(8));
            let at_tcp = tb + rb.cross(&lever.map(|x| nalgebra::Complex::new(x, 0.0)));
            [
                v(0) - at_tcp.x,
                v(1) - at_tcp.y,
                v(2) - at_tcp.z,
                v(3) - rb.x,
                v(4) - rb.y,
                v(5) - rb.z,
                v(6),
                v(7),
                v(8),
                v(9),
                v(10),
                v(11),
            ]
        };
    // |relative H| per hit, bin and coordinate, computed once.
    let mag: Vec<Vec<[f64; 12]>> = frfs
        .iter()
        .map(|h| {
            (0..bins)
                .map(|k| {
                    let r = relative(h, k);
                    std::array::from_fn(|c| r[c].norm())
                })
                .collect()
        })
        .collect();
    let curve = |cs: &[usize]| -> Vec<f64> {
        (0..bins)
            .map(|k| {
                mag.iter()
                    .map(|m| cs.iter().map(|&c| m[k][c] * scale(c)).sum::<f64>())
                    .sum()
            })
            .collect()
    };
    // The platform's (relative) and the structure's share of the summary curve.
    let platform_curve = curve(&[0, 1, 2, 3, 4, 5]);
    let structure_curve = curve(&[6, 7, 8, 9, 10, 11]);
    let summed: Vec<f64> = platform_curve
        .iter()
        .zip(&structure_curve)
        .map(|(a, b)| a + b)
        .collect();
    // Peaks are picked on one curve per kind of motion (the thesis table's words), so that close
    // modes of different kinds (platform pitch and yaw a few hertz apart) are not merged and the
    // platform's large relative motion does not hide the structure's modes. A mode seen on
    // several curves (within 3 % in frequency) is kept once, under the curve where it stands
    // highest.
    let kinds: [(&str, &[usize]); 8] = [
        ("platform horizontal translation", &[0, 1]),
        ("platform vertical translation", &[2]),
        ("platform pitch", &[3, 4]),
        ("platform rotation about vertical", &[5]),
        ("structure translation on supports", &[6, 7]),
        ("structure vertical translation on supports", &[8]),
        ("structure roto-translation", &[9, 10]),
        ("structure rotation on supports", &[11]),
    ];
    let curves: Vec<Vec<f64>> = kinds.iter().map(|(_, cs)| curve(cs)).collect();
    // A peak's weight on its curve: its height over the curve's largest value in the band
    // (a mode is labelled by the kind of motion it dominates most; ripples below 5 % of a
    // curve's maximum are numerical noise of near-zero responses and dropped).
    let in_band: Vec<usize> = (0..bins)
        .filter(|&k| freq_hz[k] >= options.band_hz[0] && freq_hz[k] <= options.band_hz[1])
        .collect();
    let curve_max: Vec<f64> = curves
        .iter()
        .map(|c| in_band.iter().map(|&k| c[k]).fold(0.0, f64::max))
        .collect();
    let weight = |p: &Peak, i: usize| curves[i][p.bin] / curve_max[i];
    let mut candidates: Vec<(Peak, usize)> = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        candidates.extend(
            pick_peaks(&freq_hz, c, options.band_hz)
                .into_iter()
                .filter(|p| weight(p, i) >= 0.05)
                .map(|p| (p, i)),
        );
    }
    candidates.sort_by(|a, b| a.0.freq_hz.total_cmp(&b.0.freq_hz));
    let mut peaks: Vec<(Peak, usize)> = Vec::new();
    for (p, i) in candidates {
        match peaks
            .iter_mut()
            .find(|(q, _)| (q.freq_hz / p.freq_hz - 1.0).abs() < 0.03)
        {
            Some(slot) => {
                if weight(&p, i) > weight(&slot.0, slot.1) {
                    *slot = (p, i);
                }
            }
            None => peaks.push((p, i)),
        }
    }
    let mut modes = Vec::new();
    for (peak, kind) in peaks {
        let k = peak.bin;
        let mut part = [0.0f64; 12];
        for m in &mag {
            for c in 0..12 {
                part[c] = part[c].max(m[k][c] * scale(c));
            }
        }
        let m = part.iter().cloned().fold(0.0, f64::max);
        if m > 0.0 {
            part.iter_mut().for_each(|p| *p /= m);
        }
        modes.push(Mode {
            freq_hz: peak.freq_hz,
            damping_ratio: peak.damping_ratio,
            label: {
                // A structure label needs the structure to move (and a platform label the
                // platform): otherwise the kind is taken from the largest participation.
                let platform = part[..6].iter().cloned().fold(0.0, f64::max);
                let structure = part[6..].iter().cloned().fold(0.0, f64::max);
                let structural = kind >= 4;
                let share = if structural { structure } else { platform };
                if share >= 0.3 {
                    kinds[kind].0.to_string()
                } else {
                    let range = if structural { 0..6 } else { 6..12 };
                    let c = range
                        .max_by(|&a, &b| part[a].total_cmp(&part[b]))
                        .unwrap_or(0);
                    kinds
                        .iter()
                        .find(|(_, cs)| cs.contains(&c))
                        .map(|(n, _)| n.to_string())
                        .unwrap_or_default()
                }
            },
            participation: part,
        });
    }
    let band: Vec<usize> = (0..bins)
        .filter(|&k| freq_hz[k] >= options.band_hz[0] && freq_hz[k] <= options.band_hz[1])
        .collect();
    let hit_frf = mag
        .iter()
        .map(|m| {
            (0..12)
                .map(|c| band.iter().map(|&k| m[k][c]).collect())
                .collect()
        })
        .collect();
    Ok(ModalTest {
        band_freq_hz: band.iter().map(|&k| freq_hz[k]).collect(),
        hit_frf,
        config: config.clone(),
        options: options.clone(),
        hits: hits.to_vec(),
        freq_hz,
        summed_frf: summed,
        platform_frf: platform_curve,
        structure_frf: structure_curve,
        modes,
    })
}

/// A peak of an FRF magnitude curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub bin: usize,
    /// Parabolic interpolation on the log magnitude, Hz.
    pub freq_hz: f64,
    /// Half-power bandwidth / 2f (NaN if a half-power point is outside the record).
    pub damping_ratio: f64,
}

/// Peaks of `mag` (uniform bins `freq_hz`) inside `band_hz`: local maxima standing 20 % above
/// the higher of the two minima beside them within ±15 % in frequency (rejects ripples on the
/// flank of a larger mode).
pub fn pick_peaks(freq_hz: &[f64], mag: &[f64], band_hz: [f64; 2]) -> Vec<Peak> {
    let bins = freq_hz.len().min(mag.len());
    if bins < 3 {
        return Vec::new();
    }
    let df = freq_hz[1] - freq_hz[0];
    let lo = freq_hz
        .iter()
        .position(|f| *f >= band_hz[0])
        .unwrap_or(0)
        .max(1);
    let hi = freq_hz
        .iter()
        .rposition(|f| *f <= band_hz[1])
        .unwrap_or(bins - 1)
        .min(bins - 2);
    let mut peaks = Vec::new();
    for k in lo..=hi {
        if !(mag[k] > mag[k - 1] && mag[k] >= mag[k + 1]) {
            continue;
        }
        let span = ((0.15 * freq_hz[k]) / df).ceil().max(1.0) as usize;
        let left = mag[k.saturating_sub(span)..k]
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let right = mag[k + 1..(k + span).min(bins - 1) + 1]
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        if mag[k] < 1.2 * left.max(right) {
            continue;
        }
        let (a, b, c) = (mag[k - 1].ln(), mag[k].ln(), mag[k + 1].ln());
        let den = a - 2.0 * b + c;
        let delta = if den != 0.0 { 0.5 * (a - c) / den } else { 0.0 };
        let freq = freq_hz[k] + delta * df;
        let half = mag[k] / std::f64::consts::SQRT_2;
        let cross = |range: &mut dyn Iterator<Item = usize>| -> Option<f64> {
            let mut prev = k;
            for i in range {
                if mag[i] < half {
                    let t = (mag[prev] - half) / (mag[prev] - mag[i]);
                    return Some(freq_hz[prev] + t * (freq_hz[i] - freq_hz[prev]));
                }
                prev = i;
            }
            None
        };
        let f1 = cross(&mut (0..k).rev());
        let f2 = cross(&mut (k + 1..bins));
        let damping_ratio = match (f1, f2) {
            (Some(a), Some(b)) => (b - a) / (2.0 * freq),
            _ => f64::NAN,
        };
        peaks.push(Peak {
            bin: k,
            freq_hz: freq,
            damping_ratio,
        });
    }
    peaks
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two well separated modes of an analytic receptance: frequencies to 0.2 %, damping to 15 %.
    #[test]
    fn pick_peaks_recovers_two_analytic_modes() {
        let df = 0.25;
        let freq: Vec<f64> = (0..1200).map(|k| k as f64 * df).collect();
        let mode = |f: f64, fn_: f64, z: f64, gain: f64| {
            let r = f / fn_;
            gain / ((1.0 - r * r).powi(2) + (2.0 * z * r).powi(2)).sqrt()
        };
        let mag: Vec<f64> = freq
            .iter()
            .map(|&f| mode(f, 31.0, 0.02, 1.0) + mode(f, 67.0, 0.03, 0.5))
            .collect();
        let peaks = pick_peaks(&freq, &mag, [5.0, 200.0]);
        assert_eq!(peaks.len(), 2, "{peaks:?}");
        for (p, (f, z)) in peaks.iter().zip([(31.0, 0.02), (67.0, 0.03)]) {
            assert!((p.freq_hz / f - 1.0).abs() < 2e-3, "{p:?}");
            assert!((p.damping_ratio / z - 1.0).abs() < 0.15, "{p:?}");
        }
    }
}
