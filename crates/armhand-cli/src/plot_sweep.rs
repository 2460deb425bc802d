//! `sweep.png` / `sweep.svg`: what a sweep found, in one figure.
//!
//! * top row: histograms of the endpoint error (max over the run) and of the settled force
//!   error (max over the fingers for `t ≥ settle_time`) over the completed samples, with the
//!   median, 95 % and 99 % marked;
//! * below, one panel per uncertain parameter: the error that parameter acts on against its
//!   value — the endpoint error for the arm's parameters, the finger's own settled force
//!   error for a finger's gain, the settled force error for the other hand parameters.
//!   Runs that failed are red crosses in a strip above the data, skipped (non-physical or
//!   invalid) samples grey dots in a strip below it, both at their parameter value.
//!
//! Memory and file size do not grow with the number of samples: each scatter panel is a
//! grid of cells of a few pixels, and only the first sample falling into a cell is drawn
//! (at its own position), so a million samples give the same few thousand marks as the
//! distinct cells they cover. Rows are binned in index order, so the figure is a function
//! of the rows alone.

use crate::plot::{
    bold, caption_strip, ensure_font, font, legend_row, padded, render, sci, styled_mesh, Draw,
    DrawResult, Figure, Ticks, BLUE, CAPTION_PX, DESC_PX, GREEN, LEGEND_PX, LEGEND_ROW_H, MARGIN,
    PURPLE, RED, TITLE_H, X_LABEL_H,
};
use anyhow::Result;
use armhand::analysis::sweep::{OutcomeKind, SampleRow, Shard, Sweep, SweepReport};
use armhand::scenario::uncertainty::ParamId;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const WIDTH: u32 = 1500;
const HIST_H: u32 = 450;
const LEGEND_H: u32 = 40;
const PANEL_H: u32 = 340;
const COLUMNS: usize = 3;
const BINS: usize = 40;
/// Cells of a scatter panel, across and up.
const CELLS_X: usize = 160;
const CELLS_Y: usize = 100;
const Y_AREA: u32 = 110;
/// The title's size, px: smaller than the run figures', for the longer title.
const TITLE_PX: f64 = 24.0;
const GREY: RGBColor = RGBColor(150, 150, 150);

/// Which error a parameter's panel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Metric {
    Endpoint,
    ForceSettled,
    Finger(usize),
}

impl Metric {
    fn of(id: ParamId) -> Metric {
        match id {
            ParamId::ArmDelta(_)
            | ParamId::ArmDisturbanceBias
            | ParamId::ArmDisturbanceAmplitude
            | ParamId::ArmKp
            | ParamId::ArmKd
            | ParamId::ArmKi
            | ParamId::ArmPeriod => Metric::Endpoint,
            ParamId::FingerDelta { finger, .. } | ParamId::FingerHysteresisScale { finger } => {
                Metric::Finger(finger)
            }
            ParamId::HandDisturbanceBias
            | ParamId::HandDisturbanceAmplitude
            | ParamId::HandBeta => Metric::ForceSettled,
        }
    }

    fn value(self, row: &SampleRow) -> Option<f64> {
        let m = row.metrics.as_ref()?;
        match self {
            Metric::Endpoint => Some(m.endpoint_error_max),
            Metric::ForceSettled => m.force_error_max_settled,
            Metric::Finger(f) => m.finger_force_error_max_settled.get(f).copied(),
        }
        .filter(|v| v.is_finite())
    }

    fn desc(self, names: &[String]) -> String {
        match self {
            Metric::Endpoint => "endpoint error max (m)".into(),
            Metric::ForceSettled => "settled force error max (N)".into(),
            Metric::Finger(f) => format!(
                "{} settled force error (N)",
                names.get(f).map_or("finger", String::as_str)
            ),
        }
    }

    fn slot(self) -> usize {
        match self {
            Metric::Endpoint => 0,
            Metric::ForceSettled => 1,
            Metric::Finger(f) => 2 + f,
        }
    }
}

/// The largest value of each error over the completed samples, gathered in a first pass
/// over the rows.
#[derive(Debug, Clone)]
pub struct Ranges {
    max: Vec<f64>,
}

impl Ranges {
    /// Empty ranges for a sweep's metrics.
    pub fn new(sweep: &Sweep) -> Ranges {
        Ranges {
            max: vec![0.0; 2 + sweep.base().spec().hand.fingers.len()],
        }
    }

