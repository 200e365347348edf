//! Small reusable PNG line plots (plotters, bitmap backend): a figure is a grid of panels, each
//! with a title, axis labels, linear or log axes, several named series and a legend.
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

fn ensure_font() -> Result<(), PlotError> {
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

fn tick_label(v: f64, scale: AxisScale) -> String {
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

/// Draw `figure` to a PNG file.
pub fn render_png(figure: &Figure, path: &Path) -> Result<(), PlotError> {
    ensure_font()?;
    if figure.rows * figure.cols < figure.panels.len() || figure.rows == 0 || figure.cols == 0 {
        return Err(PlotError::Layout {
            message: format!(
                "{} panels do not fit a {} x {} grid",
                figure.panels.len(),
                figure.rows,
                figure.cols
            ),
        });
    }
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let root = BitMapBackend::new(path, (figure.width_px, figure.height_px)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let root = root
        .titled(&figure.title, ("sans-serif", 22))
        .map_err(|e| draw_err(&e))?;
    let areas = root.split_evenly((figure.rows, figure.cols));
    for (panel, area) in figure.panels.iter().zip(areas.iter()) {
        draw_panel(panel, area).map_err(|e| draw_err(&e))?;
    }
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn draw_panel(
    panel: &Panel,
    area: &Area<'_>,
) -> Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>> {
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
    let all = data.iter().flatten();
    let bounds = |pick: fn(&(f64, f64)) -> f64, range: Option<(f64, f64)>, scale| {
        if let Some((lo, hi)) = range {
            let lo = transform(lo, scale).unwrap_or(0.0);
            let hi = transform(hi, scale).unwrap_or(1.0);
            return (lo, hi);
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in all.clone() {
            lo = lo.min(pick(p));
            hi = hi.max(pick(p));
        }
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        padded_range(lo, hi)
    };
    let (x0, x1) = bounds(|p| p.0, panel.x_range, panel.x_scale);
    let (y0, y1) = bounds(|p| p.1, panel.y_range, panel.y_scale);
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
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(2)))?
            .label(s.name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_readable() {
        assert_eq!(tick_label(1.0, AxisScale::Log), "10");
        assert_eq!(tick_label(2.0, AxisScale::Log), "100");
        assert_eq!(tick_label(0.5, AxisScale::Linear), "0.5");
        assert_eq!(tick_label(12.345, AxisScale::Linear), "12.3");
        assert_eq!(tick_label(0.0, AxisScale::Linear), "0");
    }

    #[test]
    fn renders_a_png_with_log_axes_and_legend() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let series = |name: &str, k: f64| Series {
            name: name.into(),
            points: (1..100)
                .map(|i| (i as f64, k * (i as f64).sqrt()))
                .collect(),
            color: None,
        };
        let fig = Figure {
            title: "test".into(),
            rows: 1,
            cols: 2,
            panels: vec![
                Panel {
                    title: "log-log".into(),
                    x_label: "f [Hz]".into(),
                    y_label: "|T|".into(),
                    x_scale: AxisScale::Log,
                    y_scale: AxisScale::Log,
                    series: vec![series("a", 1.0), series("b", 2.0)],
                    ..Default::default()
                },
                Panel {
                    title: "lin".into(),
                    series: vec![series("c", -1.0)],
                    ..Default::default()
                },
            ],
            width_px: 400,
            height_px: 200,
        };
        render_png(&fig, &path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let bad = Figure {
            rows: 1,
            cols: 1,
            ..fig
        };
        assert!(matches!(
            render_png(&bad, &path),
            Err(PlotError::Layout { .. })
        ));
    }
}
