//! Colour map of an atlas surface with its contour lines, like Figs. 15–16: `D` to the right, `L`
//! upwards, one pixel block per grid pair, colour from 0 (dark blue, including the unreachable
//! pairs) to 1 (yellow), contour lines in black. No text is drawn (no font is needed); the axes
//! and levels are in `atlas.json`.

use super::contour::Grid;
use super::{Atlas, AtlasError};
use plotters::prelude::*;
use std::path::Path;

/// Which surface to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    Min,
    Max,
}

/// A perceptually ordered colour ramp (anchor colours of viridis).
fn colour(v: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 6] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (190.0, 220.0, 50.0),
        (253.0, 231.0, 37.0),
    ];
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let t = v * (ANCHORS.len() - 1) as f64;
    let k = (t.floor() as usize).min(ANCHORS.len() - 2);
    let u = t - k as f64;
    let (a, b) = (ANCHORS[k], ANCHORS[k + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * u).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draw `surface` of `atlas` with contour lines at `levels` into a PNG at `path`.
pub fn colour_map(
    atlas: &Atlas,
    surface: Surface,
    levels: &[f64],
    path: &Path,
) -> Result<(), AtlasError> {
    let err = |e: String| AtlasError::Plot {
        path: path.to_path_buf(),
        reason: e,
    };
    let (nr, nc) = (atlas.rows(), atlas.cols());
    if nr < 2 || nc < 2 {
        return Err(err("the grid needs at least 2 × 2 pairs".into()));
    }
    let z = match surface {
        Surface::Min => &atlas.s_min,
        Surface::Max => &atlas.s_max,
    };
    // Cell size in pixels: about 1000 px across.
    let cell = (1000 / nc.max(nr)).max(1) as i32;
    let margin = 20i32;
    let (w, h) = (nc as i32 * cell + 2 * margin, nr as i32 * cell + 2 * margin);
    let root = BitMapBackend::new(path, (w as u32, h as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    for i in 0..nr {
        for j in 0..nc {
            let c = colour(z[i * nc + j]);
            let x0 = margin + j as i32 * cell;
            let y0 = margin + (nr - 1 - i) as i32 * cell;
            if cell == 1 {
                root.draw_pixel((x0, y0), &c)
                    .map_err(|e| err(e.to_string()))?;
            } else {
                root.draw(&Rectangle::new(
                    [(x0, y0), (x0 + cell, y0 + cell)],
                    c.filled(),
                ))
                .map_err(|e| err(e.to_string()))?;
            }
        }
    }
    // Grid coordinates → pixel centres.
    let (d0, d1) = (atlas.offset[0], atlas.offset[nc - 1]);
    let (l0, l1) = (atlas.link[0], atlas.link[nr - 1]);
    let to_px = |(d, l): (f64, f64)| {
        let fx = (d - d0) / (d1 - d0) * (nc - 1) as f64;
        let fy = (l - l0) / (l1 - l0) * (nr - 1) as f64;
        (
            margin + (fx * cell as f64 + 0.5 * cell as f64).round() as i32,
            margin + (((nr - 1) as f64 - fy) * cell as f64 + 0.5 * cell as f64).round() as i32,
        )
    };
    let grid = Grid {
        xs: &atlas.offset,
        ys: &atlas.link,
        z,
    };
    for &lv in levels {
        for (a, b) in grid.segments(lv) {
            root.draw(&PathElement::new(vec![to_px(a), to_px(b)], BLACK))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
