//! PNG plots of a run, like the paper's figures 2 and 3: (a) position
//! against time, (b) force against time, (c) force against position. Master
//! blue, slave green, object locations dashed. Text uses the DejaVu Sans
//! font shipped in `assets/`, so no system font is needed.

use std::fmt;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::trace::{Sample, Trace};

/// Most points drawn per line; longer runs are thinned evenly.
const MAX_POINTS: usize = 5000;
pub const WIDTH: u32 = 1800;
pub const HEIGHT: u32 = 620;

pub(crate) const MASTER: RGBColor = RGBColor(31, 90, 220);
pub(crate) const SLAVE: RGBColor = RGBColor(20, 150, 60);
pub(crate) const TRUTH: RGBColor = RGBColor(150, 150, 150);

/// A plot could not be drawn or written.
#[derive(Debug)]
pub struct PlotError(pub String);

impl fmt::Display for PlotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "plot: {}", self.0)
    }
}

impl std::error::Error for PlotError {}

/// A plotters error (of any backend) as a [`PlotError`].
pub(crate) fn err<E: fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
}

/// Register the shipped font as plotters' "sans-serif" (once per process).
pub fn register_font() -> Result<(), PlotError> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        )
        .map_err(|_| "the shipped DejaVuSans.ttf is not a valid font".to_string())
    })
    .clone()
    .map_err(PlotError)
}

/// File name of the plot of scenario `id`.
pub fn file_name(id: &str) -> String {
    format!("{id}.png")
}

/// Draw the three panels of `trace` into one PNG at `path`.
pub fn plot_run(path: &Path, trace: &Trace) -> Result<(), PlotError> {
    register_font()?;
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let info = &trace.info;
    let title = format!(
        "{}: {}, round trip {:.0} ms",
        info.id,
        info.architecture,
        info.round_trip_delay * 1e3
    );
    let root = root
        .titled(&title, ("sans-serif", 26).into_font())
        .map_err(err)?;
    let panels = root.split_evenly((1, 3));
    let s = thin(&trace.samples);
    let labels = Labels::of(info);
    position_panel(&panels[0], &s, &labels)?;
    force_panel(&panels[1], &s, &labels)?;
    force_position_panel(&panels[2], &s, &labels)?;
    root.present().map_err(err)?;
    Ok(())
}

/// The names of the signals that differ between a simulated trace and one
/// from a real run's logs, and whether `F_m` is known (the logs of the
/// baselines lack it, see `metrics::Input::MasterForce`).
struct Labels {
    f_e: &'static str,
    slave_curve: &'static str,
    master_model: &'static str,
    master_force: bool,
}

impl Labels {
    fn of(info: &crate::trace::RunInfo) -> Self {
        if info.from_logs {
            Labels {
                f_e: "slave contact force estimate",
                slave_curve: "slave (x_s, estimate)",
                master_model: "object, delivered to master",
                master_force: info.architecture == protocol::Architecture::ModelMediated.name(),
            }
        } else {
            Labels {
                f_e: "slave contact force f_e",
                slave_curve: "slave (x_s, f_e)",
                master_model: "object, rendered at master",
                master_force: true,
            }
        }
    }
}

pub(crate) fn thin(s: &[Sample]) -> Vec<Sample> {
    let step = s.len().div_ceil(MAX_POINTS).max(1);
    s.iter().step_by(step).copied().collect()
}

/// Range covering the finite values, padded by 5% (and by `top` of the
/// span above, room for the legend), never empty.
pub(crate) fn range(vals: impl Iterator<Item = f64>, top: f64) -> std::ops::Range<f64> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return -1.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-3 * (1.0 + lo.abs().max(hi.abs())));
    (lo - pad)..(hi + pad + (hi - lo) * top)
}

/// Runs of consecutive `Some` values as separate polylines.
fn segments(s: &[Sample], f: impl Fn(&Sample) -> Option<f64>) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur = Vec::new();
    for p in s {
        match f(p).filter(|v| v.is_finite()) {
            Some(v) => cur.push((p.t, v)),
            None if !cur.is_empty() => out.push(std::mem::take(&mut cur)),
            None => {}
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Room above the data for the legend, as a fraction of the data span.
const LEGEND_ROOM: f64 = 0.35;

fn t_range(s: &[Sample]) -> std::ops::Range<f64> {
    match (s.first(), s.last()) {
        (Some(a), Some(b)) if b.t > a.t => a.t..b.t,
        _ => 0.0..1.0,
    }
}

pub(crate) fn chart<'a, 'b>(
    area: &'a Area<'b>,
    caption: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    x_desc: &str,
    y_desc: &str,
) -> Result<Chart<'a, 'b>, PlotError> {
    let mut c = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x, y)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .light_line_style(RGBColor(246, 246, 246))
        .draw()
        .map_err(err)?;
    Ok(c)
}

/// A 2 px line drawn as three 1 px lines one pixel apart: plotters' own
/// wide strokes split into two thin edges on steep short segments.
pub(crate) fn thick<'a, 'b: 'a>(
    c: &mut Chart<'a, 'b>,
    pts: &[(f64, f64)],
    color: RGBColor,
    label: Option<&str>,
) -> Result<(), PlotError> {
    let (w, h) = c.plotting_area().dim_in_pixel();
    let (xr, yr) = (c.x_range(), c.y_range());
    let dx = (xr.end - xr.start) / f64::from(w.max(1));
    let dy = (yr.end - yr.start) / f64::from(h.max(1));
    for (ox, oy) in [(dx, 0.0), (0.0, dy)] {
        c.draw_series(LineSeries::new(
            pts.iter().map(|&(x, y)| (x + ox, y + oy)),
            color.stroke_width(1),
        ))
        .map_err(err)?;
    }
    let a = c
        .draw_series(LineSeries::new(pts.iter().copied(), color.stroke_width(1)))
        .map_err(err)?;
    if let Some(l) = label {
        a.label(l)
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], color.stroke_width(3)));
    }
    Ok(())
}

