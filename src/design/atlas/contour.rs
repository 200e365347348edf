//! Contour lines of a surface sampled on the `(L, D)` grid (marching squares).
//!
//! The fits of 2.1.2 use the *points* of each contour line, as MATLAB's `contourc` returns
//! them: one point per grid edge the level crosses, linearly interpolated along that edge. That is
//! what [`crossings`] returns (deterministic order: horizontal edges row by row, then vertical
//! edges). [`segments`] joins them cell by cell for drawing. A general-purpose crate (`contour`,
//! d3-style) closes every ring along the grid border, which would add points that are not on the
//! level set, so the few lines here are used instead.

/// A contour point `(D, L)`.
pub type Point = (f64, f64);

/// The grid a surface lives on: `z[i · cols + j]` at `(x = xs[j], y = ys[i])`.
#[derive(Debug, Clone, Copy)]
pub struct Grid<'a> {
    pub xs: &'a [f64],
    pub ys: &'a [f64],
    pub z: &'a [f64],
}

#[inline]
fn crosses(a: f64, b: f64, level: f64) -> bool {
    a.is_finite() && b.is_finite() && ((a < level) != (b < level))
}

#[inline]
fn lerp(a: f64, b: f64, za: f64, zb: f64, level: f64) -> f64 {
    a + (b - a) * (level - za) / (zb - za)
}

impl Grid<'_> {
    fn z(&self, i: usize, j: usize) -> f64 {
        self.z[i * self.xs.len() + j]
    }

    /// Every point where `level` crosses a grid edge.
    pub fn crossings(&self, level: f64) -> Vec<Point> {
        let (nr, nc) = (self.ys.len(), self.xs.len());
        let mut out = Vec::new();
        for i in 0..nr {
            for j in 0..nc.saturating_sub(1) {
                let (a, b) = (self.z(i, j), self.z(i, j + 1));
                if crosses(a, b, level) {
                    out.push((lerp(self.xs[j], self.xs[j + 1], a, b, level), self.ys[i]));
                }
            }
        }
        for i in 0..nr.saturating_sub(1) {
            for j in 0..nc {
                let (a, b) = (self.z(i, j), self.z(i + 1, j));
                if crosses(a, b, level) {
                    out.push((self.xs[j], lerp(self.ys[i], self.ys[i + 1], a, b, level)));
                }
            }
        }
        out
    }

    /// Line segments of the contour, one or two per grid cell (saddles resolved by the cell mean).
    pub fn segments(&self, level: f64) -> Vec<(Point, Point)> {
        let (nr, nc) = (self.ys.len(), self.xs.len());
        let mut out = Vec::new();
        for i in 0..nr.saturating_sub(1) {
            for j in 0..nc.saturating_sub(1) {
                let z00 = self.z(i, j);
                let z01 = self.z(i, j + 1);
                let z10 = self.z(i + 1, j);
                let z11 = self.z(i + 1, j + 1);
                let (x0, x1, y0, y1) = (self.xs[j], self.xs[j + 1], self.ys[i], self.ys[i + 1]);
                // Edges in order around the cell: bottom, right, top, left.
                let mut pts: Vec<Point> = Vec::with_capacity(4);
                if crosses(z00, z01, level) {
                    pts.push((lerp(x0, x1, z00, z01, level), y0));
                }
                if crosses(z01, z11, level) {
                    pts.push((x1, lerp(y0, y1, z01, z11, level)));
                }
                if crosses(z11, z10, level) {
                    pts.push((lerp(x1, x0, z11, z10, level), y1));
                }
                if crosses(z10, z00, level) {
                    pts.push((x0, lerp(y1, y0, z10, z00, level)));
                }
                match pts.len() {
                    2 => out.push((pts[0], pts[1])),
                    4 => {
                        // Saddle: the corner z00 is joined to its neighbours' side or not,
                        // depending on whether the centre is on its side of the level.
                        let centre = 0.25 * (z00 + z01 + z10 + z11);
                        if (centre < level) == (z00 < level) {
                            out.push((pts[0], pts[1]));
                            out.push((pts[2], pts[3]));
                        } else {
                            out.push((pts[0], pts[3]));
                            out.push((pts[1], pts[2]));
                        }
                    }
                    _ => {}
                }
            }
        }
        out
    }
}
