//! The paper's Fig. 5 (the arm) and Fig. 6 (the hand), drawn from a simulated trajectory.
//!
//! Each figure is laid out once (ranges, tick formats, decimated series, all in
//! pixel-exact panel sizes) and then drawn twice by the same function,
//! generic over the plotters [`DrawingBackend`]: into an RGB buffer that is encoded to PNG
//! in memory, and into an SVG string. Nothing is written to disk here.
//!
//! Text is rendered from the DejaVu Sans font embedded by the `dejavu` crate, registered
//! once with plotters, so no system font is needed.

use anyhow::{anyhow, Result};
use armhand::scenario::{Scenario, MAX_FINGERS};
use armhand::simulation::Trajectory;
use plotters::chart::MeshStyle;
use plotters::coord::combinators::{IntoLogRange, LogCoord};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontDesc, FontFamily, FontStyle};
use std::sync::OnceLock;

/// A rendered figure: the same drawing as PNG bytes and as an SVG document.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Figure {
    /// The PNG file's bytes.
    pub png: Vec<u8>,
    /// The SVG document.
    pub svg: String,
}

/// Fig. 5, the arm: (a) the endpoint path against the desired path, (b) the control
/// torques, (c) the endpoint error, against time.
///
/// A trajectory with fewer than two samples gives a figure that says so.
///
/// # Errors
///
/// If the time of the trajectory does not increase, or drawing or encoding fails.
pub fn fig5(traj: &Trajectory, sc: &Scenario) -> Result<Figure> {
    ensure_font()?;
    let n = [
        traj.t.len(),
        traj.p.len(),
        traj.p_ref.len(),
        traj.e_xy.len(),
        traj.tau.len(),
    ]
    .into_iter()
    .min()
    .unwrap_or(0);
    let title = format!(
        "Fig. 5  Arm: endpoint tracking — scenario “{}”{}",
        sc.spec().name,
        stopped_note(traj, n, sc)
    );
    if n < 2 {
        return render(&Message::new(FIG5_SIZE, title, n));
    }
    render(&Fig5::new(traj, n, title)?)
}

/// Fig. 6, the hand: one panel per finger with its force `F_i` and the force reference `r₂`
/// (`F_ref` in run.csv; left axis) and its commanded pressure `p_i` (right axis), against
/// time; and a last panel with each finger's force error `|F_i − r₂|` against time, on a
/// logarithmic axis.
///
/// A trajectory with fewer than two samples, or without fingers, gives a figure that says
/// so.
///
/// # Errors
///
/// If the time of the trajectory does not increase, there are more than
/// [`MAX_FINGERS`] fingers, or drawing or encoding fails.
pub fn fig6(traj: &Trajectory, sc: &Scenario) -> Result<Figure> {
    ensure_font()?;
    let fingers = traj.force.len().min(traj.pressure.len());
    let n = traj
        .force
        .iter()
        .chain(&traj.pressure)
        .map(Vec::len)
        .chain([traj.t.len(), traj.f_ref.len()])
        .min()
        .unwrap_or(0);
    let title = format!(
        "Fig. 6  Hand: grasp force, pressure and force error per finger — scenario “{}”{}",
        sc.spec().name,
        stopped_note(traj, n, sc)
    );
    if fingers == 0 {
        return render(&Message {
            size: FIG6_SIZE,
            title,
            text: "no fingers recorded: nothing to plot".to_string(),
        });
    }
    if n < 2 {
        return render(&Message::new(FIG6_SIZE, title, n));
    }
    if fingers > MAX_FINGERS {
        return Err(anyhow!(
            "{fingers} fingers are too many to plot (at most {MAX_FINGERS})"
        ));
    }
    let names: Vec<String> = (0..fingers)
        .map(|i| match sc.spec().hand.fingers.get(i) {
            Some(f) => f.name.clone(),
            None => format!("finger {}", i + 1),
        })
        .collect();
    render(&Fig6::new(traj, n, &names, title)?)
}

// ---------------------------------------------------------------------------------------
// Fonts, sizes, colours.

/// The font family every text uses: DejaVu Sans, registered from the embedded bytes.
///
/// Plotters uses the family name both as the key of its font table and, in SVG, as the
/// `font-family` attribute, so the name is a CSS list that falls back to any sans-serif
/// font in an SVG viewer without DejaVu.
pub(crate) const FONT: &str = "DejaVu Sans, sans-serif";

/// Registers [`FONT`] with plotters, once per process.
pub(crate) fn ensure_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && register_font(FONT, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(anyhow!("the embedded DejaVu Sans font could not be loaded"))
    }
}

const FIG5_SIZE: (u32, u32) = (1500, 1000);
const FIG6_SIZE: (u32, u32) = (1500, 1250);
/// Height of one finger's panel when there are too many fingers for [`FIG6_SIZE`].
const FIG6_MIN_PANEL_H: u32 = 300;

pub(crate) const TITLE_H: u32 = 50;
pub(crate) const CAPTION_H: u32 = 36;
pub(crate) const MARGIN: u32 = 10;
pub(crate) const X_LABEL_H: u32 = 58;
/// Right padding of a panel without a right axis, px.
const RIGHT_PAD: u32 = 36;
const TITLE_PX: f64 = 30.0;
pub(crate) const CAPTION_PX: f64 = 25.0;
pub(crate) const DESC_PX: f64 = 23.0;
pub(crate) const TICK_PX: f64 = 20.0;
pub(crate) const LEGEND_PX: f64 = 20.0;
const X_LABELS: usize = 13;
const Y_LABELS: usize = 8;
/// The parts of a Fig. 6 panel's height that the force and the pressure curves fill.
const FORCE_BAND: (f64, f64) = (0.44, 0.95);
const PRESSURE_BAND: (f64, f64) = (0.05, 0.38);
/// Vertical spacing of the tick labels of Fig. 6's banded axes, at least, px.
const FIG6_TICK_SPACING: f64 = 22.0;
/// Tolerance of the thinning of thin curves, px.
const THIN_PX: f64 = 0.5;
/// Tolerance of the thinning of wide curves, px: the bitmap backend draws a wide polyline
/// segment by segment, and many sub-pixel segments give it ragged edges.
const WIDE_THIN_PX: f64 = 2.0;

pub(crate) const BLUE: RGBColor = RGBColor(31, 119, 180);
pub(crate) const RED: RGBColor = RGBColor(214, 39, 40);
pub(crate) const GREEN: RGBColor = RGBColor(44, 160, 44);
pub(crate) const PURPLE: RGBColor = RGBColor(148, 103, 189);
/// The references are wide and light, under the thin actual signal.
const REFERENCE: RGBColor = RGBColor(255, 170, 90);
pub(crate) const GRID: RGBColor = RGBColor(215, 215, 215);
pub(crate) const FINE_GRID: RGBColor = RGBColor(238, 238, 238);

pub(crate) fn font(px: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT), px, FontStyle::Normal)
}

/// Every figure's mesh style: tick labels, axis descriptions and grid lines. A figure sets
/// its labels, descriptions and formatters on the result (and may override a style).
pub(crate) fn styled_mesh<'a, 'b, X, Y, XT, YT, DB>(
    chart: &'b mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
) -> MeshStyle<'a, 'b, X, Y, DB>
where
    DB: DrawingBackend,
    X: Ranged<ValueType = XT> + ValueFormatter<XT>,
    Y: Ranged<ValueType = YT> + ValueFormatter<YT>,
{
    let mut mesh = chart.configure_mesh();
    mesh.label_style(font(TICK_PX))
        .axis_desc_style(font(DESC_PX))
        .bold_line_style(GRID)
        .light_line_style(FINE_GRID);
    mesh
}

pub(crate) fn bold(px: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::Name(FONT), px, FontStyle::Bold)
}

/// `" (run stopped at t = … s)"` when the trajectory is shorter than the scenario.
fn stopped_note(traj: &Trajectory, n: usize, sc: &Scenario) -> String {
    if n >= sc.samples() {
        String::new()
    } else if n == 0 {
        " (no samples)".to_string()
    } else {
        format!(" (run stopped at t = {} s)", traj.t[n - 1])
    }
}

// ---------------------------------------------------------------------------------------
// Rendering.

