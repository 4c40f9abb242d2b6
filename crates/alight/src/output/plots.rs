//! The plots of a trial, after Figs. 17–19 of the paper, each written as PNG and SVG by the same
//! drawing code:
//!
//! - `top_view` (Fig. 17): the arena, the track's centre line, the car's and the UAV's paths with
//!   start and touchdown markers; metres, equal aspect ratio.
//! - `height_phase` (Fig. 18): the UAV's height, its MPC reference and the pad's height over time,
//!   on coloured bands of the state-machine phases.
//! - `tracking_error` (Fig. 19): the horizontal UAV–car distance and the estimate's error over
//!   time, log scale, on the same phase bands.
//!
//! Text uses the bundled DejaVu Sans (`assets/DejaVuSans.ttf`, Bitstream Vera licence beside it),
//! registered with plotters as `sans-serif`. The legend of every plot sits in a panel to the
//! right of the chart, so it never hides data.

use super::{create_dir, OutputError};
use alight_harness::log::{LogRow, TrialLog};
use alight_msgs::road::Track;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Size of every plot, pixels (PNG) or user units (SVG).
pub const PLOT_SIZE: (u32, u32) = (1200, 800);

/// File stems of the plots, in the order [`write_plots`] writes them.
pub const PLOT_STEMS: [&str; 3] = ["top_view", "height_phase", "tracking_error"];

/// Half-extents of the arena (90 × 60 m, centred at the origin), m.
const ARENA_HALF: (f64, f64) = (45.0, 30.0);

/// At most this many points of a trajectory are drawn (evenly strided; the last always is).
const MAX_POINTS: usize = 6000;

/// Lower bound of the tracking-error axis, m (smaller distances are drawn on it).
const MIN_LOG_ERROR_M: f64 = 1e-3;

/// The phase name whose first row is the touchdown.
const LANDED_PHASE: &str = "landed";

const FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
const FONT: &str = "sans-serif";

const UAV_COLOUR: RGBColor = RGBColor(20, 90, 200);
const CAR_COLOUR: RGBColor = RGBColor(210, 40, 30);
const TRACK_COLOUR: RGBColor = RGBColor(190, 190, 190);
const REF_COLOUR: RGBColor = RGBColor(90, 90, 90);
const ESTIMATE_COLOUR: RGBColor = RGBColor(235, 140, 0);
const GRID_COLOUR: RGBColor = RGBColor(232, 232, 232);

/// Colours of the phases, by index (repeating after ten).
const PHASE_COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Opacity of the phase bands.
const BAND_ALPHA: f64 = 0.22;

/// Width of the legend panel right of each chart, px.
const LEGEND_WIDTH: u32 = 320;
/// Height of the x label area (tick labels and axis name), px.
const X_LABEL_AREA: u32 = 60;
/// Width of the y label area, px.
const Y_LABEL_AREA: u32 = 75;

/// The error of drawing on backend `DB`.
type DrawError<DB> = DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>;
/// The result of drawing on backend `DB`.
type DrawResult<DB> = Result<(), DrawError<DB>>;
/// A drawing area in pixel coordinates.
type Area<DB> = DrawingArea<DB, Shift>;

/// Writes the three plots of `log` into `dir` (created if needed), each as `STEM.png` and
/// `STEM.svg` with the stems of [`PLOT_STEMS`]; returns the files written (PNG then SVG per
/// plot). `track`, when given, is drawn as the centre line in the top view.
///
/// # Errors
/// [`OutputError::EmptyLog`] for a log without rows (before any file is written);
/// [`OutputError::CreateDir`] when `dir` cannot be created; [`OutputError::Plot`] naming the file
/// when a plot cannot be drawn or saved; [`OutputError::Font`] if the bundled font is unusable.
pub fn write_plots(
    log: &TrialLog,
    track: Option<&Track>,
    dir: &Path,
) -> Result<Vec<PathBuf>, OutputError> {
    if log.rows.is_empty() {
        return Err(OutputError::EmptyLog {
            scenario: log.scenario.clone(),
            seed: log.seed,
        });
    }
    register_font()?;
    create_dir(dir)?;
    let data = PlotData::new(log, track);
    let mut files = Vec::with_capacity(2 * PLOT_STEMS.len());
    for plot in [Plot::TopView, Plot::HeightPhase, Plot::TrackingError] {
        files.extend(render(plot, &data, dir)?);
    }
    Ok(files)
}

