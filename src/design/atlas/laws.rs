//! From the surfaces to the design laws of 2.1.2: contour points per level, the two-line fits of
//! `S_max` (eqs 2.31–2.32), the rotated hyperbolas of `S_min` (eqs 2.33–2.36), the `S_min` points
//! closest to the origin and their line (eq 2.37), and the parameter laws against the level `C`
//! with the thesis's functional forms (eqs 2.38–2.46), each refitted to our points.
//!
//! Reading of the text, checked against the printed laws on the full thesis grid: the four `S_min`
//! line parameters of eqs 2.42–2.45 are those of the two asymptote lines (the hyperbola's first
//! guess, eqs 2.31–2.32 applied to the `S_min` contour); eq 2.37 uses MATLAB-style contour points
//! (edge crossings) and the Euclidean distance to the origin of the `(D, L)` plane; the law of `f`
//! is fitted on levels ≤ 0.85 (2.1.2.2).

use super::contour::{Grid, Point};
use super::fit::{self, HyperbolaFit, LineFit, TwoLines};
use super::{Atlas, AtlasError, GridRange};

/// Fitting choices of the thesis.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AnalysisSpec {
    /// Contour levels (thesis 0.30:0.95:0.01).
    pub levels: GridRange,
    /// Farthest points per side for the straight lines (thesis 750).
    pub n_far: usize,
    /// Nearest points for the hyperbola (thesis 160).
    pub n_near: usize,
    /// Highest level used for the law of `f` (thesis: 0.85, eq 2.46).
    pub f_law_max_level: f64,
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        Self {
            levels: GridRange::new(0.30, 0.95, 0.01),
            n_far: 750,
            n_near: 160,
            f_law_max_level: 0.85,
        }
    }
}

/// Everything measured on one contour level.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LevelFits {
    pub level: f64,
    pub s_max_points: usize,
    pub s_min_points: usize,
    /// Eqs 2.31–2.32 on the `S_max` contour.
    pub s_max_lines: Option<TwoLines>,
    /// Eqs 2.33–2.36 on the `S_min` contour.
    pub s_min_hyperbola: Option<HyperbolaFit>,
    /// The `S_min` contour point closest to the origin `(D, L)` (Fig. 17).
    pub s_min_closest: Option<Point>,
}

/// The functional forms of eqs 2.38–2.46.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum LawForm {
    /// `a/(e^{bC} − 1) + c` (eqs 2.38, 2.42).
    ExpReciprocal,
    /// `a` (eqs 2.39, 2.41).
    Constant,
    /// `aC³ + bC² + cC + d` (eqs 2.40, 2.44).
    Cubic,
    /// `a C/(C − 1)³ − b C^c − d C^e + g` (eq 2.43).
    QSupMin,
    /// `a/(1 − b C^{cC − d}) − e C^{−gC + h}` (eq 2.45).
    QInfMin,
    /// `(aC + b)^c` (eq 2.46).
    Power,
}

impl LawForm {
    pub fn eval(self, k: &[f64], c: f64) -> f64 {
        match self {
            LawForm::ExpReciprocal => k[0] / ((k[1] * c).exp() - 1.0) + k[2],
            LawForm::Constant => k[0],
            LawForm::Cubic => ((k[0] * c + k[1]) * c + k[2]) * c + k[3],
            LawForm::QSupMin => {
                k[0] * c / (c - 1.0).powi(3) - k[1] * c.powf(k[2]) - k[3] * c.powf(k[4]) + k[5]
            }
            LawForm::QInfMin => {
                k[0] / (1.0 - k[1] * c.powf(k[2] * c - k[3])) - k[4] * c.powf(-k[5] * c + k[6])
            }
            LawForm::Power => (k[0] * c + k[1]).powf(k[2]),
        }
    }
    pub fn formula(self) -> &'static str {
        match self {
            LawForm::ExpReciprocal => "a/(e^(bC) - 1) + c",
            LawForm::Constant => "a",
            LawForm::Cubic => "aC^3 + bC^2 + cC + d",
            LawForm::QSupMin => "a C/(C-1)^3 - b C^c - d C^e + g",
            LawForm::QInfMin => "a/(1 - b C^(cC - d)) - e C^(-gC + h)",
            LawForm::Power => "(aC + b)^c",
        }
    }
}

/// One parameter law of eqs 2.38–2.46.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LawDef {
    pub name: &'static str,
    pub equation: &'static str,
    pub form: LawForm,
    /// The coefficients printed in the thesis (also the first guess of our fit).
    pub thesis: &'static [f64],
}

