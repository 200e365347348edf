//! The stabilisation diagram of a modal fit as a PNG (plotters, bitmap backend, the bundled
//! font of [`super::plot`]): model order against frequency, one marker per pole by its
//! standing against the previous order (stable in frequency, damping and vector: filled
//! circle; frequency and damping: triangle; frequency only: cross; new: dot), the selected
//! modes as vertical lines, and a summary FRF magnitude (log, scaled onto the order axis) for
//! orientation. Written atomically through [`super::write_atomic`].

use super::plot::{PlotError, ensure_font};
use crate::analysis::modal_fit::{ModalFit, PoleStatus};
use plotters::prelude::*;
use std::path::Path;

/// Draw the diagram of `fit`; `curve` = (frequency Hz, magnitude) of a summary FRF (e.g. the
/// sum of |H| over the channels), drawn on a log scale behind the poles.
pub fn stabilisation_png(
    fit: &ModalFit,
    title: &str,
    curve: &[(f64, f64)],
) -> Result<Vec<u8>, PlotError> {
    use image::ImageEncoder;
    ensure_font()?;
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: format!("stabilisation diagram `{title}`"),
        message: e.to_string(),
    };
    let (w, h) = (1200u32, 700u32);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| draw_err(&e))?;
        draw(&root, fit, title, curve).map_err(|e| draw_err(&e))?;
        root.present().map_err(|e| draw_err(&e))?;
    }
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| draw_err(&e))?;
    Ok(png)
}

/// [`stabilisation_png`] written to `path`, atomically.
pub fn write_stabilisation_png(
    path: &Path,
    fit: &ModalFit,
    title: &str,
    curve: &[(f64, f64)],
) -> Result<(), PlotError> {
    let bytes = stabilisation_png(fit, title, curve)?;
    super::write_atomic(path, &bytes).map_err(|e| PlotError::Draw {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// A marker class of the diagram: legend name, which poles, colour.
type MarkerClass = (&'static str, fn(&PoleStatus) -> bool, RGBColor);

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;
type DrawResult =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

fn draw(root: &Area<'_>, fit: &ModalFit, title: &str, curve: &[(f64, f64)]) -> DrawResult {
    let [f0, f1] = fit.band_hz;
    let top = fit
        .stabilisation
        .orders
        .last()
        .map_or(2.0, |o| o.order as f64)
        + 2.0;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(f0..f1, 0.0..top)?;
    chart
        .configure_mesh()
        .x_desc("frequency (Hz)")
        .y_desc("model order")
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()?;
    // The summary curve: log10 magnitude mapped onto [0, top].
    let logs: Vec<(f64, f64)> = curve
        .iter()
        .filter(|(f, m)| *f >= f0 && *f <= f1 && *m > 0.0 && m.is_finite())
        .map(|&(f, m)| (f, m.log10()))
        .collect();
    let (lo, hi) = logs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    if hi > lo {
        let grey = RGBColor(150, 150, 150);
        chart
            .draw_series(LineSeries::new(
                logs.iter().map(|&(f, l)| (f, (l - lo) / (hi - lo) * top)),
                grey.stroke_width(1),
            ))?
            .label("summary |H| (log, scaled)")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], grey));
    }
    let red = RGBColor(220, 50, 32);
    for m in &fit.modes {
        chart.draw_series(LineSeries::new(
            [(m.freq_hz, 0.0), (m.freq_hz, top)],
            red.mix(0.5).stroke_width(1),
        ))?;
    }
    let classes: [MarkerClass; 4] = [
        ("new", |s| !s.frequency, RGBColor(120, 120, 120)),
        (
            "stable f",
            |s| s.frequency && !s.damping,
            RGBColor(230, 140, 0),
        ),
        (
            "stable f, ζ",
            |s| s.frequency && s.damping && !s.vector,
            RGBColor(0, 90, 181),
        ),
        ("stable f, ζ, vector", |s| s.stable(), RGBColor(0, 150, 70)),
    ];
    for (k, (name, test, color)) in classes.iter().enumerate() {
        let pts: Vec<(f64, f64)> = fit
            .stabilisation
            .orders
            .iter()
            .zip(&fit.stabilisation.status)
            .flat_map(|(o, st)| {
                o.poles
                    .iter()
                    .zip(st)
                    .filter(|(_, s)| test(s))
                    .map(move |(p, _)| (p.freq_hz, o.order as f64))
            })
            .collect();
        let c = *color;
        let drawn = match k {
            0 => chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, c.filled())))?,
            1 => chart.draw_series(pts.iter().map(|&p| Cross::new(p, 4, c.stroke_width(1))))?,
            2 => chart.draw_series(pts.iter().map(|&p| TriangleMarker::new(p, 4, c.filled())))?,
            _ => chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?,
        };
        drawn
            .label(*name)
            .legend(move |(x, y)| Circle::new((x + 8, y), 4, c.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()?;
    Ok(())
}