pub(crate) type DrawResult<DB> =
    Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// A laid-out figure, drawable on any backend.
pub(crate) trait Draw {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Draws `fig` into an RGB buffer (then PNG) and into an SVG string.
pub(crate) fn render<D: Draw>(fig: &D) -> Result<Figure> {
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        fig.draw(&root)
            .and_then(|()| root.present())
            .map_err(|e| anyhow!("drawing the PNG figure: {e}"))?;
    }
    let png = encode_png(&rgb, w, h)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        fig.draw(&root)
            .and_then(|()| root.present())
            .map_err(|e| anyhow!("drawing the SVG figure: {e}"))?;
    }
    Ok(Figure { png, svg })
}

fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    let mut png = Vec::with_capacity(rgb.len() / 16);
    PngEncoder::new_with_quality(&mut png, CompressionType::Default, FilterType::Adaptive)
        .write_image(rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| anyhow!("encoding the PNG figure: {e}"))?;
    Ok(png)
}

/// Draws the figure's title in its strip and returns the area below.
pub(crate) fn title_strip<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (w, _) = root.dim_in_pixel();
    let (top, body) = root.split_vertically(TITLE_H);
    let style = TextStyle::from(bold(TITLE_PX)).pos(Pos::new(HPos::Center, VPos::Center));
    top.draw_text(title, &style, (w as i32 / 2, TITLE_H as i32 / 2))?;
    Ok(body)
}

/// The figure for a trajectory too short to plot.
struct Message {
    size: (u32, u32),
    title: String,
    text: String,
}

impl Message {
    fn new(size: (u32, u32), title: String, samples: usize) -> Message {
        let text = match samples {
            0 => "the trajectory is empty: nothing to plot".to_string(),
            n => format!("the trajectory has {n} sample: nothing to plot"),
        };
        Message { size, title, text }
    }
}

impl Draw for Message {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let body = title_strip(root, &self.title)?;
        let (w, h) = body.dim_in_pixel();
        let style = TextStyle::from(font(CAPTION_PX)).pos(Pos::new(HPos::Center, VPos::Center));
        body.draw_text(&self.text, &style, (w as i32 / 2, h as i32 / 2))
    }
}

// ---------------------------------------------------------------------------------------
// Panels.

/// Height of a legend row ([`legend_row`]), px.
pub(crate) const LEGEND_ROW_H: u32 = 30;

/// A legend as one row of entries (a short line in the entry's colour, then its label),
/// centred at `centre_x` in `area`: above a plot, it never covers the data.
pub(crate) fn legend_row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBColor)],
    centre_x: i32,
) -> DrawResult<DB> {
    const LINE: i32 = 28;
    const GAP: i32 = 8;
    const SPACE: i32 = 28;
    let f = font(LEGEND_PX);
    let widths: Vec<i32> = entries
        .iter()
        .map(|(l, _)| f.box_size(l).map_or(0, |(w, _)| w as i32))
        .collect();
    let total: i32 = widths.iter().map(|w| LINE + GAP + w).sum::<i32>()
        + SPACE * (widths.len() as i32 - 1).max(0);
    let (_, h) = area.dim_in_pixel();
    let y = h as i32 / 2;
    let mut x = centre_x - total / 2;
    let style = TextStyle::from(f.clone()).pos(Pos::new(HPos::Left, VPos::Center));
    for ((label, color), width) in entries.iter().zip(widths) {
        area.draw(&PathElement::new(
            vec![(x, y), (x + LINE, y)],
            color.stroke_width(3),
        ))?;
        area.draw_text(label, &style, (x + LINE + GAP, y))?;
        x += LINE + GAP + width + SPACE;
    }
    Ok(())
}

/// `v` as `m×10ᵉ` with `digits` decimals of the mantissa (`7.190×10⁻⁴`), the tick labels'
/// notation; plain for 0 and for values in [10⁻², 10⁵).
pub(crate) fn sci(v: f64, digits: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let e = (v.abs().log10() + 1e-12).floor() as i32;
    if (-2..5).contains(&e) {
        let d = (digits as i32 - e).clamp(0, 12) as usize;
        return format!("{v:.d$}").replace('-', "−");
    }
    let m = v / 10f64.powi(e);
    format!("{m:.digits$}×10{}", superscript(e)).replace('-', "−")
}

/// One curve: its points, style and legend entry.
struct Series {
    label: String,
    color: RGBColor,
    width: u32,
    points: Vec<(f64, f64)>,
}

impl Series {
    fn style(&self) -> ShapeStyle {
        self.color.stroke_width(self.width)
    }
}

/// One axis: range, description and tick format.
struct Axis {
    range: (f64, f64),
    desc: &'static str,
    ticks: Ticks,
    labels: usize,
}

impl Axis {
    fn new(range: (f64, f64), desc: &'static str, labels: usize) -> Axis {
        Axis {
            range,
            desc,
            ticks: Ticks::linear(range, labels),
            labels,
        }
    }

    /// A horizontal axis `length` pixels long, with at most `labels` labels and fewer if
    /// they would not fit side by side.
    fn horizontal(range: (f64, f64), desc: &'static str, labels: usize, length: u32) -> Axis {
        let tick_font = font(TICK_PX);
        let fits = |axis: &Axis| {
            let widest = axis
                .ticks
                .labels
                .iter()
                .map(|l| tick_font.box_size(l).map_or(0, |(w, _)| w))
                .max()
                .unwrap_or(0);
            axis.ticks.values.len() as f64 * f64::from(widest + 24) <= f64::from(length)
        };
        let mut axis = Axis::new(range, desc, labels);
        while axis.labels > 2 && !fits(&axis) {
            axis = Axis::new(range, desc, axis.labels - 1);
        }
        axis
    }

    /// An axis on which `data` fills the fraction `band` of the height, and only that part
    /// is labelled: two such axes, left and right, share a panel without their curves
    /// overlapping.
    fn banded(data: (f64, f64), band: (f64, f64), desc: &'static str, labels: usize) -> Axis {
        let (lo, hi) = padded(data, 0.0);
        let total = (hi - lo) / (band.1 - band.0);
        let start = lo - band.0 * total;
        let range = (start, start + total);
        let margin = 0.04 * total;
        let shown = (lo - margin, hi + margin);
        // The ticks (marks, grid lines, labels) only in the band, as many there as the
        // whole height would have had.
        let in_band = (labels as f64 * (band.1 - band.0)).round().max(3.0) as usize;
        let ticks = Ticks::linear(shown, in_band).within(shown.0, shown.1);
        Axis {
            ticks,
            ..Axis::new(range, desc, labels)
        }
    }

    /// The label of tick `v`.
    fn label(&self, v: f64) -> String {
        self.ticks.label(v)
    }

    /// The ticks (each has a label).
    fn labelled_ticks(&self) -> impl Iterator<Item = f64> + '_ {
        self.ticks.values.iter().copied()
    }

    /// The axis's coordinate for plotters: its range with exactly its ticks.
    fn coord(&self) -> Ticked<RangedCoordf64> {
        self.ticks.coord(self.range)
    }

    /// The width of a vertical axis's label area: ticks, their labels and the description.
    fn label_area_width(&self) -> u32 {
        let tick_font = font(TICK_PX);
        let widest = self
            .ticks
            .labels
            .iter()
            .map(|l| tick_font.box_size(l).map_or(0, |(w, _)| w))
            .max()
            .unwrap_or(0);
        // tick marks and gap (plotters: twice the tick size), labels, gap, description.
        10 + widest + 14 + DESC_PX as u32 + 6
    }
}

/// The right axis of a panel and its curves.
struct Secondary {
    y: Axis,
    color: RGBColor,
    series: Vec<Series>,
}

/// One chart in a panel area: caption, axes, curves, legend.
struct Panel {
    caption: String,
    x: Axis,
    y: Axis,
    series: Vec<Series>,
    secondary: Option<Secondary>,
    /// Widths of the left and right label areas, px (without a right axis, `right` is
    /// padding).
    left: u32,
    right: u32,
}

/// The size in pixels of a panel's plotting area.
fn plot_size(panel: (u32, u32), left: u32, right: u32) -> (u32, u32) {
    (
        panel.0.saturating_sub(2 * MARGIN + left + right).max(1),
        panel
            .1
            .saturating_sub(CAPTION_H + 2 * MARGIN + X_LABEL_H)
            .max(1),
    )
}

