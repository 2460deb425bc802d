//! `compare.png` / `compare.svg`: the RRCF design and the classical baselines overlaid.
//!
//! * a single comparison: (a) the endpoint error `‖p − p_d‖` against time, one curve per
//!   arm controller; (b) the force error `max_i |F_i − r2|` over the fingers against time,
//!   one curve per hand controller; both on logarithmic axes from a decade at or below the
//!   smallest positive value to one at or above the largest (at most [`MAX_DECADES`]
//!   decades: below that a value is rounding noise of the largest; exact zeros, and such
//!   noise, are drawn on the floor, and the caption says so);
//! * a comparison over a sweep: the empirical distribution of each controller's figure
//!   over the completed samples, (a) the endpoint error max per arm controller, (b) the
//!   settled force error max per hand controller, on a logarithmic error axis.
//!
//! Each controller (and each case of one) has one colour in every panel and figure
//! ([`colour_of`]): the paper's design is blue, and no colour means two things. The legend
//! sits in a column right of each plot, so it never covers a curve. Time series
//! are decimated per pixel column (first, smallest, largest, last sample), so the files do
//! not grow with the number of samples.

use crate::plot::{
    caption_strip, decimate, ensure_font, font, render, sci, title_strip, Draw, DrawResult, Figure,
    Ticks, BLUE, GREEN, LEGEND_PX, MARGIN, PURPLE, RED, X_LABEL_H,
};
use anyhow::Result;
use armhand::analysis::baseline::Controller;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// How many decades a logarithmic axis spans at most below its top: a value further below
/// is rounding noise of the largest (a double's relative precision is 2.2 × 10⁻¹⁶).
pub const MAX_DECADES: i32 = 18;

const SIZE: (u32, u32) = (1500, 1000);
/// Width of the legend column right of each plot, px.
const LEGEND_W: u32 = 380;
/// Width of the left label area, px.
const LEFT_W: u32 = 110;
/// Pixel columns a time series is decimated to.
const COLUMNS: usize = 1000;
/// The colour of a controller's curves, the same in every panel and figure: the paper's
/// design (arm and hand) blue, each baseline and each case its own.
pub fn colour_of(c: Controller) -> RGBColor {
    match c {
        Controller::RrcfArm | Controller::RrcfHand => BLUE,
        Controller::Pd => RED,
        Controller::Pid => GREEN,
        Controller::ComputedTorque => PURPLE,
        Controller::RrcfHandUndisturbed => RGBColor(23, 190, 207),
        Controller::Pi => RGBColor(255, 127, 14),
        Controller::PiUndisturbed => RGBColor(140, 86, 75),
    }
}

/// One curve of a panel: its legend entry and its points `(x, y)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The legend entry.
    pub label: String,
    /// The abscissae (time in s, or the error for a distribution).
    pub x: Vec<f64>,
    /// The ordinates (the error, or the fraction of samples).
    pub y: Vec<f64>,
    /// The curve's colour ([`colour_of`] its controller).
    pub colour: RGBColor,
}

