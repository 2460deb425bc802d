//! `compare.png` / `compare.svg`: the RRCF design and the classical baselines overlaid.
//!
//! * a single comparison: (a) the endpoint error `‖p − p_d‖` against time, one curve per
//!   arm controller; (b) the force error `max_i |F_i − r2|` over the fingers against time,
//!   one curve per hand controller; both on logarithmic axes spanning
//!   [`DECADES`] decades below the largest value (smaller values, and the exact zeros of
//!   the first sample, are drawn on the floor);
//! * a comparison over a sweep: the empirical distribution of each controller's figure
//!   over the completed samples, (a) the endpoint error max per arm controller, (b) the
//!   settled force error max per hand controller, on a logarithmic error axis.
//!
//! The legend sits in a column right of each plot, so it never covers a curve. Time series
//! are decimated per pixel column (first, smallest, largest, last sample), so the files do
//! not grow with the number of samples.

use crate::plot::{
    caption_strip, decimate, ensure_font, font, render, superscript, title_strip, Draw, DrawResult,
    Figure, BLUE, GREEN, LEGEND_PX, MARGIN, PURPLE, RED, X_LABEL_H,
};
use anyhow::{anyhow, Result};
use plotters::coord::combinators::IntoLogRange;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// How many decades a logarithmic axis spans below its top.
pub const DECADES: i32 = 5;

const SIZE: (u32, u32) = (1500, 1000);
/// Width of the legend column right of each plot, px.
const LEGEND_W: u32 = 380;
/// Width of the left label area, px.
const LEFT_W: u32 = 110;
/// Pixel columns a time series is decimated to.
const COLUMNS: usize = 1000;
/// The colours of the curves of a panel, in order.
const COLOURS: [RGBColor; 4] = [BLUE, RED, GREEN, PURPLE];

/// One curve of a panel: its legend entry and its points `(x, y)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The legend entry.
    pub label: String,
    /// The abscissae (time in s, or the error for a distribution).
    pub x: Vec<f64>,
    /// The ordinates (the error, or the fraction of samples).
    pub y: Vec<f64>,
}

/// The overlay of a single comparison: `arm` are the endpoint errors (m) of the arm
/// controllers against time (s), `hand` the force errors (N) of the hand controllers.
///
/// # Errors
///
/// If a panel has more curves than colours, or drawing or encoding fails.
pub fn time_figure(title: &str, arm: &[Curve], hand: &[Curve]) -> Result<Figure> {
    ensure_font()?;
    let panel = |caption: &str, y_desc: &'static str, curves: &[Curve]| -> Result<Panel> {
        check_colours(curves)?;
        let t_end = curves
            .iter()
            .filter_map(|c| c.x.last().copied())
            .fold(0.0f64, f64::max);
        let series = curves
            .iter()
            .zip(COLOURS)
            .map(|(c, colour)| Series {
                label: c.label.clone(),
                colour,
                points: decimate(&c.x, &c.y, COLUMNS),
            })
            .collect::<Vec<_>>();
        let top = decade_above(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
        Ok(Panel {
            caption: caption.to_string(),
            x: Scale::Linear(0.0, if t_end > 0.0 { t_end } else { 1.0 }),
            x_desc: "t (s)",
            y: Scale::Log(top - DECADES, top),
            y_desc,
            series,
        })
    };
    let fig = TwoPanels {
        title: title.to_string(),
        top: panel(
            "(a) arm: endpoint error ‖p − p_d‖ (each controller, the arm alone)",
            "‖p − p_d‖ (m)",
            arm,
        )?,
        bottom: panel(
            "(b) hand: force error, largest over the fingers (the arm at rest)",
            "max |F_i − r2| (N)",
            hand,
        )?,
    };
    render(&fig)
}

