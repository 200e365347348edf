//! The modes of the virtual EMA from the modal fit's poles (thesis 3.1 EMA table: platform
//! rotation about vertical, platform pitch, structure translation / rotation / roto-translation
//! on the supports): participation from the residues, a complex shape on the 12 coordinates, a
//! label in the thesis table's words, and the test for a pole that is a sum of two lower ones
//! (a quadratic nonlinearity's response, not a mode).
//!
//! Owns [`Mode`] and [`KINDS`]. Uses [`crate::analysis::modal_fit`] (the fitted poles) and
//! [`crate::linear::SHAPE_RADIUS_M`] (shapes comparable with the linear model's by MAC).

use crate::analysis::modal_fit::FittedMode;
use serde::Serialize;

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
    /// The hit (index in [`super::ModalTest::hits`]) whose residues give the shape.
    pub reference: usize,
    /// Thesis-table words for the mode: the kind of motion ([`KINDS`]) holding the largest share
    /// of the participation.
    pub label: String,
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
pub(super) fn is_intermodulation(c: &FittedMode, all: &[FittedMode]) -> bool {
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
pub(super) fn mode_of(m: &FittedMode, hits: usize, scale: &dyn Fn(usize) -> f64) -> Mode {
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
