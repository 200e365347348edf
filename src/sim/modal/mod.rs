//! Virtual experimental modal analysis of the twin (thesis 3.1.3; the EMA of 2.3/3.1: platform
//! yaw 43 Hz, pitch 65 Hz, structure modes 25–129 Hz on the feet): hammer hits on the machine
//! at rest, H1 impact FRFs of the platform's and the structure's rigid-body
//! coordinates, peak picking, and a label for each mode in the words of the thesis's EMA table
//! (platform rotation about vertical, platform pitch, structure translation / rotation /
//! roto-translation on the supports).
//!
//! Owns: the hit protocol, the response coordinates and the labelling. Uses
//! [`super::Twin`], [`crate::analysis::frf_impact`] and [`crate::analysis::modal_fit`].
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
//! - Modes: the complex receptances of every hit and coordinate (platform relative to the
//!   structure) in the band are fitted together ([`crate::analysis::modal_fit`]: LSCF poles for
//!   the orders 2…[`ModalOptions::max_order`], the stabilisation test, LSFD residues). Each
//!   stable pole is a mode: natural frequency and damping ratio of the pole (the damping
//!   includes the integrator's numerical part), participation from the residues, a complex
//!   shape on the 12 coordinates, and a label: the kind of motion (the thesis table's words,
//!   [`KINDS`]) holding the largest share of the participation (rotations scaled by a radius
//!   so that metres compare with metres). A pole at the sum of two lower poles is the
//!   response of a quadratic nonlinearity (the hit on rapier's finite rotations), not a mode,
//!   and is left out of the modes (it stays in the fit). Until issue 12 the modes were peaks picked on a sum
//!   of |H| with half-power damping (limited by the 1/record bins).

use super::payload::PointForce;
use super::{SimError, Twin, TwinConfig};
use crate::analysis::modal_fit::{
    self, FitOptions, FittedMode, FrfChannel, FrfKind, FrfSet, ModalFit,
};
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
    /// Highest LSCF model order of the fit (80: the band's dozen modes, repeated pairs
    /// included, need about 30; on the feet the heavily damped 25–39 Hz cluster separates
    /// only above order 60 on the linear model's exact FRFs).
    pub max_order: usize,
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
            max_order: 80,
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
    /// Natural frequency of the fitted pole, Hz.
    pub freq_hz: f64,
    /// Damping ratio of the fitted pole (includes the integrator's numerical damping).
    pub damping_ratio: f64,
    /// Consecutive model orders the pole stayed stable over.
    pub stable_orders: usize,
    /// Share of each coordinate in the mode (|residue| × radius for rotations, platform
    /// coordinates relative to the structure; max over hits), normalised to a maximum of 1.
    pub participation: [f64; 12],
    /// Complex shape on the 12 coordinates from the residues of hit `reference` (platform
    /// relative to the structure, rotations × [`crate::linear::SHAPE_RADIUS_M`]), largest
    /// component 1.
    pub shape: [nalgebra::Complex<f64>; 12],
    /// The hit (index in [`ModalTest::hits`]) whose residues give the shape.
    pub reference: usize,
    /// Thesis-table words for the mode: the kind of motion ([`KINDS`]) holding the largest share
    /// of the participation.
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
    /// The modal fit the modes come from (channels: hit-major, [`COORDINATES`] within a hit),
    /// with its stabilisation diagram's data.
    pub fit: ModalFit,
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
/// Steps of one test (settling and record).
fn steps_of(options: &ModalOptions, dt: f64) -> (usize, usize) {
    (
        (options.settle_s / dt).round() as usize,
        (options.record_s / dt).round() as usize,
    )
}

/// Steps between two progress reports.
const PROGRESS_EVERY_STEPS: usize = 4096;

fn run_one(
    machine: &Machine,
    config: &TwinConfig,
    options: &ModalOptions,
    hit: Option<&Hit>,
    stepped: &dyn Fn(usize),
) -> Result<(Vec<f64>, Vec<[f64; 12]>), SimError> {
    let mut twin = Twin::new(machine, config)?;
    let dt = config.solver.dt_s;
    let (settle, record) = steps_of(options, dt);
    let q = machine.home_slider_m;
    let zero = [0.0; 3];
    for k in 0..settle {
        twin.step_with(&q, &zero, &zero);
        if (k + 1) % PROGRESS_EVERY_STEPS == 0 {
            stepped(PROGRESS_EVERY_STEPS);
        }
    }
    stepped(settle % PROGRESS_EVERY_STEPS);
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
        if (n + 1) % PROGRESS_EVERY_STEPS == 0 {
            stepped(PROGRESS_EVERY_STEPS);
        }
    }
    stepped(record % PROGRESS_EVERY_STEPS);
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
    virtual_ema_observed(machine, config, hits, options, &|_, _| {})
}

