//! `identify.png` / `identify.svg`: per finger, the force against the pressure with every
//! measurement and the fitted lines of eq. (5), and the residuals against the pressure.
//!
//! Drawn with the embedded font and the same rendering (PNG and SVG from one drawing) as
//! the run's figures ([`crate::plot`]). Every measurement is drawn; measurements that fall
//! on the same pixel are drawn once (a dot is 5 px wide, and SVG coordinates are whole
//! pixels), which keeps the SVG small without changing the picture.

use crate::plot::{
    caption_strip, ensure_font, font, padded, render, styled_mesh, title_strip, Draw, DrawResult,
    Figure, Ticks, BLUE, CAPTION_H, DESC_PX, LEGEND_PX, MARGIN, RED, TICK_PX, TITLE_H, X_LABEL_H,
};
use anyhow::{anyhow, Result};
use armhand::analysis::identify::{Direction, FingerFit, Identification, Reading};
use armhand::model::finger::Branch;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeSet;

/// Width of the figure, px.
const WIDTH: u32 = 1500;
/// Width of the force panel; the residual panel has the rest, px.
const FORCE_W: u32 = 880;
/// Height of a finger's row when there are few fingers; at least [`MIN_ROW_H`], px.
const BODY_H: u32 = 950;
/// Smallest height of a finger's row, px.
const MIN_ROW_H: u32 = 320;
/// Right padding of a panel, px.
const RIGHT_PAD: u32 = 30;
/// Tick labels per axis, at most.
const LABELS: usize = 8;
/// Radius of a measurement's dot, px.
const DOT: u32 = 2;
/// The fitted line's colour.
const FIT: RGBColor = RGBColor(30, 30, 30);
/// The most fingers drawn.
pub const MAX_FINGERS: usize = armhand::scenario::MAX_FINGERS;

/// The figure of an identification: one row per finger, `names[i]` naming finger `i`.
///
/// # Errors
///
/// More than [`MAX_FINGERS`] fingers, or drawing or encoding fails.
pub fn identify_figure(
    id: &Identification,
    readings: &[Reading],
    names: &[String],
    title: &str,
) -> Result<Figure> {
    ensure_font()?;
    if id.fingers.len() > MAX_FINGERS {
        return Err(anyhow!(
            "{} fingers are too many to plot (at most {MAX_FINGERS})",
            id.fingers.len()
        ));
    }
    let count = id.fingers.len().max(1) as u32;
    let row_h = MIN_ROW_H.max(BODY_H / count);
    let mut rows = Vec::with_capacity(id.fingers.len());
    for (i, f) in id.fingers.iter().enumerate() {
        let name = names
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("finger {}", f.label));
        let mine: Vec<&Reading> = readings.iter().filter(|r| r.finger == f.label).collect();
        rows.push(Row::new(f, &mine, &name, i, row_h));
    }
    render(&IdentifyFigure {
        title: title.to_string(),
        size: (WIDTH, TITLE_H + count * row_h),
        row_h,
        rows,
    })
}

struct IdentifyFigure {
    title: String,
    size: (u32, u32),
    row_h: u32,
    rows: Vec<Row>,
}

impl Draw for IdentifyFigure {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let mut rest = title_strip(root, &self.title)?;
        for row in &self.rows {
            let (area, below) = rest.split_vertically(self.row_h);
            let (left, right) = area.split_horizontally(FORCE_W);
            row.force.draw(&left)?;
            row.residual.draw(&right)?;
            rest = below;
        }
        Ok(())
    }
}

/// A set of dots with a legend entry.
struct Dots {
    label: Option<String>,
    color: RGBColor,
    points: Vec<(f64, f64)>,
}

/// A polyline with a legend entry.
struct Line {
    label: Option<String>,
    color: RGBColor,
    width: u32,
    points: Vec<(f64, f64)>,
}

/// One axis: its range, description and tick labels.
struct Axis {
    range: (f64, f64),
    desc: &'static str,
    ticks: Ticks,
}

impl Axis {
    fn new(range: (f64, f64), desc: &'static str) -> Axis {
        Axis {
            range,
            desc,
            ticks: Ticks::linear(range, LABELS),
        }
    }
    /// The width of a vertical axis's label area, px.
    fn label_area_width(&self) -> u32 {
        let f = font(TICK_PX);
        let widest = self
            .ticks
            .labels
            .iter()
            .map(|l| f.box_size(l).map_or(0, |(w, _)| w))
            .max()
            .unwrap_or(0);
        10 + widest + 14 + DESC_PX as u32 + 6
    }
}

struct Panel {
    caption: String,
    x: Axis,
    y: Axis,
    dots: Vec<Dots>,
    lines: Vec<Line>,
    /// The legend, upper left (`Some(true)`) or upper right (`Some(false)`), or none.
    legend: Option<bool>,
}