    /// Counts one row.
    pub fn observe(&mut self, row: &SampleRow) {
        if row.kind != OutcomeKind::Completed {
            return;
        }
        let fingers = self.max.len() - 2;
        let metrics = [Metric::Endpoint, Metric::ForceSettled]
            .into_iter()
            .chain((0..fingers).map(Metric::Finger));
        for m in metrics {
            if let Some(v) = m.value(row) {
                let slot = &mut self.max[m.slot()];
                *slot = slot.max(v);
            }
        }
    }

    fn top(&self, m: Metric) -> f64 {
        let v = self.max[m.slot()];
        if v > 0.0 {
            v
        } else {
            1.0
        }
    }
}

/// One parameter's panel.
#[derive(Debug, Clone)]
struct Scatter {
    caption: String,
    x_desc: String,
    y_desc: String,
    metric: Metric,
    x: (f64, f64),
    y_top: f64,
    /// The first completed sample in each cell.
    cells: Vec<Option<(f64, f64)>>,
    /// Columns with a failed run, and with a skipped sample (the first value in each).
    failed: Vec<Option<f64>>,
    skipped: Vec<Option<f64>>,
}

/// One histogram.
#[derive(Debug, Clone)]
struct Histogram {
    caption: String,
    desc: String,
    /// The right end of the bins, and the largest value.
    top: f64,
    max: f64,
    bins: Vec<u64>,
    /// Values above `top`.
    above: u64,
    marks: Vec<(f64, String, RGBColor)>,
}

/// The figure, filled from the rows in a second pass.
#[derive(Debug, Clone)]
pub struct SweepPlot {
    title: String,
    hist: [Histogram; 2],
    scatter: Vec<Scatter>,
}

fn cell(v: f64, (lo, hi): (f64, f64), n: usize) -> Option<usize> {
    if !(v.is_finite() && hi > lo) {
        return None;
    }
    let u = (v - lo) / (hi - lo);
    (0.0..=1.0)
        .contains(&u)
        .then(|| ((u * n as f64) as usize).min(n - 1))
}

impl SweepPlot {
    /// An empty figure for `sweep` with the report of the first pass and its ranges.
    pub fn new(sweep: &Sweep, shard: Shard, report: &SweepReport, ranges: Ranges) -> SweepPlot {
        let spec = sweep.base().spec();
        let finger_names: Vec<String> = spec.hand.fingers.iter().map(|f| f.name.clone()).collect();
        let part = if shard.is_whole() {
            String::new()
        } else {
            format!(" · shard {shard}")
        };
        let title = format!(
            "Sweep “{}”: {} ({}, seed {}){part} — {}",
            spec.name,
            crate::count(report.total as u128, "sample"),
            sweep.method_name(),
            sweep.seed(),
            report.outcome_counts(),
        );
        let marks = |q: Option<armhand::analysis::sweep::Quantiles>, unit: &str| {
            q.map_or(Vec::new(), |q| {
                vec![
                    (
                        q.median,
                        format!("median {} {unit}", sci(q.median, 3)),
                        GREEN,
                    ),
                    (q.p95, format!("95 % {} {unit}", sci(q.p95, 3)), PURPLE),
                    (q.p99, format!("99 % {} {unit}", sci(q.p99, 3)), RED),
                ]
            })
        };
        let settle = spec.simulation.settle_time;
        // A few outliers far above the 99 % quantile would squash the histogram into one
        // bin: it then spans 1.5 × the 99 % quantile and counts the rest in its caption.
        let span = |q: Option<armhand::analysis::sweep::Quantiles>, m: Metric| match q {
            Some(q) if q.p99 > 0.0 && q.max > 5.0 * q.p99 => 1.5 * q.p99,
            _ => ranges.top(m),
        };
        let hist = [
            Histogram {
                caption: "(a) endpoint error".into(),
                desc: "endpoint error max (m)".into(),
                top: span(report.endpoint_error_max, Metric::Endpoint),
                max: ranges.top(Metric::Endpoint),
                bins: vec![0; BINS],
                above: 0,
                marks: marks(report.endpoint_error_max, "m"),
            },
            Histogram {
                caption: format!("(b) settled force error (t ≥ {settle} s)"),
                desc: "force error max, all fingers (N)".into(),
                top: span(report.force_error_max_settled, Metric::ForceSettled),
                max: ranges.top(Metric::ForceSettled),
                bins: vec![0; BINS],
                above: 0,
                marks: marks(report.force_error_max_settled, "N"),
            },
        ];
        let scatter = sweep
            .parameters()
            .iter()
            .enumerate()
            .map(|(j, u)| {
                let metric = Metric::of(u.id);
                Scatter {
                    caption: format!("({}) {}", letter(j + 2), u.id.name()),
                    x_desc: u.id.name_with_unit(),
                    y_desc: metric.desc(&finger_names),
                    metric,
                    x: padded(u.dist.bounds(), 0.03),
                    y_top: ranges.top(metric),
                    cells: vec![None; CELLS_X * CELLS_Y],
                    failed: vec![None; CELLS_X],
                    skipped: vec![None; CELLS_X],
                }
            })
            .collect();
        SweepPlot {
            title,
            hist,
            scatter,
        }
    }

