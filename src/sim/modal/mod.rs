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
//!   structure) from the band's low edge to [`ModalOptions::fit_top_hz`] (past the band, so that
//!   the heavily damped modes above it do not leak into the band's residues) are fitted together
//!   ([`crate::analysis::modal_fit`]: poly-reference LSCF poles over the hits by default, with
//!   residues from the poles' participations; the scalar LSCF's with [`ModalOptions::scalar`],
//!   residues channel by channel; for the orders 2…[`ModalOptions::max_order`], the
//!   stabilisation test). Each stable pole in the band is a mode: natural frequency and damping ratio of the pole (the damping
//!   includes the integrator's numerical part), participation from the residues, a complex
//!   shape on the 12 coordinates, and a label: the kind of motion (the thesis table's words,
//!   [`KINDS`]) holding the largest share of the participation (rotations scaled by a radius
//!   so that metres compare with metres). A pole at the sum of two lower poles is the
//!   response of a quadratic nonlinearity (the hit on rapier's finite rotations), not a mode,
//!   and is left out of the modes (it stays in the fit). Until issue 12 the modes were peaks picked on a sum
//!   of |H| with half-power damping (limited by the 1/record bins).
//!
//! Files: [`protocol`] (the hits, the options, the response coordinates and one simulated test),
//! [`modes`] (a mode from a fitted pole: participation, shape, label; the intermodulation
//! poles left out); here the test end to end: the runs in parallel, the FRFs relative to the
//! structure, the fit.

mod modes;
mod protocol;

pub use modes::{KINDS, Mode};
pub use protocol::{COORDINATES, Hit, ModalOptions, Struck};

use super::{SimError, TwinConfig};
use crate::analysis::modal_fit::{self, FitOptions, FrfChannel, FrfKind, FrfSet, ModalFit};
use crate::analysis::{ImpactWindows, frf_impact};
use crate::model::Machine;
use modes::{is_intermodulation, mode_of};
use nalgebra::Vector3;
use protocol::{run_one, steps_of};
use rayon::prelude::*;
use serde::Serialize;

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
            && options.settle_s.is_finite()
            && options.record_s.is_finite()
            && options.band_hz[0] >= 0.0
            && options.band_hz[1] > options.band_hz[0]
            && options.fit_top_hz >= options.band_hz[1]
            && options.fit_top_hz.is_finite()
            && options.radius_m > 0.0
            && options.max_order >= 2
            && options.min_stable_orders >= 1
            && options.max_damping_ratio > 0.0
            && options.max_damping_ratio < 1.0)
    {
        return Err(SimError::InvalidModalOptions {
            hits: hits.len(),
            options: Box::new(options.clone()),
        });
    }
    // A pose outside the workspace, or a settling time too short to reach it, is refused
    // before any run starts.
    super::pose::pose_setpoints(machine, options.pose_offset_m)?;
    protocol::pose_move(options).check(config.solver.dt_s)?;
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
    // The fit reaches past the band (`ModalOptions::fit_top_hz`); its modes are reported
    // within the band only.
    let fit_lines: Vec<usize> = (0..bins)
        .filter(|&k| freq_hz[k] >= options.band_hz[0] && freq_hz[k] <= options.fit_top_hz)
        .collect();
    // The fit reads every hit's 12 relative coordinates as one channel each (receptances).
    let mut channels = Vec::with_capacity(12 * hits.len());
    for (h, hit) in frfs.iter().zip(hits) {
        let rel: Vec<[nalgebra::Complex<f64>; 12]> =
            fit_lines.iter().map(|&k| relative(h, k)).collect();
        for (c, name) in COORDINATES.iter().enumerate() {
            channels.push(FrfChannel {
                response: name.to_string(),
                reference: hit.name.clone(),
                values: rel.iter().map(|r| r[c]).collect(),
            });
        }
    }
    let set = FrfSet::new(
        fit_lines.iter().map(|&k| freq_hz[k]).collect(),
        FrfKind::Receptance,
        channels,
    )
    .map_err(|source| SimError::ModalFit { source })?;
    // A short record has few lines in the band: the order is capped below their number and,
    // for the poly-reference fit (up to `order × hits / 2` physical poles of an order), so that
    // LSFD keeps more lines than unknowns (2 per pole, 4 residual terms).
    let cap = if options.poly_reference {
        fit_lines.len().saturating_sub(4) / hits.len().max(1)
    } else {
        fit_lines.len().saturating_sub(1)
    };
    let fit_options = FitOptions {
        band_hz: None,
        max_order: options.max_order.min(cap).max(2),
        poly_reference: options.poly_reference,
        thresholds: modal_fit::StabilityThresholds {
            max_damping_ratio: options.max_damping_ratio,
            ..Default::default()
        },
    };
    let fit = modal_fit::fit(&set, &fit_options).map_err(|source| SimError::ModalFit { source })?;
    let kept: Vec<&modal_fit::FittedMode> = fit
        .modes
        .iter()
        .filter(|c| !is_intermodulation(c, &fit.modes))
        // The fit's shorter-lived poles stay in its LSFD (residual terms for the ζ 0.48
        // pitch's broad response: without them the residues of the modes absorb it and the
        // 25 / 30 Hz translations read as pitch) but are not modes.
        .filter(|c| c.stable_orders >= options.min_stable_orders)
        .collect();
    let modes = kept
        .iter()
        .filter(|c| c.freq_hz >= options.band_hz[0] && c.freq_hz <= options.band_hz[1])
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