impl Panel {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, _) = area.dim_in_pixel();
        let body = caption_strip(area, &self.caption, w as i32 / 2)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN + RIGHT_PAD)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(self.y.label_area_width())
            .build_cartesian_2d(
                self.x.ticks.coord(self.x.range),
                self.y.ticks.coord(self.y.range),
            )?;
        let x_fmt = |v: &f64| self.x.ticks.label(*v);
        let y_fmt = |v: &f64| self.y.ticks.label(*v);
        styled_mesh(&mut chart)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_desc(self.x.desc)
            .y_desc(self.y.desc)
            .axis_style(BLACK)
            .draw()?;
        for d in &self.dots {
            let color = d.color;
            let series = chart.draw_series(
                d.points
                    .iter()
                    .map(move |&p| Circle::new(p, DOT, color.mix(0.55).filled())),
            )?;
            if let Some(label) = &d.label {
                series
                    .label(label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 14, y), 4, color.filled()));
            }
        }
        for l in &self.lines {
            let style = l.color.stroke_width(l.width);
            let series = chart.draw_series(LineSeries::new(l.points.iter().copied(), style))?;
            if let Some(label) = &l.label {
                series
                    .label(label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 28, y)], style));
            }
        }
        if let Some(left) = self.legend {
            let pos = if left {
                SeriesLabelPosition::UpperLeft
            } else {
                SeriesLabelPosition::UpperRight
            };
            chart
                .configure_series_labels()
                .position(pos)
                .margin(12)
                .legend_area_size(36)
                .label_font(font(LEGEND_PX))
                .background_style(WHITE.mix(0.9))
                .border_style(RGBColor(120, 120, 120))
                .draw()?;
        }
        Ok(())
    }
}

struct Row {
    force: Panel,
    residual: Panel,
}

/// The smallest and largest of `values`, `(0, 1)` for none.
fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo <= hi {
        (lo, hi)
    } else {
        (0.0, 1.0)
    }
}

/// Points that fall on the same pixel of a `px`-sized plot of `x` × `y` kept once (the
/// first), in their order.
fn distinct_pixels(
    points: impl Iterator<Item = (f64, f64)>,
    x: (f64, f64),
    y: (f64, f64),
    px: (u32, u32),
) -> Vec<(f64, f64)> {
    let cell =
        |v: f64, (lo, hi): (f64, f64), n: u32| (f64::from(n) * (v - lo) / (hi - lo)).floor() as i64;
    let mut seen = BTreeSet::new();
    points
        .filter(|&(a, b)| seen.insert((cell(a, x, px.0), cell(b, y, px.1))))
        .collect()
}

