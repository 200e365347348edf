//! Small reusable PNG plots (plotters, bitmap backend): a figure is a grid of panels, each with a
//! title, axis labels, linear or log axes, several named series and a legend; a [`Sheet`] also
//! takes grouped bar charts ([`BarPanel`], e.g. twin vs thesis per category).
//!
//! Figures are drawn into an in-memory RGB buffer and encoded to PNG bytes ([`render_png_bytes`],
//! [`render_sheet_png`]), so that files are written atomically through
//! [`crate::report::write_atomic`] and the same figure always gives the same bytes.
//!
//! Text is drawn with the DejaVu Sans font shipped in `assets/fonts/` (Bitstream Vera licence,
//! beside it) and compiled into the binary, so no system font is needed at run time.
//!
//! A log axis is drawn by plotting `log10(value)` on a linear axis and labelling the ticks with
//! `10^tick`; non-positive values on a log axis are dropped (they have no place on it).

use std::path::Path;
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static FONT_REGISTERED: OnceLock<bool> = OnceLock::new();

/// Errors of drawing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("the bundled font could not be loaded")]
    Font,
    #[error("cannot draw {path}: {message}")]
    Draw { path: String, message: String },
    #[error("figure layout: {message}")]
    Layout { message: String },
}

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AxisScale {
    #[default]
    Linear,
    Log,
}

/// One named line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    /// `(x, y)` in data units.
    pub points: Vec<(f64, f64)>,
    /// RGB; `None` picks from the palette by position.
    pub color: Option<(u8, u8, u8)>,
}

/// One panel of a figure.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_scale: AxisScale,
    pub y_scale: AxisScale,
    pub series: Vec<Series>,
    /// Axis ranges in data units; `None` = fit the data.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
}

/// A grid of panels, filled row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub rows: usize,
    pub cols: usize,
    pub panels: Vec<Panel>,
    pub width_px: u32,
    pub height_px: u32,
}

const PALETTE: [(u8, u8, u8); 6] = [
    (0, 90, 181),
    (220, 50, 32),
    (0, 150, 70),
    (150, 60, 170),
    (230, 140, 0),
    (60, 60, 60),
];

pub(crate) fn ensure_font() -> Result<(), PlotError> {
    let ok = *FONT_REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

fn transform(v: f64, scale: AxisScale) -> Option<f64> {
    match scale {
        AxisScale::Linear => v.is_finite().then_some(v),
        AxisScale::Log => (v > 0.0 && v.is_finite()).then(|| v.log10()),
    }
}

/// An axis tick's label: a few significant digits, no trailing zeros.
pub fn tick_label(v: f64, scale: AxisScale) -> String {
    let x = match scale {
        AxisScale::Linear => v,
        AxisScale::Log => 10f64.powf(v),
    };
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor();
    if !(-3.0..5.0).contains(&mag) {
        return format!("{x:.1e}");
    }
    // Three significant digits, trailing zeros trimmed.
    let decimals = (2.0 - mag).max(0.0) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn padded_range(lo: f64, hi: f64) -> (f64, f64) {
    if (hi - lo).abs() < 1e-12 * (1.0 + lo.abs()) {
        (lo - 0.5, hi + 0.5)
    } else {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    }
}

/// A grouped bar chart: one cluster of bars per category, one bar per group in each cluster
/// (e.g. categories = frequencies, groups = "twin" and "thesis"). A NaN value leaves its bar out.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BarPanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub categories: Vec<String>,
    pub groups: Vec<BarGroup>,
    /// `None` = fit the data (and zero).
    pub y_range: Option<(f64, f64)>,
}

/// One named set of bars, one value per category.
#[derive(Debug, Clone, PartialEq)]
pub struct BarGroup {
    pub name: String,
    pub values: Vec<f64>,
    pub color: Option<(u8, u8, u8)>,
}

/// One cell of a [`Sheet`].
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Lines(Panel),
    Bars(BarPanel),
}

