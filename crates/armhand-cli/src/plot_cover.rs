//! The cover of `check --certify-box` (`cover.png`, `cover.svg`, written by `check --plot
//! DIR`): three slices of the δ box at `δ3` = a quarter, a half and three quarters of its
//! range, each showing the cells' cross-sections in `(δ1, δ2)` — certified cells shaded by
//! their margin (darker: farther from failing), failed cells red, cells not done grey — with
//! the physical boundary (`M̃ ≻ 0`, solid) and the resolved one (`λ_min(M̃) = λ_res`, dashed).

use crate::plot::{font, render, styled_mesh, title_strip, Draw, DrawResult, Figure, MARGIN, RED};
use anyhow::Result;
use armhand::analysis::check::cover::{cross_section, least_delta1, CellStatus, Cover};
use armhand::scenario::Scenario;
use plotters::coord::Shift;
use plotters::prelude::*;

const SIZE: (u32, u32) = (1800, 720);

/// A cell's cross-section and its fill.
type Patch = (Vec<(f64, f64)>, RGBColor);

struct Slice {
    d3: f64,
    patches: Vec<Patch>,
    /// The physical and the resolved boundary, `(δ1, δ2)` points.
    physical: Vec<(f64, f64)>,
    resolved: Vec<(f64, f64)>,
}

struct CoverFigure {
    title: String,
    b: [(f64, f64); 3],
    slices: Vec<Slice>,
}

/// The colour of a cell: by margin when certified (light at 0, dark at 0.5 and beyond).
fn fill(status: CellStatus, margin: Option<f64>) -> RGBColor {
    match status {
        CellStatus::Certified => {
            let m = margin.unwrap_or(0.0).clamp(0.0, 0.5) / 0.5;
            let mix = |lo: f64, hi: f64| (lo + (hi - lo) * m).round() as u8;
            RGBColor(mix(199.0, 0.0), mix(233.0, 109.0), mix(192.0, 44.0))
        }
        CellStatus::NotDone => RGBColor(200, 200, 200),
        _ => RED,
    }
}

/// The figure of `cover` over the box `b` of the scenario's δ.
pub fn cover_figure(cover: &Cover, b: [(f64, f64); 3], sc: &Scenario) -> Result<Figure> {
    let mut slices = Vec::new();
    for q in [0.25, 0.5, 0.75] {
        let d3 = b[2].0 + q * (b[2].1 - b[2].0);
        let patches = cover
            .cells
            .iter()
            .filter_map(|c| {
                let p = cross_section(&c.vertices, d3);
                (!p.is_empty()).then(|| {
                    (
                        p.iter().map(|x| (x[0], x[1])).collect(),
                        fill(c.status, c.margin),
                    )
                })
            })
            .collect();
        let curve = |lambda: f64| -> Vec<(f64, f64)> {
            (0..=200)
                .filter_map(|k| {
                    let d2 = b[1].0 + (b[1].1 - b[1].0) * k as f64 / 200.0;
                    least_delta1(sc, lambda, d2, d3)
                        .filter(|d1| (b[0].0..=b[0].1).contains(d1))
                        .map(|d1| (d1, d2))
                })
                .collect()
        };
        slices.push(Slice {
            d3,
            patches,
            physical: curve(0.0),
            resolved: curve(cover.resolved_inertia),
        });
    }
    let fig = CoverFigure {
        title: format!(
            "The cover of the δ box's physical part — scenario “{}”: {:.1} % certified, {:.1} % too close to singular",
            sc.spec().name,
            100.0 * cover.certified_share,
            100.0 * cover.singular_share
        ),
        b,
        slices,
    };
    crate::plot::ensure_font()?;
    render(&fig)
}

impl Draw for CoverFigure {
    fn size(&self) -> (u32, u32) {
        SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let area = title_strip(root, &self.title)?;
        let panels = area.split_evenly((1, self.slices.len().max(1)));
        for (panel, s) in panels.iter().zip(&self.slices) {
            let mut chart = ChartBuilder::on(panel)
                .margin(MARGIN)
                .caption(format!("δ3 = {:+.3}", s.d3), font(24.0))
                .x_label_area_size(58)
                .y_label_area_size(80)
                .build_cartesian_2d(self.b[0].0..self.b[0].1, self.b[1].0..self.b[1].1)?;
            styled_mesh(&mut chart).x_desc("δ1").y_desc("δ2").draw()?;
            for (poly, colour) in &s.patches {
                chart.draw_series(std::iter::once(Polygon::new(poly.clone(), colour.filled())))?;
                let mut ring = poly.clone();
                ring.push(poly[0]);
                chart.draw_series(std::iter::once(PathElement::new(
                    ring,
                    WHITE.stroke_width(1),
                )))?;
            }
            chart.draw_series(LineSeries::new(
                s.physical.iter().copied(),
                BLACK.stroke_width(2),
            ))?;
            chart.draw_series(DashedLineSeries::new(
                s.resolved.iter().copied(),
                8,
                6,
                BLACK.stroke_width(1),
            ))?;
        }
        Ok(())
    }
}