/// Registers the bundled font as `sans-serif` (once per process).
fn register_font() -> Result<(), OutputError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(OutputError::Font)
    }
}

/// The three plots.
#[derive(Debug, Clone, Copy)]
enum Plot {
    TopView,
    HeightPhase,
    TrackingError,
}

impl Plot {
    fn stem(self) -> &'static str {
        match self {
            Plot::TopView => PLOT_STEMS[0],
            Plot::HeightPhase => PLOT_STEMS[1],
            Plot::TrackingError => PLOT_STEMS[2],
        }
    }

    fn draw<DB: DrawingBackend>(
        self,
        root: &DrawingArea<DB, Shift>,
        d: &PlotData,
    ) -> DrawResult<DB> {
        root.fill(&WHITE)?;
        match self {
            Plot::TopView => draw_top_view(root, d),
            Plot::HeightPhase => draw_height_phase(root, d),
            Plot::TrackingError => draw_tracking_error(root, d),
        }?;
        root.present()
    }
}

/// Draws `plot` to `dir/STEM.png` and `dir/STEM.svg`.
fn render(plot: Plot, data: &PlotData, dir: &Path) -> Result<[PathBuf; 2], OutputError> {
    let png = dir.join(format!("{}.png", plot.stem()));
    {
        let root = BitMapBackend::new(&png, PLOT_SIZE).into_drawing_area();
        plot.draw(&root, data).map_err(|e| plot_error(&png, &e))?;
    }
    let svg = dir.join(format!("{}.svg", plot.stem()));
    {
        let root = SVGBackend::new(&svg, PLOT_SIZE).into_drawing_area();
        plot.draw(&root, data).map_err(|e| plot_error(&svg, &e))?;
    }
    Ok([png, svg])
}

fn plot_error<E: std::error::Error + Send + Sync>(
    path: &Path,
    e: &DrawingAreaErrorKind<E>,
) -> OutputError {
    OutputError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// A stretch of constant phase, `[t0, t1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Band {
    t0: f64,
    t1: f64,
    phase: u8,
}

/// What the plots need, derived once from the log.
struct PlotData<'a> {
    log: &'a TrialLog,
    track: Option<&'a Track>,
    /// The rows drawn (at most [`MAX_POINTS`]).
    rows: Vec<&'a LogRow>,
    /// Stretches of constant phase, in time order, from all rows.
    bands: Vec<Band>,
    /// The phases that occur, in index order.
    phases: Vec<u8>,
    /// Time span of the log, s (never empty).
    t_range: (f64, f64),
    /// The UAV's position at touchdown (first row of [`LANDED_PHASE`]), if it landed.
    touchdown: Option<[f64; 2]>,
}

impl<'a> PlotData<'a> {
    fn new(log: &'a TrialLog, track: Option<&'a Track>) -> Self {
        let stride = log.rows.len().div_ceil(MAX_POINTS).max(1);
        let mut rows: Vec<&LogRow> = log.rows.iter().step_by(stride).collect();
        if let (Some(last), Some(drawn)) = (log.rows.last(), rows.last()) {
            if !std::ptr::eq(last, *drawn) {
                rows.push(last);
            }
        }

        let mut bands: Vec<Band> = Vec::new();
        for row in log.rows.iter().filter(|r| r.t_s.is_finite()) {
            match bands.last_mut() {
                Some(b) if b.phase == row.phase => b.t1 = row.t_s,
                Some(b) => {
                    b.t1 = row.t_s;
                    bands.push(Band {
                        t0: row.t_s,
                        t1: row.t_s,
                        phase: row.phase,
                    });
                }
                None => bands.push(Band {
                    t0: row.t_s,
                    t1: row.t_s,
                    phase: row.phase,
                }),
            }
        }
        let mut phases: Vec<u8> = bands.iter().map(|b| b.phase).collect();
        phases.sort_unstable();
        phases.dedup();

        let t_range = padded_range(finite_bounds(log.rows.iter().map(|r| r.t_s)), 0.0, 1.0);
        let landed = log.phase_names.iter().position(|n| *n == LANDED_PHASE);
        let touchdown = landed.and_then(|idx| {
            log.rows
                .iter()
                .find(|r| usize::from(r.phase) == idx)
                .map(|r| [r.uav_p[0], r.uav_p[1]])
        });
        PlotData {
            log,
            track,
            rows,
            bands,
            phases,
            t_range,
            touchdown,
        }
    }