/// The overlay of a comparison over a sweep: for each controller, the fraction of the
/// completed samples whose figure is at most `x` — `arm` the endpoint error max (m),
/// `hand` the settled force error max (N). Each curve's `x` holds its values (any order);
/// its `y` is ignored and computed here.
///
/// # Errors
///
/// If a panel has more curves than colours, or drawing or encoding fails.
pub fn distribution_figure(title: &str, arm: &[Curve], hand: &[Curve]) -> Result<Figure> {
    ensure_font()?;
    let panel = |caption: &str, x_desc: &'static str, curves: &[Curve]| -> Result<Panel> {
        check_colours(curves)?;
        let series: Vec<Series> = curves
            .iter()
            .zip(COLOURS)
            .map(|(c, colour)| Series {
                label: c.label.clone(),
                colour,
                points: ecdf(&c.x),
            })
            .collect();
        let top = decade_above(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
        let low = decade_below(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
        let low = low.clamp(top - 2 * DECADES, top - 1);
        Ok(Panel {
            caption: caption.to_string(),
            x: Scale::Log(low, top),
            x_desc,
            y: Scale::Linear(0.0, 1.0),
            y_desc: "fraction of completed samples",
            series,
        })
    };
    let fig = TwoPanels {
        title: title.to_string(),
        top: panel(
            "(a) arm: largest endpoint error of each sample's run",
            "max ‖p − p_d‖ (m)",
            arm,
        )?,
        bottom: panel(
            "(b) hand: largest settled force error of each sample's run",
            "max |F_i − r2|, t ≥ settle time (N)",
            hand,
        )?,
    };
    render(&fig)
}

fn check_colours(curves: &[Curve]) -> Result<()> {
    if curves.len() > COLOURS.len() {
        return Err(anyhow!(
            "{} curves in one panel; at most {} can be told apart",
            curves.len(),
            COLOURS.len()
        ));
    }
    Ok(())
}

/// The empirical distribution function of the finite values: the steps `(v_(k), k/n)`.
fn ecdf(values: &[f64]) -> Vec<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    let mut out = Vec::with_capacity(2 * v.len());
    for (k, &x) in v.iter().enumerate() {
        out.push((x, k as f64 / n));
        out.push((x, (k + 1) as f64 / n));
    }
    out
}

/// The exponent of the smallest power of ten at or above every positive finite value
/// (0 if there is none).
fn decade_above(values: impl Iterator<Item = f64>) -> i32 {
    let max = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(0.0f64, f64::max);
    if max > 0.0 {
        (max.log10() - 1e-9).ceil() as i32
    } else {
        0
    }
}

/// The exponent of the largest power of ten at or below every positive finite value
/// (−[`DECADES`] if there is none).
fn decade_below(values: impl Iterator<Item = f64>) -> i32 {
    let min = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    if min.is_finite() {
        (min.log10() + 1e-9).floor() as i32
    } else {
        -DECADES
    }
}

/// An axis: linear on `[lo, hi]`, or logarithmic on `[10^lo, 10^hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Scale {
    Linear(f64, f64),
    Log(i32, i32),
}

impl Scale {
    fn bounds(self) -> (f64, f64) {
        match self {
            Scale::Linear(lo, hi) => (lo, hi),
            Scale::Log(lo, hi) => (10f64.powi(lo), 10f64.powi(hi)),
        }
    }
    /// The range given to plotters: a logarithmic one widened by a hair, so that its end
    /// decades are labelled whatever the rounding of `log10`.
    fn chart_bounds(self) -> (f64, f64) {
        let (lo, hi) = self.bounds();
        match self {
            Scale::Linear(..) => (lo, hi),
            Scale::Log(..) => (lo * (1.0 - 1e-9), hi * (1.0 + 1e-9)),
        }
    }
    /// `v` inside the axis (a logarithmic axis draws smaller values on its floor).
    fn clamp(self, v: f64) -> f64 {
        let (lo, hi) = self.bounds();
        v.clamp(lo, hi)
    }
    fn labels(self) -> usize {
        match self {
            Scale::Linear(..) => 13,
            Scale::Log(lo, hi) => (hi - lo + 1) as usize,
        }
    }
    fn label(self, v: f64) -> String {
        match self {
            Scale::Log(..) => format!("10{}", superscript(v.log10().round() as i32)),
            Scale::Linear(lo, hi) => {
                let d = if hi - lo <= 2.0 { 1 } else { 0 };
                format!("{v:.d$}")
            }
        }
    }
}

struct Series {
    label: String,
    colour: RGBColor,
    points: Vec<(f64, f64)>,
}

struct Panel {
    caption: String,
    x: Scale,
    x_desc: &'static str,
    y: Scale,
    y_desc: &'static str,
    series: Vec<Series>,
}