    /// Bins one row.
    pub fn bin(&mut self, row: &SampleRow) {
        if row.kind == OutcomeKind::Completed {
            for (h, m) in self
                .hist
                .iter_mut()
                .zip([Metric::Endpoint, Metric::ForceSettled])
            {
                match m.value(row) {
                    Some(v) if v > h.top => h.above += 1,
                    Some(v) => {
                        if let Some(k) = cell(v, (0.0, h.top), BINS) {
                            h.bins[k] += 1;
                        }
                    }
                    None => {}
                }
            }
        }
        for (p, &x) in self.scatter.iter_mut().zip(&row.values) {
            let Some(cx) = cell(x, p.x, CELLS_X) else {
                continue;
            };
            if row.kind.is_failure() {
                p.failed[cx].get_or_insert(x);
            } else if row.kind.is_skipped() {
                p.skipped[cx].get_or_insert(x);
            } else if let Some(y) = p.metric.value(row) {
                if let Some(cy) = cell(y, (0.0, p.y_top), CELLS_Y) {
                    p.cells[cy * CELLS_X + cx].get_or_insert((x, y));
                }
            }
        }
    }

    /// Draws the figure as PNG and SVG.
    pub fn render(&self) -> Result<Figure> {
        ensure_font()?;
        render(self)
    }
}

fn letter(i: usize) -> String {
    match u8::try_from(i) {
        Ok(k) if k < 26 => char::from(b'a' + k).to_string(),
        _ => (i + 1).to_string(),
    }
}

/// [`caption_strip`] centred on the area.
fn centred_caption<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (w, _) = area.dim_in_pixel();
    caption_strip(area, text, w as i32 / 2)
}

impl Histogram {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let caption = if self.above > 0 {
            format!(
                "{} · {} above {} (max {})",
                self.caption,
                self.above,
                sci(self.top, 2),
                sci(self.max, 2)
            )
        } else {
            self.caption.clone()
        };
        let body = centred_caption(area, &caption)?;
        // The quantiles' legend in a row of its own above the plot: it never covers a bar.
        let (legend, body) = body.split_vertically(LEGEND_ROW_H);
        let entries: Vec<(String, RGBColor)> =
            self.marks.iter().map(|(_, l, c)| (l.clone(), *c)).collect();
        let (w, _) = legend.dim_in_pixel();
        legend_row(&legend, &entries, (w + Y_AREA) as i32 / 2)?;
        let most = self.bins.iter().copied().max().unwrap_or(0).max(1) as f64;
        let x = (0.0, self.top * 1.02);
        let y = (0.0, most * 1.1);
        let xt = Ticks::linear(x, 6);
        // Counts: whole numbers.
        let yt = Ticks::integers(y, 6);
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN + 30)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(Y_AREA)
            .build_cartesian_2d(xt.coord(x), yt.coord(y))?;
        let xf = |v: &f64| xt.label(*v);
        let yf = |v: &f64| yt.label(*v);
        styled_mesh(&mut chart)
            .x_labels(6)
            .y_labels(6)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .x_desc(self.desc.as_str())
            .y_desc("completed runs")
            .axis_style(BLACK)
            .draw()?;
        let w = self.top / BINS as f64;
        chart.draw_series(self.bins.iter().enumerate().filter(|(_, c)| **c > 0).map(
            |(k, &c)| {
                Rectangle::new(
                    [(k as f64 * w, 0.0), ((k + 1) as f64 * w, c as f64)],
                    BLUE.mix(0.7).filled(),
                )
            },
        ))?;
        if self.marks.is_empty() {
            let style = TextStyle::from(font(CAPTION_PX)).pos(Pos::new(HPos::Center, VPos::Center));
            chart.plotting_area().draw(&Text::new(
                "no completed sample",
                (0.5 * x.1, 0.5 * y.1),
                style,
            ))?;
            return Ok(());
        }
        for (v, _, color) in &self.marks {
            chart.draw_series(LineSeries::new(
                [(*v, 0.0), (*v, y.1)],
                color.stroke_width(2),
            ))?;
        }
        Ok(())
    }
}