    fn phase_name(&self, phase: u8) -> String {
        match self.log.phase_names.get(usize::from(phase)) {
            Some(name) => (*name).to_string(),
            None => format!("phase_{phase}"),
        }
    }

    fn title(&self, what: &str) -> String {
        format!(
            "{what} — scenario \"{}\", seed {}",
            self.log.scenario, self.log.seed
        )
    }
}

fn phase_colour(phase: u8) -> RGBColor {
    PHASE_COLOURS[usize::from(phase) % PHASE_COLOURS.len()]
}

/// Smallest and largest finite value, if any.
fn finite_bounds(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// `bounds` widened by `pad` on each side and to at least `min_span` (`(0, min_span)` for none).
fn padded_range(bounds: Option<(f64, f64)>, pad: f64, min_span: f64) -> (f64, f64) {
    let (lo, hi) = bounds.unwrap_or((0.0, min_span));
    let (lo, hi) = (lo - pad, hi + pad);
    if hi - lo < min_span {
        let mid = 0.5 * (lo + hi);
        (mid - 0.5 * min_span, mid + 0.5 * min_span)
    } else {
        (lo, hi)
    }
}

/// A tick label without trailing zeros (`0.01`, `0.5`, `10`).
fn tick_label(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_string()
    } else {
        s.to_string()
    }
}

/// Which symbol a legend entry shows.
#[derive(Debug, Clone, Copy)]
enum Swatch {
    Line { colour: RGBColor, width: u32 },
    Dashed { colour: RGBColor },
    Band(RGBColor),
    Outline(RGBColor),
    Dot(RGBColor),
    Ring(RGBColor),
    Cross(RGBColor),
}

impl Swatch {
    /// A solid line of `width` px.
    fn line(colour: RGBColor, width: u32) -> Self {
        Swatch::Line { colour, width }
    }
}

/// Splits off the title and the legend panel: returns (chart area, legend area).
fn layout<DB: DrawingBackend>(
    root: &Area<DB>,
    title: &str,
) -> Result<(Area<DB>, Area<DB>), DrawError<DB>> {
    let body = root
        .margin(12, 8, 10, 10)
        .titled(title, (FONT, 28).into_font())?;
    let (w, _) = body.dim_in_pixel();
    Ok(body.split_horizontally(w.saturating_sub(LEGEND_WIDTH)))
}

/// Draws the legend entries top-down in the legend panel.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Swatch)],
) -> DrawResult<DB> {
    let font = (FONT, 18)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let row_h = 28;
    let x0 = 22;
    let y0 = 24;
    let height = row_h * entries.len() as i32 + 12;
    let (w, _) = area.dim_in_pixel();
    area.draw(&Rectangle::new(
        [
            (8, y0 - row_h / 2 - 6),
            (w as i32 - 6, y0 - row_h / 2 - 6 + height),
        ],
        ShapeStyle::from(&RGBColor(160, 160, 160)).stroke_width(1),
    ))?;
    for (i, (label, swatch)) in entries.iter().enumerate() {
        let y = y0 + row_h * i as i32;
        let (a, b, mid) = ((x0, y), (x0 + 34, y), (x0 + 17, y));
        match *swatch {
            Swatch::Line { colour, width } => {
                area.draw(&PathElement::new(vec![a, b], colour.stroke_width(width)))?;
            }
            Swatch::Dashed { colour } => {
                for k in 0..3 {
                    let s = x0 + 13 * k;
                    area.draw(&PathElement::new(
                        vec![(s, y), (s + 8, y)],
                        colour.stroke_width(2),
                    ))?;
                }
            }
            Swatch::Band(colour) => {
                area.draw(&Rectangle::new(
                    [(x0, y - 9), (x0 + 34, y + 9)],
                    colour.mix(BAND_ALPHA * 2.0).filled(),
                ))?;
            }
            Swatch::Outline(colour) => {
                area.draw(&Rectangle::new(
                    [(x0, y - 8), (x0 + 34, y + 8)],
                    colour.stroke_width(2),
                ))?;
            }
            Swatch::Dot(colour) => area.draw(&Circle::new(mid, 7, colour.filled()))?,
            Swatch::Ring(colour) => area.draw(&Circle::new(mid, 7, colour.stroke_width(3)))?,
            Swatch::Cross(colour) => area.draw(&Cross::new(mid, 7, colour.stroke_width(3)))?,
        }
        area.draw(&Text::new(label.clone(), (x0 + 46, y), font.clone()))?;
    }
    Ok(())
}

