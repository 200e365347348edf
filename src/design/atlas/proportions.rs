//! Proportions of a delta for a required performance (2.1.2.1, last paragraphs): the smallest
//! `(L, D)` with `C_min ≥ C*_min` (and optionally `C_max ≥ C*_max`), from the laws and from the
//! exact surfaces, scaled to a real working square.
//!
//! Scaling: the atlas is normalised by the side `a` of the working square, so a normalised pair
//! `(L, D)` is the machine `l = L·a`, `s = D·a + b` for any platform joint radius `b` (only
//! `D = s − b` enters the Jacobian, eq 2.22). The thesis fixes `b = 250 mm`; its design
//! `l = 215 mm`, `s = 420 mm` for `a = 40 mm` is the normalised pair `L = 5.375`, `D = 4.25`.
//!
//! "Smallest" follows the thesis: the point closest to the origin of the `(D, L)` plane (the
//! definition behind eq 2.37). The pair with the smallest `L + D` (i.e. smallest `l + s`, the
//! criterion of the 2.1.1 grid search) is reported too.

use super::fit::to_hyperbola_frame;
use super::laws::{LawDef, THESIS_LAWS};
use super::{Atlas, AtlasError, Sample, Shape, reference};

/// A normalised pair and the machine it gives.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Proportion {
    /// Normalised link length `L`.
    pub link: f64,
    /// Normalised offset `D`.
    pub offset: f64,
    /// `l = L·a`, m.
    pub link_length_m: f64,
    /// `s = D·a + b`, m.
    pub base_radius_m: f64,
    /// Exact `C_min`, `C_max` of this pair on the normalised sample.
    pub c_min: f64,
    pub c_max: f64,
}

/// The requirement.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Requirement {
    pub c_min: f64,
    pub c_max: Option<f64>,
    /// Side `a` of the square working area, m.
    pub side_m: f64,
    /// Platform joint radius `b`, m (thesis 0.25).
    pub platform_radius_m: f64,
}

impl Requirement {
    pub fn validate(&self) -> Result<(), AtlasError> {
        let bad = |what: &str, reason: &str| AtlasError::Fit {
            what: what.to_string(),
            reason: reason.to_string(),
        };
        if !(self.c_min > 0.0 && self.c_min < 1.0) {
            return Err(bad("--cmin", "must lie strictly between 0 and 1"));
        }
        if let Some(c) = self.c_max
            && !(c > 0.0 && c <= 1.0)
        {
            return Err(bad("--cmax", "must lie in (0, 1]"));
        }
        if !(self.side_m.is_finite() && self.side_m > 0.0) {
            return Err(bad("--side", "must be a length > 0 (m)"));
        }
        if !(self.platform_radius_m.is_finite() && self.platform_radius_m > 0.0) {
            return Err(bad("--platform", "must be a length > 0 (m)"));
        }
        Ok(())
    }

    /// The machine of a normalised pair, with its exact ICN extremes on `sample`.
    pub fn proportion(&self, link: f64, offset: f64, sample: &Sample) -> Proportion {
        let (c_min, c_max) = reference::exhaustive_extremes(link, offset, sample);
        Proportion {
            link,
            offset,
            link_length_m: link * self.side_m,
            base_radius_m: offset * self.side_m + self.platform_radius_m,
            c_min,
            c_max,
        }
    }
}

/// The region the laws predict: inside the `S_min` hyperbola of level `c_min` and, if asked,
/// between the two `S_max` lines of level `c_max`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LawRegion {
    pub dc: f64,
    pub lc: f64,
    pub psi: f64,
    pub m: f64,
    pub f: f64,
    /// `(m_inf, q_inf, m_sup, q_sup)` of the `S_max` wedge.
    pub s_max_wedge: Option<(f64, f64, f64, f64)>,
}

fn law<'a>(laws: &'a [(LawDef, Vec<f64>)], name: &str) -> &'a (LawDef, Vec<f64>) {
    laws.iter()
        .find(|(d, _)| d.name == name)
        .expect("all nine laws are present")
}

impl LawRegion {
    /// Evaluate the nine laws (`(definition, coefficients)`, e.g. [`thesis_laws`]) at the levels.
    pub fn new(laws: &[(LawDef, Vec<f64>)], c_min: f64, c_max: Option<f64>) -> Self {
        let at = |name: &str, c: f64| {
            let (d, k) = law(laws, name);
            d.form.eval(k, c)
        };
        let (ms, qs) = (at("m_sup,min", c_min), at("q_sup,min", c_min));
        let (mi, qi) = (at("m_inf,min", c_min), at("q_inf,min", c_min));
        let dc = (qi - qs) / (ms - mi); // eq 2.34
        let lc = mi * dc + qi;
        let psi = std::f64::consts::FRAC_PI_2 - ms.atan(); // eq 2.35
        let m = (std::f64::consts::FRAC_PI_2 - ms.atan() + mi.atan()).tan(); // eq 2.36
        let s_max_wedge = c_max.map(|c| {
            (
                at("m_inf,max", c),
                at("q_inf,max", c),
                at("m_sup,max", c),
                at("q_sup,max", c),
            )
        });
        Self {
            dc,
            lc,
            psi,
            m,
            f: at("f", c_min),
            s_max_wedge,
        }
    }