/// A grid of line and bar panels, filled row by row (a [`Figure`] that may hold bar charts).
#[derive(Debug, Clone, PartialEq)]
pub struct Sheet {
    pub title: String,
    pub rows: usize,
    pub cols: usize,
    pub cells: Vec<Cell>,
    pub width_px: u32,
    pub height_px: u32,
}

impl From<Figure> for Sheet {
    fn from(f: Figure) -> Self {
        Sheet {
            title: f.title,
            rows: f.rows,
            cols: f.cols,
            cells: f.panels.into_iter().map(Cell::Lines).collect(),
            width_px: f.width_px,
            height_px: f.height_px,
        }
    }
}

/// Draw `figure` to a PNG file, atomically (see [`crate::report::write_atomic`]).
pub fn render_png(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    let bytes = render_png_bytes(figure)?;
    crate::report::write_atomic(path, &bytes).map_err(|e| PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Draw `figure` and encode it as PNG bytes.
pub fn render_png_bytes(figure: &Figure) -> Result<Vec<u8>, PlotError> {
    render_sheet_png(&Sheet::from(figure.clone()))
}

/// Draw `sheet` and encode it as PNG bytes (8-bit RGB).
pub fn render_sheet_png(sheet: &Sheet) -> Result<Vec<u8>, PlotError> {
    use image::ImageEncoder;
    ensure_font()?;
    if sheet.rows * sheet.cols < sheet.cells.len() || sheet.rows == 0 || sheet.cols == 0 {
        return Err(PlotError::Layout {
            message: format!(
                "{} panels do not fit a {} x {} grid",
                sheet.cells.len(),
                sheet.rows,
                sheet.cols
            ),
        });
    }
    if sheet.width_px == 0 || sheet.height_px == 0 {
        return Err(PlotError::Layout {
            message: format!("empty image {} x {} px", sheet.width_px, sheet.height_px),
        });
    }
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: format!("figure `{}`", sheet.title),
        message: e.to_string(),
    };
    let (w, h) = (sheet.width_px, sheet.height_px);
    let mut rgb = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&e))?;
        let root = root
            .titled(&sheet.title, ("sans-serif", 22))
            .map_err(|e| draw_err(&e))?;
        let areas = root.split_evenly((sheet.rows, sheet.cols));
        for (cell, area) in sheet.cells.iter().zip(areas.iter()) {
            match cell {
                Cell::Lines(p) => draw_panel(p, area),
                Cell::Bars(b) => draw_bars(b, area),
            }
            .map_err(|e| draw_err(&e))?;
        }
        root.present().map_err(|e| draw_err(&e))?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| draw_err(&e))?;
    Ok(png)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

fn draw_bars(panel: &BarPanel, area: &Area<'_>) -> DrawResult {
    let n = panel.categories.len().max(1);
    let (y0, y1) = match panel.y_range {
        Some(r) => r,
        None => {
            // Bars grow from zero, so zero is always in range.
            let (lo, hi) = panel
                .groups
                .iter()
                .flat_map(|g| g.values.iter().copied())
                .filter(|v| v.is_finite())
                .fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
            let (lo, hi) = padded_range(lo, hi);
            // Headroom for the legend in the upper right corner.
            (lo, hi + 0.25 * (hi - lo))
        }
    };
    let (x0, x1) = (-0.5, n as f64 - 0.5);
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(52)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let cats = &panel.categories;
    // Category names at the integer positions; plotters' "nice" tick steps land on them when
    // asked for as many labels as there are categories.
    let cat_label = |v: &f64| {
        let i = v.round();
        if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < cats.len() {
            cats[i as usize].clone()
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&cat_label)
        .y_label_formatter(&|v| tick_label(*v, AxisScale::Linear))
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .draw()?;
    let groups = panel.groups.len().max(1);
    let width = 0.8 / groups as f64;
    for (gi, g) in panel.groups.iter().enumerate() {
        let (r, gr, b) = g.color.unwrap_or(PALETTE[gi % PALETTE.len()]);
        let color = RGBColor(r, gr, b);
        let bars = g
            .values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(i, &v)| {
                let left = i as f64 - 0.4 + gi as f64 * width;
                Rectangle::new(
                    [(left, v.max(0.0)), (left + 0.92 * width, v.min(0.0))],
                    color.filled(),
                )
            });
        let drawn = chart.draw_series(bars)?;
        if !g.name.is_empty() {
            drawn.label(g.name.as_str()).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled())
            });
        }
    }
    chart.draw_series(LineSeries::new(
        [(x0, 0.0), (x1, 0.0)],
        BLACK.stroke_width(1),
    ))?;
    if panel.groups.iter().any(|g| !g.name.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}