/// Fig. 17: top view of the arena, the track, the car and the UAV.
fn draw_top_view<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &PlotData,
) -> DrawResult<DB> {
    let (chart_area, legend_area) = layout(root, &d.title("Top view"))?;

    let finite = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let car: Vec<(f64, f64)> = d
        .rows
        .iter()
        .map(|r| (r.car_p[0], r.car_p[1]))
        .filter(finite)
        .collect();
    let uav: Vec<(f64, f64)> = d
        .rows
        .iter()
        .map(|r| (r.uav_p[0], r.uav_p[1]))
        .filter(finite)
        .collect();

    // Bounds: the arena and the paths, padded; then widened to an equal aspect ratio. The track
    // is clipped to the view (a straight road may be kilometres long).
    let all = || {
        car.iter()
            .chain(&uav)
            .copied()
            .chain([(-ARENA_HALF.0, -ARENA_HALF.1), (ARENA_HALF.0, ARENA_HALF.1)])
    };
    let (x0, x1) = padded_range(finite_bounds(all().map(|p| p.0)), 4.0, 1.0);
    let (y0, y1) = padded_range(finite_bounds(all().map(|p| p.1)), 4.0, 1.0);
    let (w, h) = chart_area.dim_in_pixel();
    let pw = f64::from(w.saturating_sub(Y_LABEL_AREA + 10).max(1));
    let ph = f64::from(h.saturating_sub(X_LABEL_AREA + 10).max(1));
    let m_per_px = ((x1 - x0) / pw).max((y1 - y0) / ph);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hx, hy) = (0.5 * m_per_px * pw, 0.5 * m_per_px * ph);

    let mut chart = ChartBuilder::on(&chart_area)
        .margin_top(10)
        .margin_right(10)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(cx - hx..cx + hx, cy - hy..cy + hy)?;
    let track_runs = d
        .track
        .map(|t| track_in_view(t, (cx - hx, cx + hx), (cy - hy, cy + hy)))
        .unwrap_or_default();
    // Ticks at a common spacing: ask for about one label per 10 m on both axes.
    let labels = |span: f64| ((span / 10.0).round() as usize + 1).clamp(3, 20);
    chart
        .configure_mesh()
        .x_labels(labels(2.0 * hx))
        .y_labels(labels(2.0 * hy))
        .x_desc("x (east) [m]")
        .y_desc("y (north) [m]")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .max_light_lines(0)
        .bold_line_style(GRID_COLOUR)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()?;

    let mut legend = Vec::new();
    chart.draw_series(std::iter::once(Rectangle::new(
        [(-ARENA_HALF.0, -ARENA_HALF.1), (ARENA_HALF.0, ARENA_HALF.1)],
        BLACK.stroke_width(2),
    )))?;
    legend.push(("arena 90 × 60 m".to_string(), Swatch::Outline(BLACK)));
    if !track_runs.is_empty() {
        for run in &track_runs {
            chart.draw_series(LineSeries::new(
                run.iter().copied(),
                TRACK_COLOUR.stroke_width(9),
            ))?;
        }
        legend.push((
            "track centre line".to_string(),
            Swatch::line(TRACK_COLOUR, 9),
        ));
    }
    chart.draw_series(LineSeries::new(
        car.iter().copied(),
        CAR_COLOUR.stroke_width(2),
    ))?;
    legend.push(("car (landing pad)".to_string(), Swatch::line(CAR_COLOUR, 2)));
    chart.draw_series(LineSeries::new(
        uav.iter().copied(),
        UAV_COLOUR.stroke_width(2),
    ))?;
    legend.push(("UAV".to_string(), Swatch::line(UAV_COLOUR, 2)));
    if let Some(&start) = car.first() {
        chart.draw_series(std::iter::once(Circle::new(
            start,
            7,
            CAR_COLOUR.stroke_width(3),
        )))?;
        legend.push(("car start".to_string(), Swatch::Ring(CAR_COLOUR)));
    }
    if let Some(&start) = uav.first() {
        chart.draw_series(std::iter::once(Circle::new(start, 7, UAV_COLOUR.filled())))?;
        legend.push(("UAV start".to_string(), Swatch::Dot(UAV_COLOUR)));
    }
    match d.touchdown.filter(|p| p[0].is_finite() && p[1].is_finite()) {
        Some(p) => {
            chart.draw_series(std::iter::once(Cross::new(
                (p[0], p[1]),
                9,
                BLACK.stroke_width(3),
            )))?;
            legend.push(("touchdown".to_string(), Swatch::Cross(BLACK)));
        }
        None => {
            if let Some(&end) = uav.last() {
                chart.draw_series(std::iter::once(Circle::new(end, 7, BLACK.stroke_width(3))))?;
                legend.push(("UAV end (no touchdown)".to_string(), Swatch::Ring(BLACK)));
            }
        }
    }
    draw_legend(&legend_area, &legend)
}