impl Scatter {
    /// The error axis's range as drawn: the data from 0 to the top, a strip below for the
    /// skipped samples and one above for the failed runs.
    fn y_range(&self) -> (f64, f64) {
        let top = self.y_top * 1.04;
        (-0.13 * top, 1.16 * top)
    }

    /// The ticks of the parameter axis and of the error axis (those in the data's part
    /// only, from 0 to the top: the strips are not error values).
    fn ticks(&self) -> (Ticks, Ticks) {
        let top = self.y_top * 1.04;
        (
            Ticks::linear(self.x, 5),
            Ticks::linear((0.0, top), 5).within(0.0, top),
        )
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let body = centred_caption(area, &self.caption)?;
        let top = self.y_top * 1.04;
        // Strips for skipped samples (below 0) and failed runs (above the data).
        let skip_y = -0.07 * top;
        let fail_y = 1.1 * top;
        let y = self.y_range();
        let (xt, yt) = self.ticks();
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN + 24)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(Y_AREA)
            .build_cartesian_2d(xt.coord(self.x), yt.coord(y))?;
        let xf = |v: &f64| xt.label(*v);
        let yf = |v: &f64| yt.label(*v);
        styled_mesh(&mut chart)
            .x_labels(5)
            .y_labels(7)
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .x_desc(self.x_desc.as_str())
            .y_desc(self.y_desc.as_str())
            .axis_desc_style(font(DESC_PX - 3.0))
            .axis_style(BLACK)
            .draw()?;
        chart.draw_series(
            self.cells
                .iter()
                .flatten()
                .map(|&(x, v)| Circle::new((x, v), 2, BLUE.filled())),
        )?;
        chart.draw_series(
            self.skipped
                .iter()
                .flatten()
                .map(|&x| Circle::new((x, skip_y), 2, GREY.filled())),
        )?;
        chart.draw_series(
            self.failed
                .iter()
                .flatten()
                .map(|&x| Cross::new((x, fail_y), 4, RED.stroke_width(2))),
        )?;
        Ok(())
    }
}

impl Draw for SweepPlot {
    fn size(&self) -> (u32, u32) {
        let rows = self.scatter.len().div_ceil(COLUMNS) as u32;
        let below = if rows > 0 {
            LEGEND_H + rows * PANEL_H
        } else {
            0
        };
        (WIDTH, TITLE_H + HIST_H + below)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        let (strip, body) = root.split_vertically(TITLE_H);
        let style = TextStyle::from(bold(TITLE_PX)).pos(Pos::new(HPos::Center, VPos::Center));
        strip.draw_text(&self.title, &style, (WIDTH as i32 / 2, TITLE_H as i32 / 2))?;
        let (top, rest) = body.split_vertically(HIST_H);
        let (left, right) = top.split_horizontally(WIDTH / 2);
        self.hist[0].draw(&left)?;
        self.hist[1].draw(&right)?;
        if self.scatter.is_empty() {
            return Ok(());
        }
        let (legend, mut rest) = rest.split_vertically(LEGEND_H);
        let y = LEGEND_H as i32 / 2;
        let style = TextStyle::from(bold(LEGEND_PX)).pos(Pos::new(HPos::Left, VPos::Center));
        let plain = TextStyle::from(font(LEGEND_PX)).pos(Pos::new(HPos::Left, VPos::Center));
        legend.draw_text("Each error against each parameter:", &style, (40, y))?;
        legend.draw(&Circle::new((420, y), 4, BLUE.filled()))?;
        legend.draw_text("completed run", &plain, (432, y))?;
        legend.draw(&Cross::new((600, y), 5, RED.stroke_width(2)))?;
        legend.draw_text("run failed (strip above the data)", &plain, (612, y))?;
        legend.draw(&Circle::new((950, y), 4, GREY.filled()))?;
        legend.draw_text(
            "skipped: non-physical or invalid (strip below 0)",
            &plain,
            (962, y),
        )?;
        for chunk in self.scatter.chunks(COLUMNS) {
            let (row, below) = rest.split_vertically(PANEL_H);
            let w = WIDTH / COLUMNS as u32;
            let mut cell_area = row;
            for p in chunk {
                let (a, r) = cell_area.split_horizontally(w);
                p.draw(&a)?;
                cell_area = r;
            }
            rest = below;
        }
        Ok(())
    }
}