/// Draws `text` as a panel caption centred at `centre_x` (px) in a strip of `CAPTION_H` at
/// the top of `area`, and returns the area below it.
pub(crate) fn caption_strip<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    centre_x: i32,
) -> Result<DrawingArea<DB, Shift>, DrawingAreaErrorKind<DB::ErrorType>> {
    let (top, body) = area.split_vertically(CAPTION_H);
    let style = TextStyle::from(font(CAPTION_PX)).pos(Pos::new(HPos::Center, VPos::Center));
    top.draw_text(text, &style, (centre_x, CAPTION_H as i32 / 2 + 4))?;
    Ok(body)
}

impl Panel {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, _) = area.dim_in_pixel();
        let body = caption_strip(area, &self.caption, w as i32 / 2)?;

        let mut builder = ChartBuilder::on(&body);
        builder
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(self.left);
        if self.secondary.is_some() {
            builder.right_y_label_area_size(self.right);
        } else {
            // Room for the last x label, centred on the plot's right edge.
            builder.margin_right(MARGIN + self.right);
        }
        let (x0, x1) = self.x.range;
        let chart = builder.build_cartesian_2d(self.x.coord(), self.y.coord())?;
        let legend_font = font(LEGEND_PX);
        let Some(sec) = &self.secondary else {
            let mut chart = chart;
            self.draw_primary(&mut chart)?;
            let plot_px = chart.plotting_area().dim_in_pixel();
            let pos = legend_corner(&self.x, &[(&self.y, &self.series)], plot_px);
            return draw_legend(&mut chart, pos, legend_font);
        };

        // The secondary coordinates take over the right label area: set them up first.
        let mut chart = chart.set_secondary_coord(self.x.coord(), sec.y.coord());
        let s_fmt = |v: &f64| sec.y.label(*v);
        let desc_style = TextStyle::from(font(DESC_PX)).color(&sec.color);
        let tick_style = TextStyle::from(font(TICK_PX)).color(&sec.color);
        chart
            .configure_secondary_axes()
            .y_labels(sec.y.labels)
            .y_label_formatter(&s_fmt)
            .y_desc(sec.y.desc)
            .label_style(tick_style)
            .axis_desc_style(desc_style)
            .axis_style(sec.color)
            .draw()?;
        // Horizontal grid lines at the secondary axis's labelled ticks only.
        for v in sec.y.labelled_ticks() {
            chart
                .draw_secondary_series(LineSeries::new([(x0, v), (x1, v)], sec.color.mix(0.25)))?;
        }
        self.draw_primary(&mut chart)?;
        for s in &sec.series {
            let style = s.style();
            chart
                .draw_secondary_series(LineSeries::new(s.points.iter().copied(), style))?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 28, y)], style));
        }
        let plot_px = chart.plotting_area().dim_in_pixel();
        let groups = [(&self.y, &self.series[..]), (&sec.y, &sec.series[..])];
        let pos = legend_corner(&self.x, &groups, plot_px);
        draw_legend(&mut chart, pos, legend_font)
    }

    /// The mesh and the curves of the primary axes.
    fn draw_primary<'a, DB: DrawingBackend + 'a>(
        &self,
        chart: &mut ChartContext<
            'a,
            DB,
            Cartesian2d<Ticked<RangedCoordf64>, Ticked<RangedCoordf64>>,
        >,
    ) -> DrawResult<DB> {
        let x_fmt = |v: &f64| self.x.label(*v);
        let y_fmt = |v: &f64| self.y.label(*v);
        let mut mesh = styled_mesh(chart);
        mesh.x_labels(self.x.labels)
            .y_labels(self.y.labels)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_desc(self.x.desc)
            .y_desc(self.y.desc)
            .axis_style(BLACK);
        mesh.draw()?;
        for s in &self.series {
            let style = s.style();
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), style))?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 28, y)], style));
        }
        Ok(())
    }
}

fn draw_legend<'a, DB: DrawingBackend + 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    pos: SeriesLabelPosition,
    label_font: FontDesc<'_>,
) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .position(pos)
        .margin(12)
        .legend_area_size(36)
        .label_font(label_font)
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(120, 120, 120))
        .draw()
}

/// The corner of the plot where the legend covers the least of the curves.
///
/// The curves are rasterised onto a coarse occupancy grid of the plot (segments included,
/// not only their points), and the legend's box, estimated from its labels, is laid on
/// each corner in turn.
fn legend_corner(
    x: &Axis,
    groups: &[(&Axis, &[Series])],
    plot_px: (u32, u32),
) -> SeriesLabelPosition {
    const CELLS: usize = 64;
    let mut occupied = vec![false; CELLS * CELLS];
    let cell = |u: f64| ((u * CELLS as f64).floor().max(0.0) as usize).min(CELLS - 1);
    let norm = |v: f64, (lo, hi): (f64, f64)| ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
    let mut entries = 0usize;
    let mut widest = 0u32;
    let legend_font = font(LEGEND_PX);
    for (y, series) in groups {
        for s in series.iter() {
            entries += 1;
            widest = widest.max(legend_font.box_size(&s.label).map_or(0, |(w, _)| w));
            let uv = |&(px, py): &(f64, f64)| (norm(px, x.range), norm(py, y.range));
            let mut prev: Option<(f64, f64)> = None;
            for p in s.points.iter().map(uv) {
                let from = prev.unwrap_or(p);
                let steps = (2.0 * CELLS as f64 * (p.0 - from.0).abs().max((p.1 - from.1).abs()))
                    .ceil() as usize;
                for k in 0..=steps {
                    let f = if steps == 0 {
                        1.0
                    } else {
                        k as f64 / steps as f64
                    };
                    let (u, v) = (from.0 + f * (p.0 - from.0), from.1 + f * (p.1 - from.1));
                    occupied[cell(v) * CELLS + cell(u)] = true;
                }
                prev = Some(p);
            }
        }
    }
    // The legend's box, as plotters lays it out, plus its distance from the plot's edges.
    let w = f64::from(widest) + 36.0 + 2.0 * 12.0 + 10.0;
    let h = entries as f64 * 1.25 * LEGEND_PX + 2.0 * 12.0 + 10.0;
    let fu = (w / f64::from(plot_px.0.max(1))).min(1.0);
    let fv = (h / f64::from(plot_px.1.max(1))).min(1.0);
    let covered = |u: (f64, f64), v: (f64, f64)| {
        let (u0, u1) = (cell(u.0), cell(u.1));
        let (v0, v1) = (cell(v.0), cell(v.1));
        (v0..=v1)
            .flat_map(|r| (u0..=u1).map(move |c| r * CELLS + c))
            .filter(|&i| occupied[i])
            .count()
    };
    // In order of preference on ties.
    let candidates = [
        (
            SeriesLabelPosition::UpperRight,
            (1.0 - fu, 1.0),
            (1.0 - fv, 1.0),
        ),
        (SeriesLabelPosition::UpperLeft, (0.0, fu), (1.0 - fv, 1.0)),
        (SeriesLabelPosition::LowerRight, (1.0 - fu, 1.0), (0.0, fv)),
        (SeriesLabelPosition::LowerLeft, (0.0, fu), (0.0, fv)),
    ];
    candidates
        .into_iter()
        .min_by_key(|(_, u, v)| covered(*u, *v))
        .map_or(SeriesLabelPosition::UpperRight, |(pos, _, _)| pos)
}

// ---------------------------------------------------------------------------------------
// Fig. 5.

struct Fig5 {
    title: String,
    path: Panel,
    torque: Panel,
    error: Panel,
}

impl Fig5 {
    /// Row height of the body, left panel width.
    const ROW_H: u32 = (FIG5_SIZE.1 - TITLE_H) / 2;
    const LEFT_W: u32 = 640;