/// The track's centre line, sampled every 0.5 m (or finer than 20 000 samples), as the runs of
/// points inside the view `x × y` (each run extended by one point on both sides so that it
/// reaches the edge).
fn track_in_view(track: &Track, x: (f64, f64), y: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let length = track.length();
    if !length.is_finite() || length <= 0.0 {
        return Vec::new();
    }
    let n = (length / 0.5).ceil().clamp(2.0, 20_000.0) as usize;
    let last = if track.is_closed() { n } else { n - 1 };
    let pts: Vec<(f64, f64)> = (0..=last)
        .map(|i| {
            let p = track.point(length * i as f64 / n as f64);
            (p.x, p.y)
        })
        .collect();
    let inside = |p: &(f64, f64)| p.0 >= x.0 && p.0 <= x.1 && p.1 >= y.0 && p.1 <= y.1;
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for (i, p) in pts.iter().enumerate() {
        let near = [i.checked_sub(1), Some(i), Some(i + 1)]
            .into_iter()
            .flatten()
            .filter_map(|j| pts.get(j))
            .any(inside);
        if near && p.0.is_finite() && p.1.is_finite() {
            current.push(*p);
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs.retain(|r| r.len() >= 2);
    runs
}

/// Draws the phase bands over the full height `[y0, y1]` of a time chart.
fn draw_bands<DB, CT>(
    chart: &mut ChartContext<DB, CT>,
    d: &PlotData,
    y: (f64, f64),
) -> DrawResult<DB>
where
    DB: DrawingBackend,
    CT: CoordTranslate<From = (f64, f64)>,
{
    chart.draw_series(d.bands.iter().map(|b| {
        Rectangle::new(
            [(b.t0, y.0), (b.t1, y.1)],
            phase_colour(b.phase).mix(BAND_ALPHA).filled(),
        )
    }))?;
    Ok(())
}

/// Legend entries of the phases that occur.
fn phase_legend(d: &PlotData) -> Vec<(String, Swatch)> {
    d.phases
        .iter()
        .map(|&p| {
            (
                format!("phase: {}", d.phase_name(p)),
                Swatch::Band(phase_colour(p)),
            )
        })
        .collect()
}

/// Fig. 18: heights and state-machine phases over time.
fn draw_height_phase<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &PlotData,
) -> DrawResult<DB> {
    let (chart_area, legend_area) = layout(root, &d.title("Height and phase"))?;
    let heights = d
        .rows
        .iter()
        .flat_map(|r| [r.uav_p[2], r.car_p[2], r.ref_p[2]])
        .chain([0.0]);
    let (lo, hi) = padded_range(finite_bounds(heights), 0.0, 1.0);
    let y = (lo - 0.03 * (hi - lo), hi + 0.08 * (hi - lo));

    let mut chart = ChartBuilder::on(&chart_area)
        .margin_top(10)
        .margin_right(10)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(d.t_range.0..d.t_range.1, y.0..y.1)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("height [m]")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .max_light_lines(0)
        .bold_line_style(GRID_COLOUR)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()?;
    draw_bands(&mut chart, d, y)?;

    let series = |f: fn(&LogRow) -> f64| {
        d.rows
            .iter()
            .map(move |r| (r.t_s, f(r)))
            .filter(|(t, v)| t.is_finite() && v.is_finite())
    };
    chart.draw_series(DashedLineSeries::new(
        series(|r| r.ref_p[2]),
        8,
        5,
        REF_COLOUR.stroke_width(2),
    ))?;
    chart.draw_series(LineSeries::new(
        series(|r| r.car_p[2]),
        CAR_COLOUR.stroke_width(2),
    ))?;
    chart.draw_series(LineSeries::new(
        series(|r| r.uav_p[2]),
        UAV_COLOUR.stroke_width(3),
    ))?;

    let mut legend = vec![
        ("UAV height".to_string(), Swatch::line(UAV_COLOUR, 3)),
        (
            "MPC reference height".to_string(),
            Swatch::Dashed { colour: REF_COLOUR },
        ),
        ("pad height".to_string(), Swatch::line(CAR_COLOUR, 2)),
    ];
    legend.extend(phase_legend(d));
    draw_legend(&legend_area, &legend)
}

/// Fig. 19: horizontal UAV–car distance and the estimate's error over time, log scale.
fn draw_tracking_error<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    d: &PlotData,
) -> DrawResult<DB> {
    let (chart_area, legend_area) = layout(root, &d.title("Tracking error"))?;
    let tracking: Vec<(f64, f64)> = d
        .rows
        .iter()
        .map(|r| (r.t_s, r.tracking_error_m))
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .collect();
    let estimate: Vec<(f64, f64)> = d
        .rows
        .iter()
        .filter_map(|r| {
            r.estimate_p
                .map(|e| (r.t_s, (e[0] - r.car_p[0]).hypot(e[1] - r.car_p[1])))
        })
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .collect();

    // Decades spanning the positive values, at least 0.01–10 m.
    let positive = tracking
        .iter()
        .chain(&estimate)
        .map(|p| p.1)
        .filter(|v| *v > 0.0);
    let (lo, hi) = finite_bounds(positive).unwrap_or((0.01, 10.0));
    let lo = 10f64.powf(lo.log10().floor()).clamp(MIN_LOG_ERROR_M, 0.01);
    let hi = 10f64.powf(hi.log10().ceil()).max(10.0).max(lo * 10.0);
    let clamp = |pts: &[(f64, f64)]| -> Vec<(f64, f64)> {
        pts.iter().map(|&(t, v)| (t, v.clamp(lo, hi))).collect()
    };

    let mut chart = ChartBuilder::on(&chart_area)
        .margin_top(10)
        .margin_right(10)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(d.t_range.0..d.t_range.1, (lo..hi).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc("horizontal distance [m] (log scale)")
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .max_light_lines(0)
        .bold_line_style(GRID_COLOUR)
        .x_label_formatter(&|v| tick_label(*v))
        .y_label_formatter(&|v| tick_label(*v))
        .draw()?;
    draw_bands(&mut chart, d, (lo, hi))?;

    let mut legend = Vec::new();
    if !estimate.is_empty() {
        chart.draw_series(LineSeries::new(
            clamp(&estimate),
            ESTIMATE_COLOUR.stroke_width(2),
        ))?;
        legend.push((
            "car estimate error".to_string(),
            Swatch::line(ESTIMATE_COLOUR, 2),
        ));
    }
    chart.draw_series(LineSeries::new(
        clamp(&tracking),
        UAV_COLOUR.stroke_width(3),
    ))?;
    legend.insert(
        0,
        (
            "UAV–car horizontal distance".to_string(),
            Swatch::line(UAV_COLOUR, 3),
        ),
    );
    legend.extend(phase_legend(d));
    draw_legend(&legend_area, &legend)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_support::{synthetic_log, TestDir};

    fn check_files(files: &[PathBuf]) {
        assert_eq!(files.len(), 6);
        for stem in PLOT_STEMS {
            for ext in ["png", "svg"] {
                let name = format!("{stem}.{ext}");
                let f = files
                    .iter()
                    .find(|f| f.file_name().and_then(|n| n.to_str()) == Some(name.as_str()))
                    .unwrap_or_else(|| panic!("{name} missing from {files:?}"));
                let bytes = std::fs::read(f).unwrap();
                assert!(bytes.len() > 10_000, "{name}: only {} bytes", bytes.len());
                if ext == "png" {
                    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name}");
                } else {
                    let text = String::from_utf8(bytes).unwrap();
                    assert!(text.contains("<svg"), "{name}");
                    assert!(text.contains("seed 7"), "{name}: no title");
                }
            }
        }
    }

    #[test]
    fn writes_all_plots_as_png_and_svg() {
        let dir = TestDir::new("plots");
        let log = synthetic_log();
        let track = Track::mbzirc2017();
        let files = write_plots(&log, Some(&track), &dir.path().join("out")).unwrap();
        check_files(&files);
    }

    #[test]
    fn plots_without_track_estimate_or_touchdown() {
        let dir = TestDir::new("plots_bare");
        let mut log = synthetic_log();
        for r in &mut log.rows {
            r.estimate_p = None;
            r.phase = r.phase.min(5);
        }
        // A non-finite value must not break the ranges.
        log.rows[10].uav_p[2] = f64::NAN;
        let files = write_plots(&log, None, dir.path()).unwrap();
        check_files(&files);
    }

    #[test]
    fn long_log_is_decimated() {
        let mut log = synthetic_log();
        let n = log.rows.len();
        let extra: Vec<LogRow> = (0..20)
            .flat_map(|k| {
                log.rows.iter().map(move |r| LogRow {
                    t_s: r.t_s + (k + 1) as f64 * n as f64 * 0.05,
                    ..*r
                })
            })
            .collect();
        log.rows.extend(extra);
        let data = PlotData::new(&log, None);
        assert!(data.rows.len() <= MAX_POINTS + 1);
        assert!(std::ptr::eq(
            *data.rows.last().unwrap(),
            log.rows.last().unwrap()
        ));
    }

    #[test]
    fn bands_and_touchdown() {
        let log = synthetic_log();
        let data = PlotData::new(&log, None);
        assert_eq!(data.phases, vec![0, 1, 2, 3, 4, 5, 6, 9]);
        assert_eq!(data.bands.len(), 8);
        for pair in data.bands.windows(2) {
            assert_eq!(pair[0].t1, pair[1].t0);
        }
        let first_landed = log.rows.iter().find(|r| r.phase == 9).unwrap();
        assert_eq!(
            data.touchdown,
            Some([first_landed.uav_p[0], first_landed.uav_p[1]])
        );
    }

    #[test]
    fn empty_log_is_an_error_and_writes_nothing() {
        let dir = TestDir::new("plots_empty");
        let mut log = synthetic_log();
        log.rows.clear();
        let out = dir.path().join("out");
        let err = write_plots(&log, None, &out).unwrap_err();
        assert!(matches!(err, OutputError::EmptyLog { .. }));
        assert!(err.to_string().contains("no rows"), "{err}");
        assert!(!out.exists());
    }

    #[test]
    fn unwritable_dir_names_the_path() {
        let dir = TestDir::new("plots_unwritable");
        let blocker = dir.path().join("plain_file");
        std::fs::write(&blocker, b"x").unwrap();
        let err = write_plots(&synthetic_log(), None, &blocker.join("plots")).unwrap_err();
        assert!(matches!(err, OutputError::CreateDir { .. }), "{err:?}");
        assert!(err.to_string().contains("plain_file"), "{err}");
    }

    #[test]
    fn unsavable_plot_file_names_the_file() {
        let dir = TestDir::new("plots_unsavable");
        // A directory where the PNG should go: the backend cannot save the image there.
        std::fs::create_dir_all(dir.path().join("top_view.png")).unwrap();
        let err = write_plots(&synthetic_log(), None, dir.path()).unwrap_err();
        assert!(matches!(err, OutputError::Plot { .. }), "{err:?}");
        assert!(err.to_string().contains("top_view.png"), "{err}");
    }

    #[test]
    fn long_straight_road_is_clipped_to_the_view() {
        let track = Track::straight(4000.0);
        let runs = track_in_view(&track, (-60.0, 60.0), (-40.0, 40.0));
        assert_eq!(runs.len(), 1);
        let run = &runs[0];
        assert!(run.len() < 300, "{} points", run.len());
        assert!(run.iter().all(|p| p.0.abs() <= 61.0 && p.1.abs() <= 40.0));
        let figure8 = track_in_view(&Track::mbzirc2017(), (-50.0, 50.0), (-40.0, 40.0));
        assert_eq!(figure8.len(), 1);
        assert!(figure8[0].len() > 400);
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.01), "0.01");
        assert_eq!(tick_label(10.0), "10");
        assert_eq!(tick_label(-0.0001), "0");
        assert_eq!(tick_label(2.5), "2.5");
    }
}