/// The overlay of a single comparison: `arm` are the endpoint errors (m) of the arm
/// controllers against time (s), `hand` the force errors (N) of the hand controllers.
///
/// # Errors
///
/// If drawing or encoding fails.
pub fn time_figure(title: &str, arm: &[Curve], hand: &[Curve]) -> Result<Figure> {
    ensure_font()?;
    let panel = |caption: &str, y_desc: &'static str, curves: &[Curve]| -> Result<Panel> {
        let t_end = curves
            .iter()
            .filter_map(|c| c.x.last().copied())
            .fold(0.0f64, f64::max);
        let series = curves
            .iter()
            .map(|c| Series {
                label: c.label.clone(),
                colour: c.colour,
                points: decimate(&c.x, &c.y, COLUMNS),
            })
            .collect::<Vec<_>>();
        let ys = || series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
        let top = decade_above(ys());
        // The floor from every sample but the first: at t = 0 an error is 0 (or rounding
        // noise) by the initial condition, and would stretch the axis by many decades.
        let later = series
            .iter()
            .flat_map(|s| s.points.iter().filter(|p| p.0 > 0.0).map(|p| p.1));
        let low = decade_below(later).clamp(top - MAX_DECADES, top - 1);
        let floor = 10f64.powi(low);
        let mut caption = caption.to_string();
        if ys().any(|v| v.is_finite() && v < floor) {
            caption.push_str(&format!("; below {}: on the bottom edge", sci(floor, 0)));
        }
        Ok(Panel {
            caption,
            x: Scale::Linear(0.0, if t_end > 0.0 { t_end } else { 1.0 }),
            x_desc: "t (s)",
            y: Scale::Log(low, top),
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
            "max |Fᵢ − r₂| (N)",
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
/// If drawing or encoding fails.
pub fn distribution_figure(title: &str, arm: &[Curve], hand: &[Curve]) -> Result<Figure> {
    ensure_font()?;
    let panel = |caption: &str, x_desc: &'static str, curves: &[Curve]| -> Result<Panel> {
        let series: Vec<Series> = curves
            .iter()
            .map(|c| Series {
                label: c.label.clone(),
                colour: c.colour,
                points: ecdf(&c.x),
            })
            .collect();
        let top = decade_above(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
        let low = decade_below(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
        let low = low.clamp(top - MAX_DECADES, top - 1);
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
            "max |Fᵢ − r₂|, t ≥ settle time (N)",
            hand,
        )?,
    };
    render(&fig)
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
/// (−5 if there is none).
fn decade_below(values: impl Iterator<Item = f64>) -> i32 {
    let min = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    if min.is_finite() {
        (min.log10() + 1e-9).floor() as i32
    } else {
        -5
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
    /// The axis's ticks and labels: 13 at most on a linear axis, 10 on a logarithmic one.
    fn ticks(self) -> Ticks {
        match self {
            Scale::Linear(lo, hi) => Ticks::linear((lo, hi), 13),
            Scale::Log(..) => Ticks::log(self.bounds(), 10),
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
        let (xt, yt) = (self.x.ticks(), self.y.ticks());
        let (xb, yb) = (self.x.chart_bounds(), self.y.chart_bounds());
        match (self.x, self.y) {
            (Scale::Linear(..), Scale::Log(..)) => {
                let chart = self
                    .builder(&plot)
                    .build_cartesian_2d(xt.coord(xb), Ticks::log_coord(yb, &yt))?;
                self.draw_chart(chart, &xt, &yt)?;
            }
            (Scale::Log(..), Scale::Linear(..)) => {
                let chart = self
                    .builder(&plot)
                    .build_cartesian_2d(Ticks::log_coord(xb, &xt), yt.coord(yb))?;
                self.draw_chart(chart, &xt, &yt)?;
            }
            (Scale::Linear(..), Scale::Linear(..)) => {
                let chart = self
                    .builder(&plot)
                    .build_cartesian_2d(xt.coord(xb), yt.coord(yb))?;
                self.draw_chart(chart, &xt, &yt)?;
            }
            (Scale::Log(..), Scale::Log(..)) => {
                let chart = self
                    .builder(&plot)
                    .build_cartesian_2d(Ticks::log_coord(xb, &xt), Ticks::log_coord(yb, &yt))?;
                self.draw_chart(chart, &xt, &yt)?;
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
        xt: &Ticks,
        yt: &Ticks,
    ) -> DrawResult<DB>
    where
        DB: DrawingBackend + 'a,
        X: Ranged<ValueType = f64> + ValueFormatter<f64>,
        Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
    {
        let x_fmt = |v: &f64| xt.label(*v);
        let y_fmt = |v: &f64| yt.label(*v);
        crate::plot::styled_mesh(&mut chart)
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
        assert_eq!(Scale::Log(-7, -2).ticks().label(1e-4), "10⁻⁴");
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
            colour: BLUE,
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
    }
}
