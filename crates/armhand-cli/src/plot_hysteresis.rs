//! The force–pressure loop of a run with hysteretic true fingers (`hysteresis.png`,
//! `hysteresis.svg`, written by `armhand run` when a finger declares
//! `[hand.fingers.hysteresis]`): each finger's force against its actuator pressure
//! `v = u_p + u2d` over the run's (decimated) samples, so the loop the hysteresis draws is seen
//! beside the memoryless eq. (5) line `ã_1 v`.

use crate::plot::{
    font, padded, render, styled_mesh, title_strip, Draw, DrawResult, Figure, BLUE, GREEN, MARGIN,
    PURPLE, RED,
};
use anyhow::Result;
use armhand::scenario::Scenario;
use armhand::simulation::Trajectory;
use plotters::coord::Shift;
use plotters::prelude::*;

const SIZE: (u32, u32) = (1200, 900);

/// One hysteretic finger's curve: its name, the `(v, y)` points, its true positive-branch gain.
type Curve = (String, Vec<(f64, f64)>, f64);

struct Loops {
    title: String,
    series: Vec<Curve>,
    x: (f64, f64),
    y: (f64, f64),
}

/// The figure, or `None` when no finger is hysteretic or the run has fewer than 2 samples.
pub fn hysteresis_figure(traj: &Trajectory, sc: &Scenario) -> Result<Option<Figure>> {
    let spec = sc.spec();
    let mut series = Vec::new();
    let (mut x, mut y) = (
        (f64::INFINITY, f64::NEG_INFINITY),
        (0.0f64, f64::NEG_INFINITY),
    );
    for (i, f) in spec.hand.fingers.iter().enumerate() {
        if f.hysteresis.is_none() {
            continue;
        }
        let (Some(force), Some(pressure)) = (traj.force.get(i), traj.pressure.get(i)) else {
            continue;
        };
        let pts: Vec<(f64, f64)> = traj
            .t
            .iter()
            .zip(force)
            .zip(pressure)
            .map(|((&t, &y), &u)| (u + spec.hand.disturbance.at(t), y))
            .filter(|(v, y)| v.is_finite() && y.is_finite())
            .collect();
        for &(v, f) in &pts {
            x = (x.0.min(v), x.1.max(v));
            y = (y.0.min(f), y.1.max(f));
        }
        if pts.len() >= 2 {
            series.push((f.name.clone(), pts, f.truth().positive));
        }
    }
    if series.is_empty() || x.0 >= x.1 || y.0 >= y.1 {
        return Ok(None);
    }
    let fig = Loops {
        title: format!(
            "Hysteresis: force against actuator pressure per finger — scenario “{}”",
            spec.name
        ),
        series,
        x: padded(x, 0.04),
        y: padded(y, 0.04),
    };
    crate::plot::ensure_font()?;
    render(&fig).map(Some)
}

impl Draw for Loops {
    fn size(&self) -> (u32, u32) {
        SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let area = title_strip(root, &self.title)?;
        let mut chart = ChartBuilder::on(&area)
            .margin(MARGIN)
            .x_label_area_size(58)
            .y_label_area_size(90)
            .build_cartesian_2d(self.x.0..self.x.1, self.y.0..self.y.1)?;
        styled_mesh(&mut chart)
            .x_desc("actuator pressure v = u_p + u2d (kPa)")
            .y_desc("force (N)")
            .draw()?;
        let colours = [BLUE, RED, GREEN, PURPLE];
        for (k, (name, pts, gain)) in self.series.iter().enumerate() {
            let c = colours[k % colours.len()];
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?
                .label(format!("{name}: with hysteresis"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c));
            let (lo, hi) = (self.x.0.max(0.0), self.x.1);
            let line = [(lo, gain * lo), (hi, gain * hi)];
            chart
                .draw_series(LineSeries::new(line, c.mix(0.35).stroke_width(1)))?
                .label(format!("{name}: eq. (5), ã₁ v"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.mix(0.35)));
        }
        chart
            .configure_series_labels()
            .label_font(font(20.0))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
        Ok(())
    }
}
