//! `tune.png` / `tune.svg`: (a) the objective of every evaluation and the best so far;
//! (b) each design parameter against evaluation; (c) the 99 % endpoint error against the
//! peak torque over the feasible candidates, the non-dominated ones marked. Infeasible
//! evaluations are red crosses on the top edge of (a) and red in (b). A panel with nothing
//! to draw (no feasible candidate) says so, and why, instead of an empty frame.
//!
//! Every tick is labelled (`plot::Ticks`): evaluation numbers as whole numbers, logarithmic
//! axes with their decades (or 1, 2, 5 × 10ᵏ on a short range), one format per axis.

use crate::plot::{
    caption_strip, ensure_font, font, render, styled_mesh, title_strip, Draw, DrawResult, Figure,
    Ticks, BLUE, CAPTION_PX, GREEN, MARGIN, RED, X_LABEL_H,
};
use anyhow::Result;
use armhand::analysis::tune::{Evaluation, TuneProblem, TuneResult};
use armhand::scenario::uncertainty::ParamId;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const WIDTH: u32 = 1500;
const ROW_H: u32 = 420;

struct TuneFigure {
    title: String,
    names: Vec<String>,
    bounds: Vec<(f64, f64)>,
    evals: Vec<Evaluation>,
}

/// The figure of a tune.
pub fn figure(p: &TuneProblem, r: &TuneResult) -> Result<Figure> {
    ensure_font()?;
    let f = TuneFigure {
        title: format!(
            "armhand tune · {} · {} evaluations · {}",
            p.spec().solver.name(),
            r.evaluations.len(),
            r.status.name()
        ),
        names: p
            .names()
            .into_iter()
            .map(|n| ParamId::parse(&n).map_or(n, |id| id.name_with_unit()))
            .collect(),
        bounds: p
            .lower()
            .iter()
            .copied()
            .zip(p.upper().iter().copied())
            .collect(),
        evals: r.evaluations.clone(),
    };
    render(&f)
}

/// A logarithmic range around the positive values.
fn log_range_of(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| *x > 0.0 && x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    (lo / 1.25, hi * 1.25)
}

/// Indices of the non-dominated points (both coordinates minimised).
pub fn non_dominated(points: &[(f64, f64)]) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| {
            !points.iter().enumerate().any(|(j, q)| {
                j != i
                    && q.0 <= points[i].0
                    && q.1 <= points[i].1
                    && (q.0 < points[i].0 || q.1 < points[i].1)
            })
        })
        .collect()
}

/// The evaluation axis: `-0.5 … n − 0.5`, ticks at whole numbers.
fn evaluation_axis(n: usize, max: usize) -> ((f64, f64), Ticks) {
    let range = (-0.5, n.max(1) as f64 - 0.5);
    (range, Ticks::integers((0.0, n.max(1) as f64 - 1.0), max))
}

/// Why no feasible candidate is drawn: the constraints that failed, with how many of the
/// evaluations each failed in.
fn infeasible_note(evals: &[Evaluation]) -> String {
    let mut failed: Vec<(String, usize)> = Vec::new();
    let mut undefined = 0;
    for e in evals {
        if e.objective.is_none() {
            undefined += 1;
        }
        for c in e.constraints.iter().filter(|c| !c.holds) {
            match failed.iter_mut().find(|(n, _)| *n == c.name) {
                Some((_, k)) => *k += 1,
                None => failed.push((c.name.clone(), 1)),
            }
        }
    }
    let n = evals.len();
    let mut why: Vec<String> = failed
        .iter()
        .map(|(name, k)| format!("{name} fails in {k} of {n}"))
        .collect();
    if undefined > 0 {
        why.push(format!("no completed sample in {undefined} of {n}"));
    }
    if why.is_empty() {
        "no feasible candidate: nothing to draw".to_string()
    } else {
        format!("no feasible candidate, nothing to draw: {}", why.join(", "))
    }
}

/// `text` centred in the plotting area of a chart (a note instead of data).
fn note<DB: DrawingBackend, X: Ranged, Y: Ranged>(
    chart: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    text: &str,
) -> DrawResult<DB> {
    let area = chart.plotting_area().strip_coord_spec();
    let (w, h) = area.dim_in_pixel();
    let style = TextStyle::from(font(CAPTION_PX - 3.0))
        .color(&RED)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw_text(text, &style, (w as i32 / 2, h as i32 / 2))
}