    fn new(traj: &Trajectory, n: usize, title: String) -> Result<Fig5> {
        let t = &traj.t[..n];
        let t_range = time_range(t)?;

        // (a) endpoint path, with equal scales on both axes.
        let actual = || traj.p[..n].iter().map(|p| (p[0], p[1]));
        let desired = || traj.p_ref[..n].iter().map(|p| (p[0], p[1]));
        let xr = padded(range_of(actual().chain(desired()).map(|p| p.0)), 0.05);
        let yr = padded(range_of(actual().chain(desired()).map(|p| p.1)), 0.05);
        // The label area's width is fixed from the unscaled range, so the scale stays equal.
        let left = Axis::new(yr, "y (m)", Y_LABELS).label_area_width() + 8;
        let (pw, ph) = plot_size((Self::LEFT_W, Self::ROW_H), left, RIGHT_PAD);
        let per_px = ((xr.1 - xr.0) / f64::from(pw)).max((yr.1 - yr.0) / f64::from(ph));
        let widen = |(lo, hi): (f64, f64), px: u32| {
            let (mid, half) = (0.5 * (lo + hi), 0.5 * per_px * f64::from(px));
            (mid - half, mid + half)
        };
        let path = Panel {
            caption: "(a) endpoint path".to_string(),
            x: Axis::horizontal(widen(xr, pw), "x (m)", 9, pw),
            y: Axis::new(widen(yr, ph), "y (m)", Y_LABELS),
            series: vec![
                Series {
                    label: "desired".to_string(),
                    color: REFERENCE,
                    width: 7,
                    points: thin_xy(desired(), (1.0 / per_px, 1.0 / per_px), WIDE_THIN_PX),
                },
                Series {
                    label: "actual".to_string(),
                    color: BLUE,
                    width: 2,
                    points: thin_xy(actual(), (1.0 / per_px, 1.0 / per_px), THIN_PX),
                },
            ],
            secondary: None,
            left,
            right: RIGHT_PAD,
        };

        // (b) torques.
        let tau1: Vec<f64> = traj.tau[..n].iter().map(|v| v[0]).collect();
        let tau2: Vec<f64> = traj.tau[..n].iter().map(|v| v[1]).collect();
        let y = Axis::new(
            padded(range_of(tau1.iter().chain(&tau2).copied()), 0.06),
            "torque (N·m)",
            Y_LABELS,
        );
        let left = y.label_area_width();
        let (pw, _) = plot_size((FIG5_SIZE.0 - Self::LEFT_W, Self::ROW_H), left, RIGHT_PAD);
        let columns = pw as usize;
        let torque = Panel {
            caption: "(b) control torques".to_string(),
            x: Axis::horizontal(t_range, "t (s)", X_LABELS, pw),
            y,
            series: vec![
                Series {
                    label: "τ₁ (joint 1)".to_string(),
                    color: BLUE,
                    width: 2,
                    points: decimate(t, &tau1, columns),
                },
                Series {
                    label: "τ₂ (joint 2)".to_string(),
                    color: RED,
                    width: 2,
                    points: decimate(t, &tau2, columns),
                },
            ],
            secondary: None,
            left,
            right: RIGHT_PAD,
        };

        // (c) endpoint error, a norm: the axis starts at 0.
        let e = &traj.e_xy[..n];
        let (e_lo, e_hi) = range_of(e.iter().copied());
        let er = padded((e_lo.min(0.0), e_hi), 0.06);
        let y = Axis::new((e_lo.min(0.0), er.1), "endpoint error (m)", Y_LABELS);
        let left = y.label_area_width();
        let (pw, _) = plot_size((FIG5_SIZE.0, Self::ROW_H), left, RIGHT_PAD);
        let error = Panel {
            caption: "(c) endpoint error".to_string(),
            x: Axis::horizontal(t_range, "t (s)", X_LABELS, pw),
            y,
            series: vec![Series {
                label: "‖p − p_d‖".to_string(),
                color: PURPLE,
                width: 2,
                points: decimate(t, e, pw as usize),
            }],
            secondary: None,
            left,
            right: RIGHT_PAD,
        };
        Ok(Fig5 {
            title,
            path,
            torque,
            error,
        })
    }
}

impl Draw for Fig5 {
    fn size(&self) -> (u32, u32) {
        FIG5_SIZE
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let body = title_strip(root, &self.title)?;
        let (top, bottom) = body.split_vertically(Self::ROW_H);
        let (left, right) = top.split_horizontally(Self::LEFT_W);
        self.path.draw(&left)?;
        self.torque.draw(&right)?;
        self.error.draw(&bottom)
    }
}

// ---------------------------------------------------------------------------------------
// Fig. 6.

struct Fig6 {
    title: String,
    size: (u32, u32),
    panels: Vec<Panel>,
    error: ErrorPanel,
}

/// The colours of the fingers' force errors: none is the reference's orange or the
/// pressure's green.
const FINGER_COLOURS: [RGBColor; 8] = [
    BLUE,
    RED,
    PURPLE,
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Decades the force-error axis spans at most below its top.
const ERROR_DECADES: i32 = 8;

/// Fig. 6's force-error panel: a linear time axis and a logarithmic error axis.
struct ErrorPanel {
    caption: String,
    x: Axis,
    /// The error axis's range, N, and its ticks.
    y: (f64, f64),
    y_ticks: Ticks,
    series: Vec<Series>,
    left: u32,
}

impl ErrorPanel {
    const DESC: &'static str = "|Fᵢ − r₂| (N, log)";

    fn new(t: &[f64], errors: Vec<(String, Vec<f64>)>, t_range: (f64, f64), width: u32) -> Self {
        let positive = || {
            errors
                .iter()
                .flat_map(|(_, e)| e.iter().copied())
                .filter(|v| v.is_finite() && *v > 0.0)
        };
        let (lo, hi) = positive().fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        let (k_lo, k_hi) = if hi > 0.0 {
            let top = (hi.log10() + 0.05).ceil() as i32;
            (
                ((lo.log10() - 0.05).floor() as i32).max(top - ERROR_DECADES),
                top,
            )
        } else {
            (-6, 0)
        };
        let k_lo = k_lo.min(k_hi - 1);
        let y = (10f64.powi(k_lo), 10f64.powi(k_hi));
        let y_ticks = Ticks::log(y, Y_LABELS);
        let tick_font = font(TICK_PX);
        let widest = y_ticks
            .labels
            .iter()
            .map(|l| tick_font.box_size(l).map_or(0, |(w, _)| w))
            .max()
            .unwrap_or(0);
        let left = 10 + widest + 14 + DESC_PX as u32 + 6;
        let (pw, _) = plot_size((width, FIG6_MIN_PANEL_H), left, RIGHT_PAD);
        let floored = positive().any(|v| v < y.0) || errors.iter().any(|(_, e)| e.contains(&0.0));
        let series = errors
            .into_iter()
            .enumerate()
            .map(|(i, (label, e))| {
                let e: Vec<f64> = e.iter().map(|v| v.clamp(y.0, y.1)).collect();
                Series {
                    label,
                    color: FINGER_COLOURS[i % FINGER_COLOURS.len()],
                    width: 1,
                    points: decimate(t, &e, pw as usize),
                }
            })
            .collect();
        let mut caption = "force error of each finger".to_string();
        if floored {
            caption.push_str(&format!(
                " (values below {}, and exact zeros, on the bottom edge)",
                y_ticks.label(y.0).replace(' ', "")
            ));
        }
        ErrorPanel {
            caption,
            x: Axis::horizontal(t_range, "t (s)", X_LABELS, pw),
            y,
            y_ticks,
            series,
            left,
        }
    }

    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, _) = area.dim_in_pixel();
        let body = caption_strip(area, &self.caption, w as i32 / 2)?;
        let (legend, body) = body.split_vertically(LEGEND_ROW_H);
        let entries: Vec<(String, RGBColor)> = self
            .series
            .iter()
            .map(|s| (s.label.clone(), s.color))
            .collect();
        legend_row(&legend, &entries, w as i32 / 2)?;
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .margin_right(MARGIN + RIGHT_PAD)
            .x_label_area_size(X_LABEL_H)
            .y_label_area_size(self.left)
            .build_cartesian_2d(self.x.coord(), Ticks::log_coord(self.y, &self.y_ticks))?;
        let x_fmt = |v: &f64| self.x.label(*v);
        let y_fmt = |v: &f64| self.y_ticks.label(*v);
        styled_mesh(&mut chart)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .x_desc(self.x.desc)
            .y_desc(Self::DESC)
            .axis_style(BLACK)
            .draw()?;
        for s in &self.series {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), s.style()))?;
        }
        Ok(())
    }
}