/// Eqs 2.38–2.46 as printed (2.1.2.2).
pub const THESIS_LAWS: [LawDef; 9] = [
    LawDef {
        name: "m_sup,max",
        equation: "2.38",
        form: LawForm::ExpReciprocal,
        thesis: &[1.868, 2.752, 1.102],
    },
    LawDef {
        name: "q_sup,max",
        equation: "2.39",
        form: LawForm::Constant,
        thesis: &[1.16e-4],
    },
    LawDef {
        name: "m_inf,max",
        equation: "2.40",
        form: LawForm::Cubic,
        thesis: &[-0.049, 0.283, -0.010, 1.001],
    },
    LawDef {
        name: "q_inf,max",
        equation: "2.41",
        form: LawForm::Constant,
        thesis: &[1.38e-4],
    },
    LawDef {
        name: "m_sup,min",
        equation: "2.42",
        form: LawForm::ExpReciprocal,
        thesis: &[1.912, 2.804, 1.108],
    },
    LawDef {
        name: "q_sup,min",
        equation: "2.43",
        form: LawForm::QSupMin,
        thesis: &[7.3e-5, 0.682, 0.256, 0.251, 7.756, 0.3612],
    },
    LawDef {
        name: "m_inf,min",
        equation: "2.44",
        form: LawForm::Cubic,
        thesis: &[-0.120, 0.398, -0.069, 1.001],
    },
    LawDef {
        name: "q_inf,min",
        equation: "2.45",
        form: LawForm::QInfMin,
        thesis: &[0.596, 2.097, 38.784, 8.379, 0.065, 6.534, 2.551],
    },
    LawDef {
        name: "f",
        equation: "2.46",
        form: LawForm::Power,
        thesis: &[0.834, 0.431, 6.825],
    },
];

/// Eq 2.37 as printed: `L = 1.205 D + 0.635`, RMSE 0.10.
pub const THESIS_EQ_2_37: (f64, f64, f64) = (1.205, 0.635, 0.10);

/// A law refitted to our per-level values.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LawFit {
    pub name: &'static str,
    pub equation: &'static str,
    pub formula: &'static str,
    pub thesis: Vec<f64>,
    pub ours: Vec<f64>,
    /// RMSE of our fitted law on our points.
    pub rmse: f64,
    /// RMSE of the thesis's law (its coefficients) on our points.
    pub thesis_rmse_on_ours: f64,
    pub points: usize,
    pub converged: bool,
}

/// The full analysis of an atlas.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AtlasAnalysis {
    pub spec: AnalysisSpec,
    pub levels: Vec<LevelFits>,
    /// Eq 2.37: line through the `S_min` points closest to the origin.
    pub eq_2_37: Option<LineFit>,
    pub laws: Vec<LawFit>,
}

/// Levels `from:to:step`, each in (0, 1).
pub fn levels(r: &GridRange) -> Result<Vec<f64>, AtlasError> {
    let bad = |reason| AtlasError::BadLevels {
        from: r.from,
        to: r.to,
        step: r.step,
        reason,
    };
    let v = r
        .values("levels")
        .map_err(|_| bad("not an increasing FROM:TO:STEP range"))?;
    if v.iter().any(|&c| !(c > 0.0 && c < 1.0)) {
        return Err(bad("every level must lie strictly between 0 and 1"));
    }
    Ok(v)
}

/// The `S_min` contour point closest to the origin.
pub fn closest_to_origin(points: &[Point]) -> Option<Point> {
    points
        .iter()
        .copied()
        .min_by(|a, b| (a.0 * a.0 + a.1 * a.1).total_cmp(&(b.0 * b.0 + b.1 * b.1)))
}

/// Contours, fits and laws of an atlas. Levels are processed in parallel (independent).
pub fn analyse(atlas: &Atlas, spec: &AnalysisSpec) -> Result<AtlasAnalysis, AtlasError> {
    use rayon::prelude::*;
    let lv = levels(&spec.levels)?;
    let gmin = Grid {
        xs: &atlas.offset,
        ys: &atlas.link,
        z: &atlas.s_min,
    };
    let gmax = Grid {
        xs: &atlas.offset,
        ys: &atlas.link,
        z: &atlas.s_max,
    };
    let per_level: Vec<LevelFits> = lv
        .par_iter()
        .map(|&c| {
            let pmax = gmax.crossings(c);
            let pmin = gmin.crossings(c);
            LevelFits {
                level: c,
                s_max_points: pmax.len(),
                s_min_points: pmin.len(),
                s_max_lines: fit::two_lines(&pmax, spec.n_far),
                s_min_hyperbola: fit::hyperbola_fit(&pmin, spec.n_far, spec.n_near),
                s_min_closest: closest_to_origin(&pmin),
            }
        })
        .collect();
    let closest: Vec<Point> = per_level.iter().filter_map(|l| l.s_min_closest).collect();
    let eq_2_37 = fit::line_fit(&closest);
    let laws = THESIS_LAWS
        .iter()
        .map(|def| fit_law(def, &per_level, spec))
        .collect();
    Ok(AtlasAnalysis {
        spec: *spec,
        levels: per_level,
        eq_2_37,
        laws,
    })
}