impl Panel {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, _) = area.dim_in_pixel();
        let body = caption_strip(area, &self.caption, (w - LEGEND_W) as i32 / 2)?;
        let (plot, legend) = body.split_horizontally(w - LEGEND_W);
        match (self.x, self.y) {
            (Scale::Linear(x0, x1), Scale::Log(..)) => {
                let (y0, y1) = self.y.chart_bounds();
                let chart = self
                    .builder(&plot)
                    .build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
                self.draw_chart(chart)?;
            }
            (Scale::Log(..), Scale::Linear(y0, y1)) => {
                let (x0, x1) = self.x.chart_bounds();
                let chart = self
                    .builder(&plot)
                    .build_cartesian_2d((x0..x1).log_scale(), y0..y1)?;
                self.draw_chart(chart)?;
            }
            (Scale::Linear(x0, x1), Scale::Linear(y0, y1)) => {
                let chart = self.builder(&plot).build_cartesian_2d(x0..x1, y0..y1)?;
                self.draw_chart(chart)?;
            }
            (Scale::Log(..), Scale::Log(..)) => {
                let ((x0, x1), (y0, y1)) = (self.x.chart_bounds(), self.y.chart_bounds());
                let chart = self
                    .builder(&plot)
                    .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
                self.draw_chart(chart)?;
            }
        }
        self.draw_legend(&legend)
    }

    fn builder<'a, 'b, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
    ) -> ChartBuilder<'a, 'b, DB> {
        let mut b = ChartBuilder::on(area);
        b.margin(MARGIN)
            .margin_right(MARGIN + 24)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(LEFT_W);
        b
    }

    fn draw_chart<'a, DB, X, Y>(
        &self,
        mut chart: ChartContext<'a, DB, Cartesian2d<X, Y>>,
    ) -> DrawResult<DB>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let x_fmt = |v: &f64| self.x.label(*v);
        let y_fmt = |v: &f64| self.y.label(*v);
        crate::plot::styled_mesh(&mut chart)
            .x_labels(self.x.labels())
            .y_labels(self.y.labels())
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_desc(self.x_desc)
            .y_desc(self.y_desc)
            .axis_style(BLACK)
            .draw()?;
        // In reverse, so that the first curve (the paper's design) is drawn on top.
        for s in self.series.iter().rev() {
            // One pixel wide: plotters draws a wider line as a polygon whose inner corners
            // are not capped, and the sharp dips of an error on a logarithmic axis would
            // throw spikes past the axes in the bitmap.
            let points = s
                .points
                .iter()
                .map(|&(px, py)| (self.x.clamp(px), self.y.clamp(py)));
            chart.draw_series(LineSeries::new(points, s.colour.stroke_width(1)))?;
        }
        Ok(())
    }

    fn draw_legend<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let style = TextStyle::from(font(LEGEND_PX)).pos(Pos::new(HPos::Left, VPos::Center));
        let line_h = (1.6 * LEGEND_PX) as i32;
        let y0 = MARGIN as i32 + line_h;
        for (k, s) in self.series.iter().enumerate() {
            let y = y0 + k as i32 * line_h;
            area.draw(&PathElement::new(
                vec![(8, y), (44, y)],
                s.colour.stroke_width(3),
            ))?;
            area.draw_text(&s.label, &style, (54, y))?;
        }
        Ok(())
    }
}

struct TwoPanels {
    title: String,
    top: Panel,
    bottom: Panel,
}

impl Draw for TwoPanels {
    fn size(&self) -> (u32, u32) {
        SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let body = title_strip(root, &self.title)?;
        let (_, h) = body.dim_in_pixel();
        let (a, b) = body.split_vertically(h / 2);
        self.top.draw(&a)?;
        self.bottom.draw(&b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decades_bracket_the_values() {
        assert_eq!(decade_above([3.5e-3, 0.0, 1e-5].into_iter()), -2);
        assert_eq!(decade_above([1e-3].into_iter()), -3);
        assert_eq!(decade_above([f64::NAN].into_iter()), 0);
        assert_eq!(decade_below([3.5e-3, 2e-7].into_iter()), -7);
        assert_eq!(Scale::Log(-7, -2).label(1e-4), "10⁻⁴");
    }

    #[test]
    fn the_distribution_steps_through_every_value() {
        let e = ecdf(&[3.0, 1.0, f64::NAN, 2.0]);
        assert_eq!(
            e,
            vec![
                (1.0, 0.0),
                (1.0, 1.0 / 3.0),
                (2.0, 1.0 / 3.0),
                (2.0, 2.0 / 3.0),
                (3.0, 2.0 / 3.0),
                (3.0, 1.0)
            ]
        );
    }

    #[test]
    fn figures_render_with_and_without_data() {
        let curve = |label: &str, x: Vec<f64>, y: Vec<f64>| Curve {
            label: label.into(),
            x,
            y,
        };
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        let e: Vec<f64> = t.iter().map(|t| 1e-3 * t * t).collect();
        let f = time_figure(
            "test",
            &[curve("a", t.clone(), e.clone())],
            &[curve("b", t.clone(), vec![0.0; t.len()])],
        )
        .unwrap();
        assert!(f.png.starts_with(b"\x89PNG") && f.svg.contains("<svg"));
        let d = distribution_figure("test", &[curve("a", e, vec![])], &[]).unwrap();
        assert!(d.png.starts_with(b"\x89PNG"));
        let five: Vec<Curve> = (0..5).map(|_| curve("c", vec![], vec![])).collect();
        assert!(time_figure("test", &five, &[]).is_err());
    }
}