impl Fig6 {
    fn new(traj: &Trajectory, n: usize, names: &[String], title: String) -> Result<Fig6> {
        let t = &traj.t[..n];
        let t_range = time_range(t)?;
        // The fingers' panels and the force error's.
        let count = names.len() as u32 + 1;
        let size = (
            FIG6_SIZE.0,
            FIG6_SIZE.1.max(TITLE_H + count * FIG6_MIN_PANEL_H),
        );
        let panel_h = (size.1 - TITLE_H) / count;
        let f_ref = &traj.f_ref[..n];
        let (_, plot_h) = plot_size((size.0, panel_h), 0, 0);
        let labels = ((f64::from(plot_h) / FIG6_TICK_SPACING) as usize).max(3);
        let mut panels = Vec::with_capacity(names.len());
        for (i, name) in names.iter().enumerate() {
            let force = &traj.force[i][..n];
            let pressure = &traj.pressure[i][..n];
            // Force above, pressure below: the pressure is nearly proportional to the
            // force, and would hide it on a shared band.
            let fr = range_of(force.iter().chain(f_ref).copied());
            let pr = range_of(pressure.iter().copied());
            let y = Axis::banded(fr, FORCE_BAND, "force (N)", labels);
            let y2 = Axis::banded(pr, PRESSURE_BAND, "pressure (kPa)", labels);
            let (left, right) = (y.label_area_width(), y2.label_area_width());
            let (pw, ph) = plot_size((size.0, panel_h), left, right);
            let columns = pw as usize;
            let px_per_unit = (
                f64::from(pw) / (t_range.1 - t_range.0),
                f64::from(ph) / (y.range.1 - y.range.0),
            );
            let k = subscript(i + 1);
            panels.push(Panel {
                caption: format!("({}) {name}", panel_letter(i)),
                x: Axis::horizontal(t_range, "t (s)", X_LABELS, pw),
                y,
                series: vec![
                    Series {
                        label: "reference r₂".to_string(),
                        color: REFERENCE,
                        width: 7,
                        points: thin_xy(
                            decimate(t, f_ref, columns).into_iter(),
                            px_per_unit,
                            WIDE_THIN_PX,
                        ),
                    },
                    Series {
                        label: format!("force F{k}"),
                        color: BLUE,
                        width: 2,
                        points: decimate(t, force, columns),
                    },
                ],
                secondary: Some(Secondary {
                    y: y2,
                    color: GREEN,
                    series: vec![Series {
                        label: format!("pressure p{k} (right axis)"),
                        color: GREEN,
                        width: 2,
                        points: decimate(t, pressure, columns),
                    }],
                }),
                left,
                right,
            });
        }
        let errors = names
            .iter()
            .enumerate()
            .map(|(i, name)| {
                let e = traj.force[i][..n]
                    .iter()
                    .zip(f_ref)
                    .map(|(f, r)| (f - r).abs())
                    .collect();
                (format!("{name} |F{} − r₂|", subscript(i + 1)), e)
            })
            .collect();
        let mut error = ErrorPanel::new(t, errors, t_range, size.0);
        error.caption = format!("({}) {}", panel_letter(names.len()), error.caption);
        Ok(Fig6 {
            title,
            size,
            panels,
            error,
        })
    }
}

impl Draw for Fig6 {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let mut rest = title_strip(root, &self.title)?;
        let panel_h = (self.size.1 - TITLE_H) / (self.panels.len() + 1) as u32;
        for p in &self.panels {
            let (area, below) = rest.split_vertically(panel_h);
            p.draw(&area)?;
            rest = below;
        }
        self.error.draw(&rest)
    }
}

/// `a`, `b`, … `z`, then `27`, `28`, ….
fn panel_letter(i: usize) -> String {
    match u8::try_from(i) {
        Ok(k) if k < 26 => char::from(b'a' + k).to_string(),
        _ => (i + 1).to_string(),
    }
}

fn subscript(k: usize) -> String {
    const DIGITS: [char; 10] = ['₀', '₁', '₂', '₃', '₄', '₅', '₆', '₇', '₈', '₉'];
    k.to_string()
        .chars()
        .map(|c| c.to_digit(10).map_or(c, |d| DIGITS[d as usize]))
        .collect()
}

// ---------------------------------------------------------------------------------------
// Ranges, ticks, decimation.

/// The first and last time, which must increase.
fn time_range(t: &[f64]) -> Result<(f64, f64)> {
    match (t.first(), t.last()) {
        (Some(&a), Some(&b)) if b > a => Ok((a, b)),
        _ => Err(anyhow!("the trajectory's time does not increase")),
    }
}

/// Values are drawn within ±`BIG`, so that padded ranges stay finite and every point maps
/// to a pixel inside the axes (plotters overflows on points far outside them).
const BIG: f64 = 1e250;

/// A point clamped to ±[`BIG`].
fn clamped((x, y): (f64, f64)) -> (f64, f64) {
    (x.clamp(-BIG, BIG), y.clamp(-BIG, BIG))
}

/// The smallest and largest finite value (`(0, 1)` if there is none), within ±[`BIG`].
fn range_of(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo <= hi {
        (lo.clamp(-BIG, BIG), hi.clamp(-BIG, BIG))
    } else {
        (0.0, 1.0)
    }
}

/// `range` widened by `frac` of its span on each side; a flat range is opened up.
pub(crate) fn padded((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 1e-12 * lo.abs().max(hi.abs()) && span > f64::MIN_POSITIVE {
        (lo - frac * span, hi + frac * span)
    } else {
        let d = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - d, hi + d)
    }
}

/// The tick values plotters draws on an `f64` axis.
fn key_points((lo, hi): (f64, f64), labels: usize) -> Vec<f64> {
    RangedCoordf64::from(lo..hi).key_points(labels)
}

/// An `f64` axis, linear or logarithmic, whose tick marks, grid lines and labels are exactly
/// the given ticks: plotters' own key points are replaced, so no tick mark goes unlabelled
/// and no label is computed for a tick the formatter was not made for.
#[derive(Debug, Clone)]
pub(crate) struct Ticked<R> {
    inner: R,
    ticks: Vec<f64>,
}

impl<R: Ranged<ValueType = f64>> Ranged for Ticked<R> {
    type ValueType = f64;
    type FormatOption = DefaultFormatting;
    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }
    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Bold points are the ticks; the light (fine grid) points are none.
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }
    fn axis_pixel_range(&self, limit: (i32, i32)) -> std::ops::Range<i32> {
        self.inner.axis_pixel_range(limit)
    }
}

/// An axis's ticks and their labels, made once from the range as drawn: every tick has a
/// label, the labels of one axis share one format and are distinct.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    pub(crate) values: Vec<f64>,
    pub(crate) labels: Vec<String>,
}

impl Ticks {
    /// At most `max` ticks of a linear axis on `range` (plotters' round steps), labelled by
    /// one [`TickFormat`].
    pub(crate) fn linear(range: (f64, f64), max: usize) -> Ticks {
        let values = key_points(range, max);
        let mut f = TickFormat::for_ticks(&values, range);
        loop {
            let labels: Vec<String> = values.iter().map(|v| f.format(*v)).collect();
            let mut sorted = labels.clone();
            sorted.sort();
            sorted.dedup();
            // A step of 2.5 × 10ᵏ needs a decimal more than its exponent says.
            if sorted.len() == labels.len() || f.decimals >= 9 {
                return Ticks { values, labels };
            }
            f.decimals += 1;
        }
    }

