//! Heatmap PNGs of a sweep: one cell per grid point, coloured by a metric
//! and labelled with its value; one sheet per value of a third axis. The
//! envelope metrics are coloured pass (green) / fail (red, darker the
//! further off); other metrics on a continuous scale. Text uses the font
//! shipped for the run plots (`plot::register_font`).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::spec::Sweep;
use super::table::{number, Row};
use crate::claims::MMT_FREE_FORCE;
use crate::plot::{err, register_font, PlotError};

const CELL_W: i32 = 66;
const CELL_H: i32 = 30;
const LEFT: i32 = 120;
const BOTTOM: i32 = 58;
const TOP: i32 = 34;
const GAP: i32 = 24;
const HEADER: i32 = 70;
const MAX_SHEETS_PER_ROW: usize = 4;

const GREY: RGBColor = RGBColor(225, 225, 225);
const PASS: RGBColor = RGBColor(150, 215, 150);

/// Which axes a map shows: columns, rows (None: one row), sheets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    pub x: usize,
    pub y: Option<usize>,
    pub sheet: Option<usize>,
}

impl Layout {
    /// Every pair of axes (one map for a one-axis sweep), the remaining
    /// axis of a three-axis sweep as sheets.
    pub fn all(n_axes: usize) -> Vec<Layout> {
        match n_axes {
            1 => vec![Layout {
                x: 0,
                y: None,
                sheet: None,
            }],
            2 => vec![Layout {
                x: 0,
                y: Some(1),
                sheet: None,
            }],
            _ => [(0, 1, 2), (0, 2, 1), (1, 2, 0)]
                .into_iter()
                .map(|(x, y, s)| Layout {
                    x,
                    y: Some(y),
                    sheet: Some(s),
                })
                .collect(),
        }
    }
}

/// How a metric is coloured.
enum Scale {
    /// true is good (`good_true`) or bad.
    Bool {
        good_true: bool,
    },
    /// Pass/fail with a badness for the shade of fail.
    Pass(fn(f64) -> Option<f64>),
    Continuous,
}

fn scale_of(metric: &str) -> Scale {
    match metric {
        "stable" | "envelope_ok" => Scale::Bool { good_true: true },
        "diverged" => Scale::Bool { good_true: false },
        "detections_per_contact" | "removals_per_removal" => {
            Scale::Pass(|v| ((v - 1.0).abs() > 1e-9).then_some((v - 1.0).abs()))
        }
        "free_space_force_rms" => {
            Scale::Pass(|v| (v >= MMT_FREE_FORCE).then_some(v - MMT_FREE_FORCE))
        }
        _ => Scale::Continuous,
    }
}

fn lerp(a: RGBColor, b: RGBColor, t: f64) -> RGBColor {
    let m = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * t.clamp(0.0, 1.0)).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// Viridis-like ramp, t in 0..1.