/// `range` with `frac` of its span added on top.
fn headroom((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    (lo, hi + frac * (hi - lo))
}

fn letter(k: usize) -> String {
    match u8::try_from(k) {
        Ok(k) if k < 26 => char::from(b'a' + k).to_string(),
        _ => (k + 1).to_string(),
    }
}

impl Row {
    fn new(f: &FingerFit, readings: &[&Reading], name: &str, index: usize, row_h: u32) -> Row {
        let gain = |v: f64| {
            f.on(if v > 0.0 {
                Branch::Positive
            } else {
                Branch::Negative
            })
            .gain
        };
        let fitted = |v: f64| if v == 0.0 { 0.0 } else { gain(v) * v };
        let pr = span(readings.iter().map(|r| r.pressure).chain([0.0]));
        let x_range = padded(pr, 0.03);
        let fr = span(
            readings
                .iter()
                .map(|r| r.force)
                .chain([0.0, fitted(pr.0), fitted(pr.1)]),
        );
        // Headroom above the data for the legend.
        let y_range = headroom(padded(fr, 0.05), 0.25);
        let residuals: Vec<f64> = readings
            .iter()
            .map(|r| r.force - fitted(r.pressure))
            .collect();
        let rr = span(residuals.iter().copied().chain([0.0]));
        let half = rr.0.abs().max(rr.1.abs());
        let r_range = headroom(padded((-half, half), 0.08), 0.4);

        let plot_px = |panel_w: u32, y: &Axis| {
            (
                panel_w
                    .saturating_sub(2 * MARGIN + RIGHT_PAD + y.label_area_width())
                    .max(1),
                row_h
                    .saturating_sub(CAPTION_H + 2 * MARGIN + X_LABEL_H)
                    .max(1),
            )
        };
        let fy = Axis::new(y_range, "force (N)");
        let ry = Axis::new(r_range, "residual (N)");
        let fpx = plot_px(FORCE_W, &fy);
        let rpx = plot_px(WIDTH - FORCE_W, &ry);
        let mut force_dots = Vec::new();
        let mut residual_dots = Vec::new();
        for (dir, color) in [(Direction::Rising, BLUE), (Direction::Falling, RED)] {
            let mine: Vec<usize> = (0..readings.len())
                .filter(|&k| readings[k].direction == dir)
                .collect();
            if mine.is_empty() {
                continue;
            }
            let label = format!("{} readings ({})", dir.name(), mine.len());
            force_dots.push(Dots {
                label: Some(label),
                color,
                points: distinct_pixels(
                    mine.iter()
                        .map(|&k| (readings[k].pressure, readings[k].force)),
                    x_range,
                    y_range,
                    fpx,
                ),
            });
            residual_dots.push(Dots {
                label: None,
                color,
                points: distinct_pixels(
                    mine.iter().map(|&k| (readings[k].pressure, residuals[k])),
                    x_range,
                    r_range,
                    rpx,
                ),
            });
        }
        let (lo, hi) = (pr.0.min(0.0), pr.1.max(0.0));
        let minus = |v: f64| format!("{v:.5e}").replace('-', "−");
        let fit_line = Line {
            label: Some(format!(
                "fit: a₁ = {}, a₂ = {} N/kPa",
                minus(f.positive.gain),
                minus(f.negative.gain)
            )),
            color: FIT,
            width: 2,
            points: vec![(lo, fitted(lo)), (0.0, 0.0), (hi, fitted(hi))],
        };
        // A legend entry without a mark: the residuals' size.
        let rms = Line {
            label: Some(format!(
                "RMS {} N (p > 0), {} N (p < 0)",
                format!("{:.3e}", f.positive.residual_rms).replace('-', "−"),
                format!("{:.3e}", f.negative.residual_rms).replace('-', "−")
            )),
            color: WHITE,
            width: 0,
            points: Vec::new(),
        };
        // The force grows away from zero on both sides: the legend goes above the lower side.
        let legend_left = fitted(lo) <= fitted(hi);
        let zero = Line {
            label: None,
            color: RGBColor(110, 110, 110),
            width: 1,
            points: vec![x_range.0, x_range.1]
                .into_iter()
                .map(|x| (x, 0.0))
                .collect(),
        };
        Row {
            force: Panel {
                caption: format!("({}) {name}: force against pressure", letter(2 * index)),
                x: Axis::new(x_range, "pressure (kPa)"),
                y: fy,
                dots: force_dots,
                lines: vec![fit_line],
                legend: Some(legend_left),
            },
            residual: Panel {
                caption: format!("({}) {name}: residuals y − a p", letter(2 * index + 1)),
                x: Axis::new(x_range, "pressure (kPa)"),
                y: ry,
                dots: residual_dots,
                lines: vec![zero, rms],
                legend: Some(false),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use armhand::analysis::identify::{identify, synthesize, Settings, SynthSpec};
    use armhand::model::finger::FingerGains;

    fn data(hysteresis: Option<f64>) -> (Identification, Vec<Reading>) {
        let truth = [
            FingerGains {
                positive: 0.077,
                negative: -0.014,
            },
            FingerGains {
                positive: 0.09,
                negative: -0.024,
            },
        ];
        let spec = SynthSpec {
            sweeps: 5,
            hysteresis,
            ..SynthSpec::default()
        };
        let r = synthesize(&truth, &spec).unwrap();
        (identify(&r, &Settings::default()).unwrap(), r)
    }

    #[test]
    fn the_figure_has_every_part() {
        let (id, r) = data(Some(0.02));
        let names = vec!["thumb".to_string()];
        let fig = identify_figure(&id, &r, &names, "Identification").unwrap();
        assert!(fig.png.starts_with(&[0x89, b'P', b'N', b'G']));
        for label in [
            "(a) thumb: force against pressure",
            "(b) thumb: residuals",
            "(c) finger 2: force against pressure",
            "pressure (kPa)",
            "force (N)",
            "residual (N)",
            "rising readings (285)",
            "falling readings (285)",
            "fit: a₁ = ",
        ] {
            assert!(fig.svg.contains(label), "the SVG lacks {label:?}");
        }
        // The same data give the same bytes.
        assert_eq!(
            fig,
            identify_figure(&id, &r, &names, "Identification").unwrap()
        );
        let (id, r) = data(None);
        let fig = identify_figure(&id, &r, &names, "x").unwrap();
        assert!(!fig.svg.contains("falling readings"));
    }

    #[test]
    fn coincident_points_are_drawn_once() {
        let pts = [
            (0.0, 0.0),
            (0.009, 0.009),
            (0.5, 0.5),
            (0.0, 0.0),
            (0.011, 0.0),
        ];
        let kept = distinct_pixels(pts.into_iter(), (0.0, 1.0), (0.0, 1.0), (100, 100));
        assert_eq!(kept, vec![(0.0, 0.0), (0.5, 0.5), (0.011, 0.0)]);
    }
}