/// Axis range: the fixed `range` (in data units, transformed by `scale`), or the padded extent
/// of the (transformed) points.
fn axis_bounds(
    data: &[Vec<(f64, f64)>],
    pick: fn(&(f64, f64)) -> f64,
    range: Option<(f64, f64)>,
    scale: AxisScale,
) -> (f64, f64) {
    if let Some((lo, hi)) = range {
        let lo = transform(lo, scale).unwrap_or(0.0);
        let hi = transform(hi, scale).unwrap_or(1.0);
        return (lo, hi);
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in data.iter().flatten() {
        lo = lo.min(pick(p));
        hi = hi.max(pick(p));
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    padded_range(lo, hi)
}

fn draw_panel(panel: &Panel, area: &Area<'_>) -> DrawResult {
    let data: Vec<Vec<(f64, f64)>> = panel
        .series
        .iter()
        .map(|s| {
            s.points
                .iter()
                .filter_map(|&(x, y)| {
                    Some((transform(x, panel.x_scale)?, transform(y, panel.y_scale)?))
                })
                .collect()
        })
        .collect();
    let (x0, x1) = axis_bounds(&data, |p| p.0, panel.x_range, panel.x_scale);
    // Plotters does not clip line series to the plotting area: points outside the x range
    // (e.g. an FRF above its analysis band, where H1 is noise) are dropped, the y range is taken
    // from what remains, and values beyond a fixed y range are drawn on its edge.
    let data: Vec<Vec<(f64, f64)>> = data
        .into_iter()
        .map(|pts| pts.into_iter().filter(|p| p.0 >= x0 && p.0 <= x1).collect())
        .collect();
    let (y0, y1) = axis_bounds(&data, |p| p.1, panel.y_range, panel.y_scale);
    let data: Vec<Vec<(f64, f64)>> = data
        .into_iter()
        .map(|pts| {
            pts.into_iter()
                .map(|(x, y)| (x, y.max(y0.min(y1)).min(y1.max(y0))))
                .collect()
        })
        .collect();
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(52)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let (xs, ys) = (panel.x_scale, panel.y_scale);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&|v| tick_label(*v, xs))
        .y_label_formatter(&|v| tick_label(*v, ys))
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .draw()?;
    for (i, (s, pts)) in panel.series.iter().zip(&data).enumerate() {
        let (r, g, b) = s.color.unwrap_or(PALETTE[i % PALETTE.len()]);
        let color = RGBColor(r, g, b);
        // plotters draws wide polylines with miter joins: on dense, jagged data (an FRF above
        // 40 Hz) the joins spike out of the panel (plotters issue #549). Dense series are drawn
        // one pixel wide.
        let width = if pts.len() > 400 { 1 } else { 2 };
        let drawn = chart.draw_series(LineSeries::new(
            pts.iter().copied(),
            color.stroke_width(width),
        ))?;
        // An unnamed series (e.g. the second edge of a band) gets no legend entry.
        if !s.name.is_empty() {
            drawn.label(s.name.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        }
    }
    if panel.series.iter().any(|s| !s.name.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
    }
    Ok(())
}
