//! The path of a three-axis run in two projections, x-z (side view) and
//! x-y (top view): master and slave, with each scenario surface drawn
//! where it cuts the plane of the view through the origin.

use std::path::Path;

use plotters::prelude::*;

use crate::plot::{
    chart, dashed, err, legend, range, register_font, thick, thin, Area, PlotError, HEIGHT, MASTER,
    SLAVE, TRUTH, WIDTH,
};
use crate::trace::{Sample, Trace, TrueSurface};

/// File name of the path plot of scenario `id`.
pub fn file_name(id: &str) -> String {
    format!("{id}-paths.png")
}

/// One view: which component is drawn across (always x) and up.
#[derive(Clone, Copy)]
struct View {
    name: &'static str,
    /// Index of the vertical component (1 = y, 2 = z).
    up: usize,
}

fn component(p: &Sample, up: usize, master: bool) -> (f64, f64) {
    match (master, up) {
        (true, 1) => (p.x_m, p.x_m_y),
        (true, _) => (p.x_m, p.x_m_z),
        (false, 1) => (p.x_s, p.x_s_y),
        (false, _) => (p.x_s, p.x_s_z),
    }
}

/// Where `s` cuts the view's plane (the third component 0) inside the
/// box `x` by `y`, mm: `n_x x + n_up v = offset`; `None` for a surface
/// parallel to the view.
fn cut(
    s: &TrueSurface,
    up: usize,
    x: &std::ops::Range<f64>,
    y: &std::ops::Range<f64>,
) -> Option<Vec<(f64, f64)>> {
    let (nx, nv, d) = (s.normal[0], s.normal[up], s.offset() * 1e3);
    if nx.abs() < 1e-9 && nv.abs() < 1e-9 {
        return None;
    }
    Some(if nv.abs() >= nx.abs() {
        [x.start, x.end].map(|u| (u, (d - nx * u) / nv)).to_vec()
    } else {
        [y.start, y.end].map(|v| ((d - nv * v) / nx, v)).to_vec()
    })
}

fn view_panel(
    area: &Area,
    s: &[Sample],
    surfaces: &[TrueSurface],
    v: View,
) -> Result<(), PlotError> {
    let mm = 1e3;
    let pts = |master: bool| -> Vec<(f64, f64)> {
        s.iter()
            .map(|p| component(p, v.up, master))
            .map(|(a, b)| (a * mm, b * mm))
            .collect()
    };
    let (m, sl) = (pts(true), pts(false));
    let xr = range(m.iter().chain(&sl).map(|p| p.0), 0.0);
    let yr = range(m.iter().chain(&sl).map(|p| p.1), 0.3);
    let up = if v.up == 1 { "y (mm)" } else { "z (mm)" };
    let mut c = chart(area, v.name, xr.clone(), yr.clone(), "x (mm)", up)?;
    for (i, srf) in surfaces.iter().enumerate() {
        if let Some(line) = cut(srf, v.up, &xr, &yr) {
            dashed(&mut c, line, TRUTH, 2, (i == 0).then_some("surfaces"))?;
        }
    }
    thick(&mut c, &m, MASTER, Some("master x_m"))?;
    thick(&mut c, &sl, SLAVE, Some("slave x_s"))?;
    legend(&mut c, SeriesLabelPosition::UpperRight)
}

/// Draw the two views of `trace` into one PNG at `path`.
pub fn plot_paths(path: &Path, trace: &Trace) -> Result<(), PlotError> {
    register_font()?;
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let info = &trace.info;
    let title = format!(
        "{}: path, round trip {:.0} ms",
        info.id,
        info.round_trip_delay * 1e3
    );
    let root = root
        .titled(&title, ("sans-serif", 26).into_font())
        .map_err(err)?;
    let panels = root.split_evenly((1, 2));
    let s = thin(&trace.samples);
    let views = [
        View {
            name: "(a) side view, x-z",
            up: 2,
        },
        View {
            name: "(b) top view, x-y",
            up: 1,
        },
    ];
    for (area, v) in panels.iter().zip(views) {
        view_panel(area, &s, &info.surfaces, v)?;
    }
    root.present().map_err(err)?;
    Ok(())
}