    /// Whether `(D, L)` is predicted to meet the requirement.
    pub fn contains(&self, offset: f64, link: f64) -> bool {
        let (x, y) = to_hyperbola_frame((offset, link), self.dc, self.lc, self.psi);
        let inside = x > 0.0 && y >= self.m * x + self.f / x;
        let wedge = self
            .s_max_wedge
            .is_none_or(|(mi, qi, ms, qs)| link >= mi * offset + qi && link <= ms * offset + qs);
        inside && wedge
    }
}

/// The thesis's laws with their printed coefficients.
pub fn thesis_laws() -> Vec<(LawDef, Vec<f64>)> {
    THESIS_LAWS
        .iter()
        .map(|d| (*d, d.thesis.to_vec()))
        .collect()
}

/// The result of the proportions tool.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Proportions {
    pub requirement: Requirement,
    pub region: LawRegion,
    /// Closest to the origin inside the law region (searched on a 0.01 grid, `D, L ≤ 100`).
    pub laws_closest: Option<Proportion>,
    /// Closest to the origin among the exact surface pairs meeting the requirement.
    pub exact_closest: Option<Proportion>,
    /// Smallest `L + D` (`l + s`) among the exact surface pairs meeting the requirement.
    pub exact_smallest_sum: Option<Proportion>,
    /// The thesis's design (215 / 420 mm, b = 250 mm) in the same normalisation.
    pub thesis_design: Proportion,
}

/// Search `(D, L)` on a 0.01 grid for the point of the law region closest to the origin.
pub fn closest_in_region(region: &LawRegion) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64, f64)> = None;
    for j in 0..=10_000 {
        let d = j as f64 * 0.01;
        // For each D the first L (upwards) inside is the closest for that D.
        for i in 0..=10_000 {
            let l = i as f64 * 0.01;
            if let Some((_, _, r)) = best
                && d * d + l * l >= r
            {
                break;
            }
            if region.contains(d, l) {
                let r = d * d + l * l;
                if best.is_none_or(|b| r < b.2) {
                    best = Some((d, l, r));
                }
                break;
            }
        }
    }
    best.map(|(d, l, _)| (d, l))
}

/// Find the proportions. `atlas` holds the exact surfaces to search (any grid, normalised by a
/// square of side 1); `laws` the nine laws to use for the law-based answer.
pub fn proportions(
    req: &Requirement,
    atlas: &Atlas,
    laws: &[(LawDef, Vec<f64>)],
) -> Result<Proportions, AtlasError> {
    req.validate()?;
    let sample = Sample::new(Shape::Square, atlas.spec.side, atlas.spec.step)?;
    let region = LawRegion::new(laws, req.c_min, req.c_max);
    let laws_closest = closest_in_region(&region).map(|(d, l)| req.proportion(l, d, &sample));
    let cmax = req.c_max.unwrap_or(0.0);
    let mut closest: Option<(usize, usize, f64)> = None;
    let mut smallest: Option<(usize, usize, f64)> = None;
    for i in 0..atlas.rows() {
        for j in 0..atlas.cols() {
            let (lo, hi) = atlas.at(i, j);
            if lo >= req.c_min && hi >= cmax && hi > 0.0 {
                let (l, d) = (atlas.link[i], atlas.offset[j]);
                let r = l * l + d * d;
                if closest.is_none_or(|c| r < c.2) {
                    closest = Some((i, j, r));
                }
                if smallest.is_none_or(|c| l + d < c.2) {
                    smallest = Some((i, j, l + d));
                }
            }
        }
    }
    let pick = |c: Option<(usize, usize, f64)>| {
        c.map(|(i, j, _)| req.proportion(atlas.link[i], atlas.offset[j], &sample))
    };
    let thesis_design = req.proportion(0.215 / 0.040, (0.420 - 0.250) / 0.040, &sample);
    // The thesis design is expressed for its own square (40 mm) and platform radius.
    let thesis_design = Proportion {
        link_length_m: 0.215,
        base_radius_m: 0.420,
        ..thesis_design
    };
    Ok(Proportions {
        requirement: *req,
        region,
        laws_closest,
        exact_closest: pick(closest),
        exact_smallest_sum: pick(smallest),
        thesis_design,
    })
}