/// [`virtual_ema`], calling `progress(steps_done, steps_total)` over all its runs (the reference
/// and one per hit, in parallel) every few thousand steps: the CLI's progress bar.
pub fn virtual_ema_observed(
    machine: &Machine,
    config: &TwinConfig,
    hits: &[Hit],
    options: &ModalOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<ModalTest, SimError> {
    if hits.is_empty()
        || !(options.peak_force_n > 0.0
            && options.pulse_s > 0.0
            && options.record_s > options.pulse_s
            && options.settle_s >= 0.0
            && options.band_hz[0] >= 0.0
            && options.band_hz[1] > options.band_hz[0]
            && options.radius_m > 0.0
            && options.max_order >= 2)
    {
        return Err(SimError::InvalidModalOptions {
            hits: hits.len(),
            options: Box::new(options.clone()),
        });
    }
    let jobs: Vec<Option<&Hit>> = std::iter::once(None).chain(hits.iter().map(Some)).collect();
    let (settle, record) = steps_of(options, config.solver.dt_s);
    let total = jobs.len() * (settle + record);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let stepped = |n: usize| {
        let d = done.fetch_add(n, std::sync::atomic::Ordering::Relaxed) + n;
        progress(d, total);
    };
    let runs: Vec<(Vec<f64>, Vec<[f64; 12]>)> = jobs
        .par_iter()
        .map(|h| run_one(machine, config, options, *h, &stepped))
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
    let band: Vec<usize> = (0..bins)
        .filter(|&k| freq_hz[k] >= options.band_hz[0] && freq_hz[k] <= options.band_hz[1])
        .collect();
    // The fit reads every hit's 12 relative coordinates as one channel each (receptances).
    let mut channels = Vec::with_capacity(12 * hits.len());
    for (h, hit) in frfs.iter().zip(hits) {
        let rel: Vec<[nalgebra::Complex<f64>; 12]> = band.iter().map(|&k| relative(h, k)).collect();
        for (c, name) in COORDINATES.iter().enumerate() {
            channels.push(FrfChannel {
                response: name.to_string(),
                reference: hit.name.clone(),
                values: rel.iter().map(|r| r[c]).collect(),
            });
        }
    }
    let set = FrfSet::new(
        band.iter().map(|&k| freq_hz[k]).collect(),
        FrfKind::Receptance,
        channels,
    )
    .map_err(|source| SimError::ModalFit { source })?;
    // A short record has few lines in the band: the order is capped below their number.
    let fit_options = FitOptions {
        band_hz: None,
        max_order: options.max_order.min(band.len().saturating_sub(1)).max(2),
        ..FitOptions::default()
    };
    let fit = modal_fit::fit(&set, &fit_options).map_err(|source| SimError::ModalFit { source })?;
    let modes = fit
        .modes
        .iter()
        .filter(|c| !is_intermodulation(c, &fit.modes))
        .map(|m| mode_of(m, hits.len(), &scale))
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
        fit,
    })
}

/// The kinds of motion a mode is labelled by (the thesis EMA table's words) and the
/// coordinates (of [`COORDINATES`]) spanning each.
pub const KINDS: [(&str, &[usize]); 8] = [
    ("platform horizontal translation", &[0, 1]),
    ("platform vertical translation", &[2]),
    ("platform pitch", &[3, 4]),
    ("platform rotation about vertical", &[5]),
    ("structure translation on supports", &[6, 7]),
    ("structure vertical translation on supports", &[8]),
    ("structure roto-translation", &[9, 10]),
    ("structure rotation on supports", &[11]),
];

/// Whether the pole of `c` is the sum of two lower poles (within 0.5 % of |λ|): the response
/// of a quadratic nonlinearity to two modes (the 200 N hit on rapier's finite rotations puts
/// stable, noise-free poles at 2·λ_pitch, λ_pitch + λ_yaw, 2·λ_yaw), not a mode.
fn is_intermodulation(c: &FittedMode, all: &[FittedMode]) -> bool {
    let lower: Vec<&FittedMode> = all
        .iter()
        .filter(|a| a.freq_hz < 0.75 * c.freq_hz)
        .collect();
    lower.iter().any(|a| {
        lower
            .iter()
            .any(|b| (a.pole + b.pole - c.pole).norm() < 0.005 * c.pole.norm())
    })
}

/// A twin mode from a fitted one: participation (max over hits of |residue| × scale), the
/// shape of the hit that excites it most (rotations × [`crate::linear::SHAPE_RADIUS_M`], as the
/// linear model's shapes, so that the two compare by MAC) and the label of the kind holding
/// the largest share of the participation's square norm.
fn mode_of(m: &FittedMode, hits: usize, scale: &dyn Fn(usize) -> f64) -> Mode {
    let mut part = [0.0f64; 12];
    let mut best = (0, -1.0);
    for h in 0..hits {
        let r = &m.residues[12 * h..12 * h + 12];
        let mut energy = 0.0;
        for c in 0..12 {
            let v = r[c].norm() * scale(c);
            part[c] = part[c].max(v);
            energy += v * v;
        }
        if energy > best.1 {
            best = (h, energy);
        }
    }
    let top = part.iter().cloned().fold(0.0, f64::max);
    if top > 0.0 {
        part.iter_mut().for_each(|p| *p /= top);
    }
    let total: f64 = part.iter().map(|p| p * p).sum::<f64>().max(1e-300);
    let (label, _) = KINDS
        .iter()
        .map(|(name, cs)| {
            (
                *name,
                cs.iter().map(|&c| part[c] * part[c]).sum::<f64>() / total,
            )
        })
        .fold(("other", 0.0), |b, k| if k.1 > b.1 { k } else { b });
    let radius = crate::linear::SHAPE_RADIUS_M;
    let r = &m.residues[12 * best.0..12 * best.0 + 12];
    let big = r
        .iter()
        .enumerate()
        .map(|(c, v)| v * if c % 6 >= 3 { radius } else { 1.0 })
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap_or(nalgebra::Complex::new(1.0, 0.0));
    let turn = if big.norm() > 0.0 {
        big.conj() / big.norm().powi(2)
    } else {
        nalgebra::Complex::new(1.0, 0.0)
    };
    Mode {
        freq_hz: m.freq_hz,
        damping_ratio: m.damping_ratio,
        stable_orders: m.stable_orders,
        participation: part,
        shape: std::array::from_fn(|c| r[c] * turn * if c % 6 >= 3 { radius } else { 1.0 }),
        reference: best.0,
        label: label.to_string(),
    }
}