impl TuneFigure {
    fn objective<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, _) = area.dim_in_pixel();
        let body = caption_strip(area, "(a) objective of each evaluation (dots) and the best feasible so far (line); infeasible: red crosses on top", w as i32 / 2)?;
        let feas: Vec<(f64, f64)> = self
            .evals
            .iter()
            .filter(|e| e.feasible)
            .filter_map(|e| e.objective.map(|j| (e.index as f64, j)))
            .collect();
        let (y0, y1) = log_range_of(feas.iter().map(|p| p.1));
        let (xr, xt) = evaluation_axis(self.evals.len(), 13);
        // Without a feasible candidate the range is made up: no tick pretends otherwise.
        let yt = if feas.is_empty() {
            Ticks::none()
        } else {
            Ticks::log((y0, y1), 8)
        };
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN + 20)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(110)
            .build_cartesian_2d(xt.coord(xr), Ticks::log_coord((y0, y1), &yt))?;
        let xf = |v: &f64| xt.label(*v);
        let yf = |v: &f64| yt.label(*v);
        styled_mesh(&mut chart)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .x_desc("evaluation (number; 0 is the scenario's design)")
            .y_desc("objective J (dimensionless, log)")
            .axis_style(BLACK)
            .draw()?;
        if feas.is_empty() {
            note(&chart, &infeasible_note(&self.evals))?;
        }
        chart.draw_series(
            feas.iter()
                .map(|&(x, y)| Circle::new((x, y), 3, BLUE.filled())),
        )?;
        let top = y1 / 1.1;
        chart.draw_series(
            self.evals
                .iter()
                .filter(|e| !e.feasible)
                .map(|e| Cross::new((e.index as f64, top), 4, RED.stroke_width(1))),
        )?;
        let mut best = f64::INFINITY;
        let mut line = Vec::new();
        for e in &self.evals {
            if let (true, Some(j)) = (e.feasible, e.objective) {
                best = best.min(j);
            }
            if best.is_finite() {
                line.push((e.index as f64, best));
            }
        }
        chart.draw_series(LineSeries::new(line, GREEN.stroke_width(3)))?;
        Ok(())
    }

    fn parameters<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, _) = area.dim_in_pixel();
        let body = caption_strip(
            area,
            "(b) each design parameter against evaluation (blue feasible, red infeasible)",
            w as i32 / 2,
        )?;
        let panels = body.split_evenly((1, self.names.len().max(1)));
        let (xr, xt) = evaluation_axis(self.evals.len(), 5);
        for (k, (panel, name)) in panels.iter().zip(&self.names).enumerate() {
            let (lo, hi) = self.bounds[k];
            let yt = Ticks::linear((lo, hi), 6);
            let mut chart = ChartBuilder::on(panel)
                .margin(MARGIN)
                .margin_right(MARGIN + 14)
                .x_label_area_size(X_LABEL_H)
                .y_label_area_size(100)
                .build_cartesian_2d(xt.coord(xr), yt.coord((lo, hi)))?;
            let xf = |v: &f64| xt.label(*v);
            let yf = |v: &f64| yt.label(*v);
            styled_mesh(&mut chart)
                .x_label_formatter(&xf)
                .y_label_formatter(&yf)
                .x_desc("evaluation")
                .y_desc(name.as_str())
                .axis_desc_style(font(crate::plot::DESC_PX - 4.0))
                .axis_style(BLACK)
                .draw()?;
            chart.draw_series(self.evals.iter().map(|e| {
                let c = if e.feasible { BLUE } else { RED };
                Circle::new((e.index as f64, e.x[k]), 2, c.filled())
            }))?;
        }
        Ok(())
    }

    fn trade_off<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, _) = area.dim_in_pixel();
        let body = caption_strip(area, "(c) feasible candidates: 99 % endpoint error against peak torque; non-dominated in green", w as i32 / 2)?;
        let pts: Vec<(f64, f64)> = self
            .evals
            .iter()
            .filter(|e| e.feasible)
            .filter_map(|e| Some((e.torque_peak_max?, e.endpoint_error_q99?)))
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .collect();
        let (x0, x1) = log_range_of(pts.iter().map(|p| p.0));
        let (y0, y1) = log_range_of(pts.iter().map(|p| p.1));
        let (xt, yt) = if pts.is_empty() {
            (Ticks::none(), Ticks::none())
        } else {
            (Ticks::log((x0, x1), 10), Ticks::log((y0, y1), 8))
        };
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN + 30)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(130)
            .build_cartesian_2d(
                Ticks::log_coord((x0, x1), &xt),
                Ticks::log_coord((y0, y1), &yt),
            )?;
        let xf = |v: &f64| xt.label(*v);
        let yf = |v: &f64| yt.label(*v);
        styled_mesh(&mut chart)
            .x_desc("peak torque, largest over the completed samples (N·m, log)")
            .y_desc("99 % endpoint error max (m, log)")
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .axis_style(BLACK)
            .draw()?;
        if pts.is_empty() {
            note(&chart, &infeasible_note(&self.evals))?;
        }
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))?;
        let mut front: Vec<(f64, f64)> = non_dominated(&pts).into_iter().map(|i| pts[i]).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart.draw_series(LineSeries::new(front.clone(), GREEN.stroke_width(2)))?;
        chart.draw_series(front.iter().map(|&p| Circle::new(p, 6, GREEN.filled())))?;
        Ok(())
    }
}

impl Draw for TuneFigure {
    fn size(&self) -> (u32, u32) {
        (WIDTH, 3 * ROW_H + crate::plot::TITLE_H)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let body = title_strip(root, &self.title)?;
        let rows = body.split_evenly((3, 1));
        self.objective(&rows[0])?;
        self.parameters(&rows[1])?;
        self.trade_off(&rows[2])?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_exactly_the_non_dominated_points() {
        let pts = [(1.0, 5.0), (2.0, 3.0), (3.0, 4.0), (4.0, 1.0), (2.0, 3.0)];
        assert_eq!(non_dominated(&pts), vec![0, 1, 3, 4]);
    }
}