pub(crate) fn dashed<'a, 'b: 'a>(
    c: &mut Chart<'a, 'b>,
    pts: Vec<(f64, f64)>,
    color: RGBColor,
    width: u32,
    label: Option<&str>,
) -> Result<(), PlotError> {
    let a = c
        .draw_series(DashedLineSeries::new(pts, 8, 6, color.stroke_width(width)))
        .map_err(err)?;
    if let Some(l) = label {
        a.label(l).legend(move |(x, y)| {
            let st = color.stroke_width(width);
            EmptyElement::at((x, y))
                + PathElement::new([(0, 0), (9, 0)], st)
                + PathElement::new([(15, 0), (24, 0)], st)
        });
    }
    Ok(())
}

pub(crate) fn legend<'a, 'b: 'a>(
    c: &mut Chart<'a, 'b>,
    pos: SeriesLabelPosition,
) -> Result<(), PlotError> {
    c.configure_series_labels()
        .position(pos)
        .label_font(("sans-serif", 16).into_font())
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(err)
}

fn position_panel(area: &Area, s: &[Sample], labels: &Labels) -> Result<(), PlotError> {
    let mm = 1e3;
    let ys = s.iter().flat_map(|p| {
        [
            Some(p.x_m),
            Some(p.x_s),
            p.x_obj_master,
            p.x_obj_slave,
            p.x_env,
        ]
        .into_iter()
        .flatten()
        .map(move |v| v * mm)
    });
    let mut c = chart(
        area,
        "(a) position",
        t_range(s),
        range(ys, LEGEND_ROOM),
        "time (s)",
        "position (mm)",
    )?;
    let scaled = |seg: Vec<(f64, f64)>| -> Vec<(f64, f64)> {
        seg.into_iter().map(|(t, v)| (t, v * mm)).collect()
    };
    for (k, seg) in segments(s, |p| p.x_env).into_iter().enumerate() {
        thick(
            &mut c,
            &scaled(seg),
            TRUTH,
            (k == 0).then_some("true surface"),
        )?;
    }
    let x_m: Vec<_> = s.iter().map(|p| (p.t, p.x_m * mm)).collect();
    let x_s: Vec<_> = s.iter().map(|p| (p.t, p.x_s * mm)).collect();
    thick(&mut c, &x_m, MASTER, Some("master x_m"))?;
    thick(&mut c, &x_s, SLAVE, Some("slave x_s"))?;
    // The slave's estimate is drawn wider so it shows where the two agree.
    for (k, seg) in segments(s, |p| p.x_obj_slave).into_iter().enumerate() {
        let label = (k == 0).then_some("object, slave estimate");
        dashed(&mut c, scaled(seg), SLAVE, 4, label)?;
    }
    for (k, seg) in segments(s, |p| p.x_obj_master).into_iter().enumerate() {
        let label = (k == 0).then_some(labels.master_model);
        dashed(&mut c, scaled(seg), MASTER, 2, label)?;
    }
    legend(&mut c, SeriesLabelPosition::UpperLeft)
}

fn force_panel(area: &Area, s: &[Sample], labels: &Labels) -> Result<(), PlotError> {
    let ys = s.iter().flat_map(|p| [-p.f_m, p.f_e]);
    let mut c = chart(
        area,
        "(b) force",
        t_range(s),
        range(ys, LEGEND_ROOM),
        "time (s)",
        "force (N)",
    )?;
    let f_e: Vec<_> = s.iter().map(|p| (p.t, p.f_e)).collect();
    let f_m: Vec<_> = s.iter().map(|p| (p.t, -p.f_m)).collect();
    thick(&mut c, &f_e, SLAVE, Some(labels.f_e))?;
    if labels.master_force {
        thick(&mut c, &f_m, MASTER, Some("master displayed force -F_m"))?;
    }
    legend(&mut c, SeriesLabelPosition::UpperLeft)
}

fn force_position_panel(area: &Area, s: &[Sample], labels: &Labels) -> Result<(), PlotError> {
    let mm = 1e3;
    let xs = s.iter().flat_map(|p| [p.x_m * mm, p.x_s * mm]);
    let ys = s.iter().flat_map(|p| [-p.f_m, p.f_e]);
    let mut c = chart(
        area,
        "(c) force against position",
        range(xs, 0.0),
        range(ys, LEGEND_ROOM),
        "position (mm)",
        "force (N)",
    )?;
    let slave: Vec<_> = s.iter().map(|p| (p.x_s * mm, p.f_e)).collect();
    let master: Vec<_> = s.iter().map(|p| (p.x_m * mm, -p.f_m)).collect();
    thick(&mut c, &slave, SLAVE, Some(labels.slave_curve))?;
    if labels.master_force {
        thick(&mut c, &master, MASTER, Some("master (x_m, -F_m)"))?;
    }
    legend(&mut c, SeriesLabelPosition::UpperLeft)
}