/// The per-level value of a law's parameter.
pub fn parameter(name: &str, l: &LevelFits) -> Option<f64> {
    let mx = l.s_max_lines.as_ref();
    let h = l.s_min_hyperbola.as_ref();
    match name {
        "m_sup,max" => mx.map(|t| t.sup.slope),
        "q_sup,max" => mx.map(|t| t.sup.intercept),
        "m_inf,max" => mx.map(|t| t.inf.slope),
        "q_inf,max" => mx.map(|t| t.inf.intercept),
        // The S_min line parameters are those of the asymptote lines (the hyperbola's first
        // guess): with them our per-level values match eqs 2.42–2.45 to about 0.005, whereas the
        // lines implied by the refined (DC, LC, Ψ) do not (q off by up to 0.8). The refined values
        // stay in `HyperbolaFit`.
        "m_sup,min" => h.map(|t| t.lines.sup.slope),
        "q_sup,min" => h.map(|t| t.lines.sup.intercept),
        "m_inf,min" => h.map(|t| t.lines.inf.slope),
        "q_inf,min" => h.map(|t| t.lines.inf.intercept),
        "f" => h.map(|t| t.f),
        _ => None,
    }
}

fn rmse(form: LawForm, k: &[f64], pts: &[(f64, f64)]) -> f64 {
    let sse: f64 = pts
        .iter()
        .map(|&(c, v)| {
            let r = form.eval(k, c) - v;
            r * r
        })
        .sum();
    (sse / pts.len().max(1) as f64).sqrt()
}

fn fit_law(def: &LawDef, per_level: &[LevelFits], spec: &AnalysisSpec) -> LawFit {
    let pts: Vec<(f64, f64)> = per_level
        .iter()
        .filter(|l| def.name != "f" || l.level <= spec.f_law_max_level + 1e-9)
        .filter_map(|l| parameter(def.name, l).map(|v| (l.level, v)))
        .filter(|p| p.1.is_finite())
        .collect();
    let n = def.thesis.len();
    let (ours, converged) = if pts.len() > n {
        let res = |k: &[f64], r: &mut [f64]| {
            for (i, &(c, v)) in pts.iter().enumerate() {
                r[i] = def.form.eval(k, c) - v;
            }
        };
        let inf = vec![f64::INFINITY; n];
        let ninf = vec![f64::NEG_INFINITY; n];
        let lm = fit::levenberg_marquardt(&res, def.thesis, &ninf, &inf, pts.len());
        (lm.x, lm.converged)
    } else {
        (vec![f64::NAN; n], false)
    };
    LawFit {
        name: def.name,
        equation: def.equation,
        formula: def.form.formula(),
        thesis: def.thesis.to_vec(),
        rmse: rmse(def.form, &ours, &pts),
        thesis_rmse_on_ours: rmse(def.form, def.thesis, &pts),
        ours,
        points: pts.len(),
        converged,
    }
}

impl AtlasAnalysis {
    /// Markdown table: every coefficient, thesis versus ours, and the RMSEs.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        s += "| law | eq | form | coefficient | thesis | ours |\n|---|---|---|---|---|---|\n";
        if let Some(f) = &self.eq_2_37 {
            let (a, b, r) = THESIS_EQ_2_37;
            s += &format!(
                "| L(D) closest points | 2.37 | L = aD + b | a | {a} | {:.4} |\n",
                f.slope
            );
            s += &format!("| | | | b | {b} | {:.4} |\n", f.intercept);
            s += &format!("| | | | RMSE | {r} | {:.4} |\n", f.rmse);
        }
        let names = ["a", "b", "c", "d", "e", "g", "h"];
        // Four decimals, or three significant digits for the tiny intercepts of eqs 2.39/2.41.
        let num = |v: f64| {
            if v != 0.0 && v.abs() < 0.01 {
                format!("{v:.3e}")
            } else {
                format!("{v:.4}")
            }
        };
        for law in &self.laws {
            for (k, (t, o)) in law.thesis.iter().zip(&law.ours).enumerate() {
                let head = if k == 0 {
                    format!("| {} | {} | {} ", law.name, law.equation, law.formula)
                } else {
                    "| | | ".to_string()
                };
                s += &format!("{head}| {} | {t} | {} |\n", names[k], num(*o));
            }
            s += &format!(
                "| | | | RMSE (ours / thesis law on our points) | < 0.05 | {:.4} / {:.4} |\n",
                law.rmse, law.thesis_rmse_on_ours
            );
        }
        s
    }
}