    /// The ticks of a count (evaluations, runs): whole numbers only, at most `max`.
    pub(crate) fn integers((lo, hi): (f64, f64), max: usize) -> Ticks {
        let span = (hi - lo).max(1.0);
        let mut step = 1.0f64;
        'search: for e in 0..18 {
            for m in [1.0, 2.0, 5.0] {
                step = m * 10f64.powi(e);
                if span / step <= max.max(2) as f64 - 1.0 {
                    break 'search;
                }
            }
        }
        let first = (lo / step).ceil() * step;
        let values: Vec<f64> = (0..)
            .map(|k| first + f64::from(k) * step)
            .take_while(|v| *v <= hi)
            .take(max.max(2))
            .collect();
        let labels = values.iter().map(|v| format!("{v:.0}")).collect();
        Ticks { values, labels }
    }

    /// The ticks of a logarithmic axis on `(lo, hi)`, `0 < lo < hi`: the powers of ten if at
    /// least three fall in the range (every second, third, … decade if more than `max`),
    /// else 1, 2, 5 × 10ᵏ, else 1, 2, …, 9 × 10ᵏ, else (a range narrower than a factor of
    /// about two) linear ticks. Labelled `10ᵏ` / `m×10ᵏ`, or as plain decimals when every
    /// tick lies in [10⁻³, 10⁴).
    pub(crate) fn log((lo, hi): (f64, f64), max: usize) -> Ticks {
        let (k0, k1) = (
            (lo.log10() - 1e-9).floor() as i32,
            (hi.log10() + 1e-9).ceil() as i32,
        );
        let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
        let with = |mantissas: &[f64]| -> Vec<f64> {
            (k0..=k1)
                .flat_map(|k| mantissas.iter().map(move |m| m * 10f64.powi(k)))
                .filter(|v| inside(*v))
                .collect()
        };
        let mut values = with(&[1.0]);
        if values.len() > max.max(3) {
            let stride = values.len().div_ceil(max.max(3));
            values = values.into_iter().step_by(stride).collect();
        }
        if values.len() < 3 {
            values = with(&[1.0, 2.0, 5.0]);
        }
        if values.len() < 3 {
            values = with(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        }
        if values.len() < 2 || values.len() > max.max(3) {
            return Ticks::linear((lo, hi), max.min(6));
        }
        let plain = values.iter().all(|v| (1e-3..1e4).contains(v));
        let labels = values
            .iter()
            .map(|&v| {
                if plain {
                    // Shortest decimal of the value at 6 significant digits.
                    let k = (v.log10() + 1e-9).floor() as i32;
                    let d = (5 - k).clamp(0, 9) as usize;
                    let s = format!("{v:.d$}");
                    let s = if s.contains('.') {
                        s.trim_end_matches('0').trim_end_matches('.').to_string()
                    } else {
                        s
                    };
                    s
                } else {
                    let k = (v.log10() + 1e-9).floor() as i32;
                    let m = v / 10f64.powi(k);
                    if (m - 1.0).abs() < 1e-6 {
                        format!("10{}", superscript(k))
                    } else {
                        format!("{}×10{}", (m * 1e6).round() / 1e6, superscript(k))
                    }
                }
            })
            .collect();
        Ticks { values, labels }
    }

    /// No ticks: an axis whose range holds no data.
    pub(crate) fn none() -> Ticks {
        Ticks {
            values: Vec::new(),
            labels: Vec::new(),
        }
    }

    /// The ticks inside `[lo, hi]` only.
    pub(crate) fn within(self, lo: f64, hi: f64) -> Ticks {
        let (values, labels) = self
            .values
            .into_iter()
            .zip(self.labels)
            .filter(|(v, _)| *v >= lo && *v <= hi)
            .unzip();
        Ticks { values, labels }
    }

    /// The label of the tick at `v` (empty for a value that is not a tick).
    pub(crate) fn label(&self, v: f64) -> String {
        self.values
            .iter()
            .position(|t| (t - v).abs() <= 1e-9 * t.abs().max(v.abs()).max(f64::MIN_POSITIVE))
            .map_or(String::new(), |i| self.labels[i].clone())
    }

    /// A linear coordinate on `range` with these ticks.
    pub(crate) fn coord(&self, (lo, hi): (f64, f64)) -> Ticked<RangedCoordf64> {
        Ticked {
            inner: RangedCoordf64::from(lo..hi),
            ticks: self.values.clone(),
        }
    }

    /// A logarithmic coordinate on `range` with these ticks.
    pub(crate) fn log_coord((lo, hi): (f64, f64), ticks: &Ticks) -> Ticked<LogCoord<f64>> {
        Ticked {
            inner: (lo..hi).log_scale().into(),
            ticks: ticks.values.clone(),
        }
    }
}

/// A consistent format for an axis's tick labels: fixed decimals from the tick step, or a
/// mantissa × 10ᵉ with a common exponent for small or large values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TickFormat {
    decimals: usize,
    exponent: Option<i32>,
    zero: f64,
}

impl TickFormat {
    #[cfg(test)]
    pub(crate) fn new(range: (f64, f64), labels: usize) -> TickFormat {
        TickFormat::for_ticks(&key_points(range, labels), range)
    }

    /// The format of the given ticks of an axis on `range`.
    pub(crate) fn for_ticks(ticks: &[f64], range: (f64, f64)) -> TickFormat {
        let step = match ticks {
            [a, b, ..] => (b - a).abs(),
            _ => (range.1 - range.0).abs(),
        };
        let largest = ticks
            .iter()
            .chain([&range.0, &range.1])
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let step_exp = if step > 0.0 && step.is_finite() {
            (step.log10() + 1e-9).floor() as i32
        } else {
            0
        };
        let zero = step * 1e-6;
        if largest > 0.0 && largest.is_finite() && !(1e-2..1e5).contains(&largest) {
            let e = (largest.log10() + 1e-9).floor() as i32;
            TickFormat {
                decimals: (e - step_exp).clamp(0, 6) as usize,
                exponent: Some(e),
                zero,
            }
        } else {
            TickFormat {
                decimals: (-step_exp).clamp(0, 9) as usize,
                exponent: None,
                zero,
            }
        }
    }

    pub(crate) fn format(&self, v: f64) -> String {
        let v = if v.abs() <= self.zero { 0.0 } else { v };
        let d = self.decimals;
        match self.exponent {
            None => format!("{v:.d$}").replace('-', "−"),
            Some(_) if v == 0.0 => "0".to_string(),
            Some(e) => {
                let m = v / 10f64.powi(e);
                format!("{m:.d$}×10{}", superscript(e)).replace('-', "−")
            }
        }
    }
}

pub(crate) fn superscript(e: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    e.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            c => c.to_digit(10).map_or(c, |d| DIGITS[d as usize]),
        })
        .collect()
}

/// M4 decimation of a time series to `columns` buckets of consecutive samples: each
/// bucket keeps its first, smallest, largest and last sample, in time order, so the line
/// drawn through them covers the same pixels as the full series (peaks included).
/// Non-finite samples are skipped.
pub(crate) fn decimate(t: &[f64], y: &[f64], columns: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(y.len());
    let columns = columns.max(1);
    let finite = |k: &usize| t[*k].is_finite() && y[*k].is_finite();
    if n <= 4 * columns {
        return (0..n)
            .filter(finite)
            .map(|k| clamped((t[k], y[k])))
            .collect();
    }
    let mut out = Vec::with_capacity(4 * columns);
    for b in 0..columns {
        let (lo, hi) = (b * n / columns, (b + 1) * n / columns);
        let mut keep = [usize::MAX; 4];
        for k in (lo..hi).filter(finite) {
            if keep[0] == usize::MAX {
                keep = [k; 4];
            }
            if y[k] < y[keep[1]] {
                keep[1] = k;
            }
            if y[k] > y[keep[2]] {
                keep[2] = k;
            }
            keep[3] = k;
        }
        if keep[0] == usize::MAX {
            continue;
        }
        keep.sort_unstable();
        let mut last = usize::MAX;
        for k in keep {
            if k != last {
                out.push(clamped((t[k], y[k])));
                last = k;
            }
        }
    }
    out
}

