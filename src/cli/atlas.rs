//! `deltatwin design atlas` and `deltatwin design proportions`: the normalised design atlas of
//! thesis 2.1.2 (surfaces, contours, fits, laws) and the proportions tool built on it.

use super::{CliError, CliResult, emit};
use anyhow::anyhow;
use clap::{Args, ValueEnum};
use deltatwin::design::atlas::{
    self, AtlasSpec, GridRange, Method, Shape,
    laws::{self, AnalysisSpec},
    plot::{self, Surface},
    proportions::{self, Requirement},
};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ShapeArg {
    Square,
    Disc,
}

impl From<ShapeArg> for Shape {
    fn from(s: ShapeArg) -> Self {
        match s {
            ShapeArg::Square => Shape::Square,
            ShapeArg::Disc => Shape::Disc,
        }
    }
}

/// The normalised atlas of 2.1.2 (all lengths in units of the working-square side).
#[derive(Args, Debug)]
pub struct AtlasArgs {
    /// Output directory: s_min.npy, s_max.npy, link.npy, offset.npy, atlas.json, laws.md, PNGs.
    #[arg(long, default_value = "out/atlas")]
    pub out: PathBuf,
    /// Normalised link lengths L, FROM:TO:STEP.
    #[arg(long, default_value = "1:100:0.1", value_parser = super::parse_range)]
    pub l_range: GridRange,
    /// Normalised offsets D = s − b, FROM:TO:STEP.
    #[arg(long, default_value = "1:100:0.1", value_parser = super::parse_range)]
    pub d_range: GridRange,
    /// Sampling step of the working area (side 1).
    #[arg(long, default_value_t = 0.01)]
    pub grid: f64,
    /// Shape of the working area: the thesis's square, or the inscribed disc.
    #[arg(long, value_enum, default_value = "square")]
    pub shape: ShapeArg,
    /// Contour levels, FROM:TO:STEP.
    #[arg(long, default_value = "0.30:0.95:0.01", value_parser = super::parse_range)]
    pub levels: GridRange,
    /// Farthest contour points per side used for the straight lines (thesis 750).
    #[arg(long, default_value_t = 750)]
    pub n_far: usize,
    /// Contour points closest to the origin used for the hyperbola (thesis 160).
    #[arg(long, default_value_t = 160)]
    pub n_near: usize,
    /// Draw every k-th level in the PNG colour maps.
    #[arg(long, default_value_t = 5)]
    pub plot_every: usize,
    /// Skip the PNG colour maps.
    #[arg(long)]
    pub no_plot: bool,
    /// Evaluate every position with the SVD (slow reference, no shortcut).
    #[arg(long)]
    pub exhaustive: bool,
    /// The closed-form kernel at every position, without the exact pruning (same result,
    /// slower; for comparison).
    #[arg(long, conflicts_with = "exhaustive")]
    pub dense: bool,
    #[arg(long)]
    pub json: bool,
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

pub fn run_atlas(a: AtlasArgs) -> CliResult {
    if a.plot_every == 0 {
        return Err(CliError::input(anyhow!("--plot-every must be at least 1")));
    }
    let spec = AtlasSpec {
        link: a.l_range,
        offset: a.d_range,
        side: 1.0,
        step: a.grid,
        shape: a.shape.into(),
    };
    let analysis_spec = AnalysisSpec {
        levels: a.levels,
        n_far: a.n_far,
        n_near: a.n_near,
        ..AnalysisSpec::default()
    };
    // Validate the levels and the output directory before the long computation.
    let level_values = laws::levels(&a.levels).map_err(CliError::input)?;
    if a.n_far < 2 || a.n_near < 2 {
        return Err(CliError::input(anyhow!(
            "--n-far {} / --n-near {}: each fit needs at least 2 points",
            a.n_far,
            a.n_near
        )));
    }
    deltatwin::job::check_output_dir(&a.out, true).map_err(CliError::input)?;
    let load_before = load_average();
    let t0 = Instant::now();
    let method = if a.exhaustive {
        Method::Exhaustive
    } else if a.dense {
        Method::Dense
    } else {
        Method::Fast
    };
    let shown = super::progress::CountProgress::new(a.json, "atlas rows");
    let at = atlas::compute_observed(&spec, method, &|done, total| shown.report(done, total))
        .map_err(CliError::input)?;
    shown.finish();
    let surfaces_s = t0.elapsed().as_secs_f64();
    let load_after = load_average();
    let t1 = Instant::now();
    let analysis = laws::analyse(&at, &analysis_spec).map_err(CliError::input)?;
    let analysis_s = t1.elapsed().as_secs_f64();
    atlas::io::write_atlas(&a.out, &at).map_err(CliError::internal)?;
    if !a.no_plot {
        let plot_levels: Vec<f64> = level_values.iter().copied().step_by(a.plot_every).collect();
        plot::colour_map(&at, Surface::Min, &plot_levels, &a.out.join("s_min.png"))
            .map_err(CliError::internal)?;
        plot::colour_map(&at, Surface::Max, &plot_levels, &a.out.join("s_max.png"))
            .map_err(CliError::internal)?;
    }
    let threads = rayon::current_num_threads();
    let doc = serde_json::json!({
        "atlas": &at,
        "timing": {
            "surfaces_wall_s": surfaces_s,
            "analysis_wall_s": analysis_s,
            "threads": threads,
            "loadavg_before": load_before,
            "loadavg_after": load_after,
        },
        "analysis": &analysis,
        "files": {
            "s_min": "s_min.npy", "s_max": "s_max.npy", "link": "link.npy", "offset": "offset.npy",
            "layout": "float64 (n_L, n_D), C order; S[i, j] at L = link[i], D = offset[j]; 0 = unreachable pair",
        },
    });
    atlas::io::write_json(&a.out.join("atlas.json"), &doc).map_err(CliError::internal)?;
    let table = analysis.markdown();
    std::fs::write(a.out.join("laws.md"), &table).map_err(CliError::internal)?;
    emit(a.json, &doc, || {
        let st = &at.stats;
        let mut s = format!(
            "Normalised atlas (thesis 2.1.2): {} × {} pairs, {} positions each ({:?}), {} reachable pairs\n\
             surfaces: {:.2} s wall on {} threads ({:?} kernel, {:.3e} ICN evaluations, {} SVD fallbacks); load {} → {}\n\
             contours and fits: {:.2} s; files in {}\n",
            at.rows(),
            at.cols(),
            at.positions_per_pair,
            spec.shape,
            st.feasible_pairs,
            surfaces_s,
            threads,
            at.simd,
            st.evaluations as f64,
            st.svd_fallbacks,
            load_before,
            load_after,
            analysis_s,
            a.out.display()
        );
        if let Some(f) = &analysis.eq_2_37 {
            let (ta, tb, tr) = laws::THESIS_EQ_2_37;
            s += &format!(
                "eq 2.37 (S_min points closest to the origin, {} levels): L = {:.4} D + {:.4}, RMSE {:.4}   [thesis: L = {ta} D + {tb}, RMSE {tr}]\n",
                f.points, f.slope, f.intercept, f.rmse
            );
        }
        s += "\n";
        s += &table;
        s
    })
}

/// Smallest proportions for a required ICN over a square working area.
#[derive(Args, Debug)]
pub struct ProportionsArgs {
    /// Required minimum ICN over the working square.
    #[arg(long)]
    pub cmin: f64,
    /// Required maximum ICN over the working square (optional).
    #[arg(long)]
    pub cmax: Option<f64>,
    /// Side of the square working area, m (thesis: 0.04, i.e. ±20 mm).
    #[arg(long, default_value_t = 0.04)]
    pub side: f64,
    /// Platform joint radius b, m (fixed at 0.25 in the thesis).
    #[arg(long, default_value_t = 0.25)]
    pub platform: f64,
    /// Normalised L range of the exact search, FROM:TO:STEP.
    #[arg(long, default_value = "1:30:0.1", value_parser = super::parse_range)]
    pub l_range: GridRange,
    /// Normalised D range of the exact search, FROM:TO:STEP.
    #[arg(long, default_value = "1:30:0.1", value_parser = super::parse_range)]
    pub d_range: GridRange,
    /// Sampling step of the normalised working square.
    #[arg(long, default_value_t = 0.01)]
    pub grid: f64,
    /// Also refit the nine laws on the full thesis atlas and use them (about ten seconds).
    #[arg(long)]
    pub refit_laws: bool,
    #[arg(long)]
    pub json: bool,
}

pub fn run_proportions(a: ProportionsArgs) -> CliResult {
    let req = Requirement {
        c_min: a.cmin,
        c_max: a.cmax,
        side_m: a.side,
        platform_radius_m: a.platform,
    };
    req.validate().map_err(CliError::input)?;
    let spec = AtlasSpec {
        link: a.l_range,
        offset: a.d_range,
        side: 1.0,
        step: a.grid,
        shape: Shape::Square,
    };
    let at = atlas::compute(&spec, Method::Fast).map_err(CliError::input)?;
    let thesis = proportions::proportions(&req, &at, &proportions::thesis_laws())
        .map_err(CliError::input)?;
    let refit = if a.refit_laws {
        let full =
            atlas::compute(&AtlasSpec::thesis(), Method::Fast).map_err(CliError::internal)?;
        let an = laws::analyse(&full, &AnalysisSpec::default()).map_err(CliError::internal)?;
        let ours: Vec<_> = laws::THESIS_LAWS
            .iter()
            .zip(&an.laws)
            .map(|(d, f)| (*d, f.ours.clone()))
            .collect();
        Some(proportions::proportions(&req, &at, &ours).map_err(CliError::internal)?)
    } else {
        None
    };
    let doc = serde_json::json!({ "thesis_laws": &thesis, "refitted_laws": &refit });
    emit(a.json, &doc, || {
        let mm = |p: &Option<proportions::Proportion>| match p {
            Some(p) => format!(
                "L = {:6.3}, D = {:6.3} → l = {:6.1} mm, s = {:6.1} mm  (exact Cmin {:.3}, Cmax {:.3})",
                p.link,
                p.offset,
                p.link_length_m * 1e3,
                p.base_radius_m * 1e3,
                p.c_min,
                p.c_max
            ),
            None => "none in the searched range".into(),
        };
        let mut s = format!(
            "Proportions for Cmin ≥ {}{} over a square of side {} mm (b = {} mm; l = L·side, s = D·side + b):\n",
            a.cmin,
            a.cmax.map(|c| format!(", Cmax ≥ {c}")).unwrap_or_default(),
            a.side * 1e3,
            a.platform * 1e3
        );
        s += &format!(
            "  laws (thesis coefficients), closest to origin:  {}\n",
            mm(&thesis.laws_closest)
        );
        if let Some(r) = &refit {
            s += &format!(
                "  laws (refitted), closest to origin:             {}\n",
                mm(&r.laws_closest)
            );
        }
        s += &format!(
            "  exact surfaces, closest to origin:              {}\n",
            mm(&thesis.exact_closest)
        );
        s += &format!(
            "  exact surfaces, smallest l + s:                 {}\n",
            mm(&thesis.exact_smallest_sum)
        );
        s += &format!(
            "  thesis design (215 / 420 mm at side 40 mm):     {}\n",
            mm(&Some(thesis.thesis_design))
        );
        s
    })
}
