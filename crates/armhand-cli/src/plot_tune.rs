//! `tune.png` / `tune.svg`: (a) the objective of every evaluation and the best so far;
//! (b) each design parameter against evaluation; (c) the 99 % endpoint error against the
//! peak torque over the feasible candidates, the non-dominated ones marked. Infeasible
//! evaluations are red crosses on the top edge of (a) and red in (b).

use crate::plot::{
    caption_strip, ensure_font, render, styled_mesh, title_strip, Draw, DrawResult, Figure, BLUE,
    GREEN, MARGIN, RED, X_LABEL_H,
};
use anyhow::Result;
use armhand::tune::{Evaluation, TuneProblem, TuneResult};
use plotters::coord::combinators::IntoLogRange;
use plotters::coord::Shift;
use plotters::prelude::*;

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
        names: p.names(),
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

impl TuneFigure {
    fn objective<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, _) = area.dim_in_pixel();
        let body = caption_strip(area, "(a) objective of each evaluation (dots) and the best feasible so far (line); infeasible: red crosses on top", w as i32 / 2)?;
        let n = self.evals.len() as f64;
        let feas: Vec<(f64, f64)> = self
            .evals
            .iter()
            .filter(|e| e.feasible)
            .filter_map(|e| e.objective.map(|j| (e.index as f64, j)))
            .collect();
        let (y0, y1) = log_range_of(feas.iter().map(|p| p.1));
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(110)
            .build_cartesian_2d(-0.5..n - 0.5, (y0..y1).log_scale())?;
        styled_mesh(&mut chart)
            .light_line_style(WHITE)
            .x_desc("evaluation")
            .y_desc("objective (log)")
            .y_label_formatter(&|v| format!("{v:.3}"))
            .draw()?;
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
        let n = self.evals.len() as f64;
        for (k, (panel, name)) in panels.iter().zip(&self.names).enumerate() {
            let (lo, hi) = self.bounds[k];
            let mut chart = ChartBuilder::on(panel)
                .margin(MARGIN)
                .x_label_area_size(X_LABEL_H)
                .y_label_area_size(90)
                .build_cartesian_2d(-0.5..n - 0.5, lo..hi)?;
            styled_mesh(&mut chart)
                .light_line_style(WHITE)
                .x_labels(4)
                .x_desc("evaluation")
                .y_desc(name.as_str())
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
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(130)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        styled_mesh(&mut chart)
            .light_line_style(WHITE)
            .x_desc("peak torque, largest over the completed samples (N·m, log)")
            .y_desc("99 % endpoint error max (m, log)")
            .x_label_formatter(&|v| format!("{v:.3}"))
            .y_label_formatter(&|v| format!("{v:.2e}"))
            .draw()?;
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