fn ramp(t: f64) -> RGBColor {
    const STOPS: [RGBColor; 5] = [
        RGBColor(68, 1, 84),
        RGBColor(59, 82, 139),
        RGBColor(33, 145, 140),
        RGBColor(94, 201, 98),
        RGBColor(253, 231, 37),
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    lerp(STOPS[i], STOPS[i + 1], x - i as f64)
}

fn fail_shade(t: f64) -> RGBColor {
    lerp(RGBColor(250, 190, 150), RGBColor(180, 20, 30), t)
}

/// Fill colour of each value, given all values of the map.
fn colours(metric: &str, vals: &[Option<f64>]) -> (Vec<RGBColor>, String) {
    let finite = || vals.iter().flatten().copied().filter(|v| v.is_finite());
    match scale_of(metric) {
        Scale::Bool { good_true } => {
            let c = vals
                .iter()
                .map(|v| match v {
                    None => GREY,
                    Some(b) if (*b > 0.5) == good_true => PASS,
                    Some(_) => fail_shade(0.8),
                })
                .collect();
            (c, "green: good, red: bad".into())
        }
        Scale::Pass(bad) => {
            let worst = finite().filter_map(bad).fold(0.0, f64::max);
            let c = vals
                .iter()
                .map(|v| match v.map(|x| (x, bad(x))) {
                    None => GREY,
                    Some((_, None)) => PASS,
                    Some((_, Some(b))) => fail_shade(if worst > 0.0 { b / worst } else { 1.0 }),
                })
                .collect();
            (
                c,
                "green: meets the envelope, red: misses it (darker: further off)".into(),
            )
        }
        Scale::Continuous => {
            let lo = finite().fold(f64::INFINITY, f64::min);
            let hi = finite().fold(f64::NEG_INFINITY, f64::max);
            let span = if hi > lo { hi - lo } else { 1.0 };
            let c = vals
                .iter()
                .map(|v| match v {
                    Some(x) if x.is_finite() => ramp((x - lo) / span),
                    _ => GREY,
                })
                .collect();
            let legend = if lo.is_finite() {
                format!("dark {} .. yellow {}", short(lo), short(hi))
            } else {
                "no values".into()
            };
            (c, legend)
        }
    }
}

/// A value in at most 4 significant digits.
fn short(v: f64) -> String {
    if (v == v.trunc() && v.abs() < 1e5) || v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

fn text_colour(c: RGBColor) -> &'static RGBColor {
    let lum = 0.299 * c.0 as f64 + 0.587 * c.1 as f64 + 0.114 * c.2 as f64;
    if lum < 120.0 {
        &WHITE
    } else {
        &BLACK
    }
}

fn point_of(sweep: &Sweep, idx: &[(usize, usize)]) -> usize {
    // Row-major, last axis fastest (see `spec::Sweep::points`).
    let mut flat = 0;
    let mut full = vec![0; sweep.axes.len()];
    for &(a, i) in idx {
        full[a] = i;
    }
    for (a, ax) in sweep.axes.iter().enumerate() {
        flat = flat * ax.values.len() + full[a];
    }
    flat
}

/// File name of a map.
pub fn file_name(sweep: &Sweep, metric: &str, l: Layout) -> String {
    // Letters and digits, other runs of characters as one dash.
    let clean = |s: &str| -> String {
        s.split(|c: char| !c.is_ascii_alphanumeric())
            .filter(|w| !w.is_empty())
            .collect::<Vec<_>>()
            .join("-")
    };
    let mut name = format!("map-{metric}-{}", clean(&sweep.axes[l.x].name));
    if let Some(y) = l.y {
        name.push_str(&format!("-vs-{}", clean(&sweep.axes[y].name)));
    }
    name + ".png"
}

/// Size of a map: cells per sheet and sheets, in pixels.
#[derive(Debug, Clone, Copy)]
struct Grid {
    nx: usize,
    ny: usize,
    ns: usize,
    per_row: usize,
    sheet_w: i32,
    sheet_h: i32,
}

impl Grid {
    fn new(sweep: &Sweep, l: Layout) -> Self {
        let ax = &sweep.axes;
        let nx = ax[l.x].values.len();
        let ny = l.y.map_or(1, |y| ax[y].values.len());
        let ns = l.sheet.map_or(1, |s| ax[s].values.len());
        Self {
            nx,
            ny,
            ns,
            per_row: ns.min(MAX_SHEETS_PER_ROW),
            sheet_w: LEFT + CELL_W * nx as i32 + GAP,
            sheet_h: TOP + CELL_H * ny as i32 + BOTTOM,
        }
    }

    fn size(&self) -> (u32, u32) {
        let width = (self.sheet_w * self.per_row as i32 + GAP).max(640);
        let height = HEADER + self.sheet_h * self.ns.div_ceil(self.per_row) as i32;
        (width as u32, height as u32)
    }

    /// Top-left corner of sheet `s`.
    fn origin(&self, s: usize) -> (i32, i32) {
        (
            GAP + self.sheet_w * (s % self.per_row) as i32,
            HEADER + self.sheet_h * (s / self.per_row) as i32,
        )
    }

    /// Index of cell `(i, j)` of sheet `s` in [`cell_values`]' order.
    fn cell(&self, s: usize, j: usize, i: usize) -> usize {
        (s * self.ny + j) * self.nx + i
    }
}

/// Values of every cell, sheet-major, for one colour scale over all sheets.
fn cell_values(sweep: &Sweep, rows: &[Row], metric: &str, l: Layout, g: &Grid) -> Vec<Option<f64>> {
    let mut vals = Vec::with_capacity(g.nx * g.ny * g.ns);
    for s in 0..g.ns {
        for j in 0..g.ny {
            for i in 0..g.nx {
                let mut idx = vec![(l.x, i)];
                idx.extend(l.y.map(|y| (y, j)));
                idx.extend(l.sheet.map(|a| (a, s)));
                let p = point_of(sweep, &idx);
                vals.push(rows.get(p).and_then(|r| number(r.get(metric))));
            }
        }
    }
    vals
}

fn centred(size: f64, c: &'static RGBColor) -> TextStyle<'static> {
    TextStyle::from(("sans-serif", size).into_font())
        .color(c)
        .pos(Pos::new(HPos::Center, VPos::Center))
}

/// The cells' fill colours and values of one map.
struct Cells {
    fill: Vec<RGBColor>,
    vals: Vec<Option<f64>>,
    is_bool: bool,
}

impl Cells {
    fn label(&self, k: usize) -> String {
        match self.vals[k] {
            None => "-".to_string(),
            Some(v) if self.is_bool => (if v > 0.5 { "yes" } else { "no" }).to_string(),
            Some(v) => short(v),
        }
    }
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Sheet `s`: its heading, the cells with their values, the axis labels.
fn draw_sheet(
    root: &Area,
    sweep: &Sweep,
    l: Layout,
    g: &Grid,
    cells: &Cells,
    s: usize,
) -> Result<(), PlotError> {
    let ax = &sweep.axes;
    let (ox, oy) = g.origin(s);
    let (x0, y0) = (ox + LEFT, oy + TOP);
    let mut head = l.sheet.map_or(String::new(), |a| {
        format!("{} = {}   ", ax[a].name, ax[a].labels[s])
    });
    if let Some(y) = l.y {
        head.push_str(&format!("rows: {}", ax[y].name));
    }
    root.draw(&Text::new(
        head,
        (ox, oy + 6),
        ("sans-serif", 16).into_font(),
    ))
    .map_err(err)?;
    let right =
        TextStyle::from(("sans-serif", 14).into_font()).pos(Pos::new(HPos::Right, VPos::Center));
    for j in 0..g.ny {
        // Row 0 at the bottom, like a plot's y axis.
        let cy = y0 + CELL_H * (g.ny - 1 - j) as i32;
        if let Some(y) = l.y {
            root.draw(&Text::new(
                ax[y].labels[j].clone(),
                (x0 - 6, cy + CELL_H / 2),
                right.clone(),
            ))
            .map_err(err)?;
        }
        for i in 0..g.nx {
            let k = g.cell(s, j, i);
            let cx = x0 + CELL_W * i as i32;
            let c = cells.fill[k];
            root.draw(&Rectangle::new(
                [(cx, cy), (cx + CELL_W - 1, cy + CELL_H - 1)],
                c.filled(),
            ))
            .map_err(err)?;
            root.draw(&Text::new(
                cells.label(k),
                (cx + CELL_W / 2, cy + CELL_H / 2),
                centred(13.0, text_colour(c)),
            ))
            .map_err(err)?;
        }
    }
    let by = y0 + CELL_H * g.ny as i32;
    for i in 0..g.nx {
        root.draw(&Text::new(
            ax[l.x].labels[i].clone(),
            (x0 + CELL_W * i as i32 + CELL_W / 2, by + 12),
            centred(13.0, &BLACK),
        ))
        .map_err(err)?;
    }
    root.draw(&Text::new(
        ax[l.x].name.clone(),
        (x0 + CELL_W * g.nx as i32 / 2, by + 36),
        centred(15.0, &BLACK),
    ))
    .map_err(err)
}

/// Draw one map of `metric` into `path`.
pub fn draw(
    path: &Path,
    sweep: &Sweep,
    rows: &[Row],
    metric: &str,
    l: Layout,
) -> Result<(), PlotError> {
    register_font()?;
    let g = Grid::new(sweep, l);
    let vals = cell_values(sweep, rows, metric, l, &g);
    let (fill, legend) = colours(metric, &vals);
    let cells = Cells {
        fill,
        vals,
        is_bool: matches!(scale_of(metric), Scale::Bool { .. }),
    };
    let root = BitMapBackend::new(path, g.size()).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let title = format!("{}: {metric}", sweep.id);
    root.draw(&Text::new(title, (GAP, 12), ("sans-serif", 24).into_font()))
        .map_err(err)?;
    root.draw(&Text::new(
        legend,
        (GAP, 42),
        ("sans-serif", 15).into_font().color(&RGBColor(80, 80, 80)),
    ))
    .map_err(err)?;
    for s in 0..g.ns {
        draw_sheet(&root, sweep, l, &g, &cells, s)?;
    }
    root.present().map_err(err)
}