/// Thins a plane curve: keeps a point only when it lies at least `tol_px` pixels from the
/// last kept one (at `px_per_unit` pixels per unit along x and y), and always the last
/// point. Non-finite points are skipped.
fn thin_xy(
    points: impl Iterator<Item = (f64, f64)>,
    (sx, sy): (f64, f64),
    tol_px: f64,
) -> Vec<(f64, f64)> {
    let tol2 = tol_px * tol_px;
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut pending = None;
    for p in points
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .map(clamped)
    {
        match out.last() {
            Some(q) if ((p.0 - q.0) * sx).powi(2) + ((p.1 - q.1) * sy).powi(2) < tol2 => {
                pending = Some(p)
            }
            _ => {
                out.push(p);
                pending = None;
            }
        }
    }
    out.extend(pending);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use armhand::simulation::{simulate, Trajectory};

    /// The default scenario and its run, simulated once for all tests.
    fn paper_run() -> &'static (Scenario, Trajectory) {
        static RUN: OnceLock<(Scenario, Trajectory)> = OnceLock::new();
        RUN.get_or_init(|| {
            let sc = Scenario::paper();
            let mut traj = Trajectory::for_scenario(&sc);
            simulate(&sc, &mut traj);
            (sc, traj)
        })
    }

    /// Checks the PNG signature, decodes the image and returns it.
    fn decode(png: &[u8]) -> image::RgbImage {
        const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];
        assert!(png.starts_with(&SIGNATURE), "not a PNG");
        image::load_from_memory_with_format(png, image::ImageFormat::Png)
            .expect("the PNG decodes")
            .to_rgb8()
    }

    /// The number of dark pixels (text, axes) in a rectangle.
    fn ink(img: &image::RgbImage, (x0, y0, x1, y1): (u32, u32, u32, u32)) -> usize {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&c| c < 100))
            .count()
    }

    fn truncated(traj: &Trajectory, n: usize) -> Trajectory {
        Trajectory {
            t: traj.t[..n].to_vec(),
            q: traj.q[..n].to_vec(),
            q_ref: traj.q_ref[..n].to_vec(),
            p: traj.p[..n].to_vec(),
            p_ref: traj.p_ref[..n].to_vec(),
            e_xy: traj.e_xy[..n].to_vec(),
            tau: traj.tau[..n].to_vec(),
            f_ref: traj.f_ref[..n].to_vec(),
            force: traj.force.iter().map(|f| f[..n].to_vec()).collect(),
            pressure: traj.pressure.iter().map(|p| p[..n].to_vec()).collect(),
        }
    }

    #[test]
    fn fig5_renders_the_paper_run() {
        let (sc, traj) = paper_run();
        let fig = fig5(traj, sc).unwrap();
        let img = decode(&fig.png);
        assert_eq!(img.dimensions(), FIG5_SIZE);
        // The title strip holds rendered text: the embedded font works without system fonts.
        assert!(ink(&img, (0, 0, FIG5_SIZE.0, TITLE_H)) > 500);
        assert!(fig.svg.starts_with("<svg"));
        assert!(fig.svg.trim_end().ends_with("</svg>"));
        for label in [
            "x (m)",
            "y (m)",
            "t (s)",
            "torque (N·m)",
            "endpoint error (m)",
            "desired",
            "actual",
            "τ₁ (joint 1)",
            "τ₂ (joint 2)",
            "(a) endpoint path",
            "(b) control torques",
            "(c) endpoint error",
            "×10⁻⁴",
            "“paper”",
        ] {
            assert!(fig.svg.contains(label), "the SVG lacks {label:?}");
        }
        assert!(fig.svg.contains(&format!("font-family=\"{FONT}\"")));
        // Huge values do not break the layout.
        let mut huge = truncated(traj, 100);
        huge.tau[50] = armhand::operators::signal::Vec2::new(1e300, -1e300);
        assert!(fig5(&huge, sc).is_ok());
        assert!(!fig.svg.contains("run stopped"));
    }

    #[test]
    fn fig6_renders_the_paper_run() {
        let (sc, traj) = paper_run();
        let fig = fig6(traj, sc).unwrap();
        let img = decode(&fig.png);
        assert_eq!(img.dimensions(), FIG6_SIZE);
        assert!(ink(&img, (0, 0, FIG6_SIZE.0, TITLE_H)) > 500);
        for label in [
            "force (N)",
            "pressure (kPa)",
            "t (s)",
            "(a) thumb",
            "(b) index",
            "(c) middle",
            "reference r₂",
            "force F₁",
            "pressure p₃ (right axis)",
        ] {
            assert!(fig.svg.contains(label), "the SVG lacks {label:?}");
        }
        // One right-axis description per panel, and no primary labels repeated there.
        assert_eq!(fig.svg.matches(">\npressure (kPa)\n<").count(), 3);
        assert_eq!(fig.svg.matches(">\nforce (N)\n<").count(), 3);
    }

    #[test]
    fn short_and_empty_trajectories_do_not_panic() {
        let (sc, traj) = paper_run();
        for n in [0, 1] {
            let short = truncated(traj, n);
            let f5 = fig5(&short, sc).unwrap();
            let f6 = fig6(&short, sc).unwrap();
            assert_eq!(decode(&f5.png).dimensions(), FIG5_SIZE);
            assert_eq!(decode(&f6.png).dimensions(), FIG6_SIZE);
            assert!(f5.svg.contains("nothing to plot"));
            assert!(f6.svg.contains("nothing to plot"));
        }
        // Two samples, and a run cut short, are plotted.
        for n in [2, 1234] {
            let short = truncated(traj, n);
            let f5 = fig5(&short, sc).unwrap();
            let f6 = fig6(&short, sc).unwrap();
            assert!(f5.svg.contains("run stopped at"));
            assert!(f5.svg.contains("endpoint error (m)"));
            assert!(f6.svg.contains("force (N)"));
        }
        // Time that does not increase is an error, not a panic.
        let mut frozen = truncated(traj, 10);
        frozen.t = vec![0.0; 10];
        assert!(fig5(&frozen, sc).is_err());
        assert!(fig6(&frozen, sc).is_err());
    }

    #[test]
    fn flat_signals_and_any_finger_count_are_plotted() {
        let (sc, traj) = paper_run();
        let mut odd = truncated(traj, 500);
        odd.e_xy.iter_mut().for_each(|v| *v = 0.0);
        odd.tau
            .iter_mut()
            .for_each(|v| *v = armhand::operators::signal::Vec2::new(1.0, 1.0));
        let f5 = fig5(&odd, sc).unwrap();
        assert!(f5.svg.contains("endpoint error (m)"));
        // Fingers beyond the scenario's are named by number; the figure grows.
        odd.force = vec![odd.force[0].clone(); 5];
        odd.pressure = vec![vec![2.0; 500]; 5];
        let f6 = fig6(&odd, sc).unwrap();
        assert!(f6.svg.contains("(e) finger 5"));
        let (w, h) = decode(&f6.png).dimensions();
        assert_eq!(w, FIG6_SIZE.0);
        assert!(h >= TITLE_H + 5 * FIG6_MIN_PANEL_H);
        // One finger.
        odd.force.truncate(1);
        odd.pressure.truncate(1);
        assert!(fig6(&odd, sc).unwrap().svg.contains("(a) thumb"));
        // More than a scenario may have is an error.
        odd.force = vec![odd.force[0].clone(); MAX_FINGERS + 1];
        odd.pressure = vec![odd.force[0].clone(); MAX_FINGERS + 1];
        assert!(fig6(&odd, sc).is_err());
        // No fingers at all.
        odd.force.clear();
        odd.pressure.clear();
        assert!(fig6(&odd, sc).unwrap().svg.contains("no fingers"));
    }

    #[test]
    fn decimation_keeps_extremes_and_ends() {
        let t: Vec<f64> = (0..10_000).map(f64::from).collect();
        let mut y = vec![0.0; 10_000];
        y[4321] = 5.0;
        y[777] = -3.0;
        let d = decimate(&t, &y, 100);
        assert!(d.len() <= 400);
        assert!(d.contains(&(4321.0, 5.0)) && d.contains(&(777.0, -3.0)));
        assert_eq!(d.first(), Some(&(0.0, 0.0)));
        assert_eq!(d.last(), Some(&(9999.0, 0.0)));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        // Short series are kept whole.
        assert_eq!(decimate(&t[..300], &y[..300], 100).len(), 300);
    }

    #[test]
    fn thinning_keeps_the_shape_within_tolerance() {
        let pts: Vec<(f64, f64)> = (0..=1000)
            .map(|k| {
                let s = f64::from(k) / 1000.0;
                (s, s * s)
            })
            .collect();
        let thin = thin_xy(pts.iter().copied(), (100.0, 100.0), 2.0);
        assert!(thin.len() < 150, "{}", thin.len());
        assert_eq!(thin.first(), pts.first());
        assert_eq!(thin.last(), pts.last());
        for w in thin.windows(2) {
            let d = ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt() * 100.0;
            assert!(d >= 2.0 || w[1] == *pts.last().unwrap());
            assert!(d < 2.5, "{d}");
        }
    }

    #[test]
    fn tick_labels() {
        let f = TickFormat::new((0.0, 9.2e-4), 8);
        assert_eq!(f.exponent, Some(-4));
        assert_eq!(f.format(0.0), "0");
        assert_eq!(f.format(2e-4), "2×10⁻⁴");
        assert_eq!(TickFormat::new((-2.9, 2.5), 8).format(-1e-17), "0");
        assert_eq!(TickFormat::new((0.0, 12.0), 13).format(4.0), "4");
        // Every axis's labels are distinct and read back as their values.
        let ranges = [
            (-2.9, 2.5),
            (0.0, 0.6),
            (0.03, 0.42),
            (0.3, 5.4),
            (0.0, 9.2e-4),
            (-1.1e-6, 0.1e-6),
            (1e5, 3e6),
        ];
        for range in ranges {
            let f = TickFormat::new(range, 8);
            let ticks = key_points(range, 8);
            let labels: Vec<String> = ticks.iter().map(|v| f.format(*v)).collect();
            let step = ticks[1] - ticks[0];
            for (v, l) in ticks.iter().zip(&labels) {
                let (m, e) = l.split_once("×10").unwrap_or((l, ""));
                let e: String = e
                    .chars()
                    .map(|c| match c {
                        '⁻' => '-',
                        c => {
                            let d = "⁰¹²³⁴⁵⁶⁷⁸⁹".chars().position(|d| d == c).unwrap();
                            char::from_digit(d as u32, 10).unwrap()
                        }
                    })
                    .collect();
                let read = m.replace('−', "-").parse::<f64>().unwrap()
                    * 10f64.powi(e.parse().unwrap_or(0));
                assert!((read - v).abs() < 0.01 * step, "{l} for {v} in {range:?}");
            }
            let mut unique = labels.clone();
            unique.dedup();
            assert_eq!(unique, labels, "{range:?}");
        }
    }

    /// The value a tick label reads as (`−1.5`, `2×10⁻⁴`, `10⁻³`).
    fn read_label(l: &str) -> f64 {
        let sup = |e: &str| -> i32 {
            e.chars()
                .map(|c| match c {
                    '⁻' => '-',
                    c => {
                        let d = "⁰¹²³⁴⁵⁶⁷⁸⁹".chars().position(|d| d == c).unwrap();
                        char::from_digit(d as u32, 10).unwrap()
                    }
                })
                .collect::<String>()
                .parse()
                .unwrap()
        };
        let l = l.replace('−', "-");
        match l.split_once("×10") {
            Some((m, e)) => m.parse::<f64>().unwrap() * 10f64.powi(sup(e)),
            None if l.starts_with("10") && l.chars().nth(2).is_some_and(|c| !c.is_ascii()) => {
                10f64.powi(sup(&l[2..]))
            }
            None => l.parse().unwrap(),
        }
    }

    /// Every tick has a label, the labels are distinct, and each reads back as its tick
    /// (to `tol` of the step).
    fn assert_readable(t: &Ticks, what: &str) {
        assert_eq!(t.values.len(), t.labels.len(), "{what}");
        assert!(t.values.len() >= 2, "{what}: {t:?}");
        let mut unique = t.labels.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(
            unique.len(),
            t.labels.len(),
            "{what}: duplicated labels {:?}",
            t.labels
        );
        let step = (t.values[1] - t.values[0]).abs();
        for (v, l) in t.values.iter().zip(&t.labels) {
            let read = read_label(l);
            assert!(
                (read - v).abs() <= 0.01 * step.min(v.abs().max(step)),
                "{what}: {l} for {v}"
            );
        }
    }

    #[test]
    fn every_axis_kind_labels_each_tick_distinctly() {
        // The sweep's scatter panels: the error axis from 0 to the largest error, for many
        // largest errors; the old formatter, made for 5 labels on [0, top] and applied to
        // the 7 ticks of the whole axis (strips included), repeated labels for some.
        let mut old_repeats = 0;
        for k in 1..3000 {
            let top = f64::from(k) * 1.3e-7 * 1.04;
            let t = Ticks::linear((0.0, top), 5).within(0.0, top);
            assert_readable(&t, &format!("scatter top {top:e}"));
            let old = TickFormat::new((0.0, top), 5);
            let drawn: Vec<String> = key_points((-0.13 * top, 1.16 * top), 7)
                .iter()
                .filter(|v| (-1e-12 * top..=top).contains(*v))
                .map(|v| old.format(*v))
                .collect();
            if drawn.windows(2).any(|w| w[0] == w[1]) {
                old_repeats += 1;
            }
        }
        assert!(old_repeats > 0, "the old scatter labels never repeat here");
        for range in [
            (-2.9, 2.5),
            (0.0, 0.6),
            (0.0, 12.0),
            (0.0, 9.2e-4),
            (-1.1e-6, 0.1e-6),
            (1e5, 3e6),
            (100.0, 1600.0),
            (2.05, 2.95),
            (0.0, 8000.0),
            (0.0, 0.25),
            (0.0, 2.5e-4),
        ] {
            for max in [4, 5, 6, 8, 13] {
                assert_readable(&Ticks::linear(range, max), &format!("{range:?}/{max}"));
            }
        }
        for range in [
            (1e-9, 1e-1),
            (1e-18, 1e-1),
            (0.2 / 1.25, 0.7 * 1.25),
            (0.58 / 1.25, 0.98 * 1.25),
            (1.8e-4 / 1.25, 5.5e-4 * 1.25),
            (1e-3, 1.0),
            (3.0, 4.0),
        ] {
            let t = Ticks::log(range, 8);
            assert_readable(&t, &format!("log {range:?}"));
            assert!(t
                .values
                .iter()
                .all(|v| *v >= range.0 * 0.999 && *v <= range.1 * 1.001));
            assert!(t.values.len() <= 8, "{t:?}");
        }
        for n in [1.0, 8.0, 40.0, 400.0, 4000.0] {
            let t = Ticks::integers((0.0, n), 13);
            assert!(t.labels.iter().all(|l| !l.contains('.')), "{t:?}");
            if n > 1.0 {
                assert_readable(&t, &format!("0..{n}"));
            }
        }
        // A banded axis has marks only where it has labels.
        let a = Axis::banded((0.05, 0.4), FORCE_BAND, "force (N)", 30);
        assert_readable(&a.ticks, "banded");
        assert!(a.ticks.values.iter().all(|v| (0.0..=0.45).contains(v)));
    }

    #[test]
    fn fig6_labels_every_tick_and_has_the_force_error() {
        let (sc, traj) = paper_run();
        let fig = fig6(traj, sc).unwrap();
        assert!(fig.svg.contains("(d) force error of each finger"));
        assert!(fig.svg.contains("thumb |F₁ − r₂|"));
        assert!(!fig.svg.contains("F_ref"));
        // Every tick mark of a panel's axes has its label: the figure's number of tick
        // labels equals what the panels' tick lists hold.
        let sub: Fig6 = {
            let n = traj.t.len();
            let names = ["thumb", "index", "middle"].map(String::from);
            Fig6::new(traj, n, &names, String::new()).unwrap()
        };
        for p in &sub.panels {
            assert!(p.y.ticks.labels.iter().all(|l| !l.is_empty()));
            let sec = p.secondary.as_ref().unwrap();
            assert!(sec.y.ticks.values.len() >= 3, "{:?}", sec.y.ticks);
        }
        assert!(sub.error.y_ticks.values.len() >= 3);
    }

    #[test]
    fn banded_axes_label_only_their_band() {
        let a = Axis::banded((0.05, 0.4), FORCE_BAND, "force (N)", 8);
        let (lo, hi) = a.range;
        let frac = |v: f64| (v - lo) / (hi - lo);
        assert!((frac(0.05) - FORCE_BAND.0).abs() < 1e-9);
        assert!((frac(0.4) - FORCE_BAND.1).abs() < 1e-9);
        let labelled: Vec<f64> = a.labelled_ticks().collect();
        assert!(labelled.len() >= 3);
        assert!(labelled.iter().all(|&v| (0.0..=0.45).contains(&v)));
        assert_eq!(a.label(lo), "");
    }
}
