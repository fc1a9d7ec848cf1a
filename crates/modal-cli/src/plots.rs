//! Plots as SVG and PNG (plotters; PNG through the bitmap backend with the
//! embedded DejaVu Sans font, so no system fontconfig is needed): time
//! histories open loop vs each controller (sensor response and actuator
//! force), FRF magnitude (dB vs Hz), pole map open vs closed loop, and the
//! mode shapes of line models (beams).

use crate::case::Built;
use crate::error::CliError;
use crate::report::Outcome;
use modal_core::model::{Dof, ModalModel};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans 2.37 (fonts-dejavu-core), licence in assets/DejaVuSans-LICENSE.txt.
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
const SIZE: (u32, u32) = (1200, 800);

fn font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Series colours: the open loop black, controllers distinct.
fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 6] = [
        RGBColor(0, 0, 0),
        RGBColor(214, 39, 40),
        RGBColor(31, 119, 180),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(255, 127, 14),
    ];
    C[i % C.len()]
}

fn perr(e: impl std::fmt::Display) -> CliError {
    CliError::Computation(format!("plot: {e}"))
}

/// Draws `$body` (with the drawing area bound to `$root`, returning
/// `Result<(), String>`) into `<stem>.svg` and `<stem>.png`.
macro_rules! both {
    ($dir:expr, $stem:expr, |$root:ident| $body:block) => {
        both!($dir, $stem, SIZE, |$root| $body)
    };
    ($dir:expr, $stem:expr, $size:expr, |$root:ident| $body:block) => {{
        font();
        let svg = $dir.join(format!("{}.svg", $stem));
        let png = $dir.join(format!("{}.png", $stem));
        {
            let $root = SVGBackend::new(&svg, $size).into_drawing_area();
            $root.fill(&WHITE).map_err(perr)?;
            #[allow(clippy::redundant_closure_call)]
            let r: Result<(), String> = (|| $body)();
            r.map_err(perr)?;
            $root.present().map_err(perr)?;
        }
        {
            let $root = BitMapBackend::new(&png, $size).into_drawing_area();
            $root.fill(&WHITE).map_err(perr)?;
            #[allow(clippy::redundant_closure_call)]
            let r: Result<(), String> = (|| $body)();
            r.map_err(perr)?;
            $root.present().map_err(perr)?;
        }
        Ok::<(), CliError>(())
    }};
}

/// The axes of `$chart` with labels, tick format and a light grid.
macro_rules! mesh {
    ($chart:expr, $x:expr, $y:expr) => {
        $chart
            .configure_mesh()
            .x_desc($x)
            .y_desc($y)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .label_style(("sans-serif", 18))
            .axis_desc_style(("sans-serif", 20))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?
    };
}

/// The legend of `$chart` at `$pos`.
macro_rules! legend {
    ($chart:expr, $pos:expr) => {
        $chart
            .configure_series_labels()
            .position($pos)
            .label_font(("sans-serif", 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?
    };
}

/// A short tick label: 4 significant digits, scientific outside 0.01..1e4.
fn tick(v: &f64) -> String {
    let a = v.abs();
    // Ticks at zero come out as round-off (1e-16); no plotted signal is that small.
    if a < 1e-13 {
        "0".into()
    } else if !(1e-2..1e4).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { lo.abs().max(1e-12) };
    (lo - pad, hi + pad)
}

/// One line chart: `curves` of (label, x, y).
#[allow(clippy::too_many_arguments)]
fn line_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[(String, &[f64], Vec<f64>)],
    log_x: bool,
) -> Result<(), String> {
    let (x0, x1) = if log_x {
        let xs = curves.iter().flat_map(|c| c.1.iter().copied()).filter(|v| *v > 0.0);
        xs.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)))
    } else {
        let (lo, hi) = range(curves.iter().flat_map(|c| c.1.iter().copied()));
        (
            lo.max(
                curves
                    .iter()
                    .flat_map(|c| c.1.first().copied())
                    .fold(f64::INFINITY, f64::min),
            ),
            hi,
        )
    };
    let (y0, y1) = range(curves.iter().flat_map(|c| c.2.iter().copied()));
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(title, ("sans-serif", 26))
        .margin(12)
        .x_label_area_size(55)
        .y_label_area_size(95);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            mesh!(chart, x_label, y_label);
            for (i, (label, x, y)) in curves.iter().enumerate() {
                let c = colour(i);
                chart
                    .draw_series(LineSeries::new(
                        x.iter()
                            .zip(y)
                            .filter(|(a, b)| a.is_finite() && b.is_finite())
                            .map(|(a, b)| (*a, *b)),
                        c.stroke_width(2),
                    ))
                    .map_err(|e| e.to_string())?
                    .label(label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
            }
            legend!(chart, SeriesLabelPosition::UpperRight);
        }};
    }
    if log_x {
        draw!(builder
            .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
            .map_err(|e| e.to_string())?);
    } else {
        draw!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?);
    }
    Ok(())
}

fn sensor_unit(name: &str) -> &'static str {
    if name.starts_with("velocity") {
        "m/s"
    } else if name.starts_with("acceleration") {
        "m/s^2"
    } else {
        "m"
    }
}

/// At most this many panels of each kind (sensors, actuators) in one figure;
/// the CSV and NPZ outputs always hold every channel.
const MAX_PANELS: usize = 6;

/// The height of a figure with `panels` stacked panels, px.
fn stacked_height(panels: usize) -> u32 {
    (SIZE.1 / 2) * panels.max(2) as u32
}

/// Every plot of a run.
pub fn write_all(dir: &Path, built: &Built, out: &Outcome) -> Result<(), CliError> {
    let plant = &built.plant;
    let sensors = &plant.sensor_names()[..plant.sensor_names().len().min(MAX_PANELS)];
    let actuators = &plant.actuator_names()[..plant.actuator_names().len().min(MAX_PANELS)];
    for s in &out.series {
        let t = &s.records[0].1.t;
        let panels = sensors.len() + actuators.len();
        let size = (SIZE.0, stacked_height(panels));
        both!(dir, format!("time_{}", s.name), size, |root| {
            let areas = root.split_evenly((panels.max(1), 1));
            for (j, sensor) in sensors.iter().enumerate() {
                let y: Vec<(String, &[f64], Vec<f64>)> = s
                    .records
                    .iter()
                    .map(|(l, r)| (l.clone(), t.as_slice(), r.sensor(j)))
                    .collect();
                let title = format!("run {}: response at {sensor}", s.name);
                let unit = sensor_unit(sensor);
                line_chart(&areas[j], &title, "time (s)", &format!("response ({unit})"), &y, false)?;
            }
            for (k, actuator) in actuators.iter().enumerate() {
                // Keep the controllers' colours: the open loop has no force
                // curve, so its slot is an empty series.
                let mut u = vec![("open loop (no force)".to_string(), t.as_slice(), vec![0.0; t.len()])];
                u.extend(
                    s.records
                        .iter()
                        .skip(1)
                        .map(|(l, r)| (l.clone(), t.as_slice(), r.force(k))),
                );
                let title = format!("run {}: force of {actuator}", s.name);
                line_chart(&areas[sensors.len() + k], &title, "time (s)", "force (N)", &u, false)?;
            }
            Ok(())
        })?;
    }
    if let Some(frf) = &out.frf {
        let dist = plant.disturbance_names().first().cloned().unwrap_or_default();
        let shown = frf.sensors.len().min(MAX_PANELS);
        let size = if shown <= 1 {
            SIZE
        } else {
            (SIZE.0, stacked_height(shown))
        };
        both!(dir, "frf", size, |root| {
            let areas = root.split_evenly((shown.max(1), 1));
            for (j, sensor) in frf.sensors.iter().take(shown).enumerate() {
                let curves: Vec<(String, &[f64], Vec<f64>)> = frf
                    .curves
                    .iter()
                    .map(|(l, per)| (l.clone(), frf.freqs_hz.as_slice(), per[j].clone()))
                    .collect();
                let title = format!("FRF {dist} -> {sensor}");
                let unit = sensor_unit(sensor);
                let y_label = format!("magnitude (dB re 1 {unit}/N)");
                line_chart(&areas[j], &title, "frequency (Hz)", &y_label, &curves, true)?;
            }
            Ok(())
        })?;
    }
    if !out.loops.is_empty() {
        pole_map(dir, built, out)?;
    }
    if is_line_model(&built.model) {
        mode_shapes(dir, &built.model)?;
    }
    Ok(())
}

/// The pole map: open-loop and each closed loop's poles (Im >= 0), natural
/// frequency up to twice the highest controlled mode.
fn pole_map(dir: &Path, built: &Built, out: &Outcome) -> Result<(), CliError> {
    let plant = &built.plant;
    let open: Vec<(f64, f64)> = plant
        .omega()
        .iter()
        .zip(plant.damping())
        .map(|(&w, &z)| (-z * w, w * (1.0 - z * z).sqrt()))
        .collect();
    let controlled = &out.summary.controlled_modes;
    // Up to the mode above the highest controlled one.
    let last = controlled
        .iter()
        .filter_map(|m| plant.mode_numbers().iter().position(|x| x == m))
        .max()
        .unwrap_or(0);
    let w_max = plant.omega()[(last + 1).min(plant.n_modes() - 1)] * 1.15;
    let sets: Vec<(String, Vec<(f64, f64)>)> = std::iter::once(("open loop".to_string(), open))
        .chain(out.loops.iter().map(|l| {
            (
                l.label.clone(),
                l.closed.poles.iter().map(|p| (p.pole.re, p.pole.im)).collect(),
            )
        }))
        .map(|(l, p)| (l, p.into_iter().filter(|(_, im)| *im <= w_max).collect()))
        .collect();
    both!(dir, "poles", |root| {
        let (x0, x1) = range(sets.iter().flat_map(|s| s.1.iter().map(|p| p.0)).chain([0.0]));
        let x1 = x1.max(0.05 * (x1 - x0));
        let mut chart = ChartBuilder::on(&root)
            .caption("Poles (Im >= 0): open loop vs closed loops", ("sans-serif", 26))
            .margin(12)
            .x_label_area_size(55)
            .y_label_area_size(95)
            .build_cartesian_2d(x0..x1, 0.0..w_max * 1.05)
            .map_err(|e| e.to_string())?;
        mesh!(chart, "real part (1/s)", "imaginary part (rad/s)");
        for (i, (label, pts)) in sets.iter().enumerate() {
            let c = colour(i);
            let size = if i == 0 { 9 } else { 6 };
            if i == 0 {
                chart
                    .draw_series(pts.iter().map(|&p| Cross::new(p, size, c.stroke_width(2))))
                    .map_err(|e| e.to_string())?
                    .label(label.as_str())
                    .legend(move |(x, y)| Cross::new((x + 10, y), 6, c.stroke_width(2)));
            } else {
                chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, size, c.stroke_width(2))))
                    .map_err(|e| e.to_string())?
                    .label(label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 6, c.stroke_width(2)));
            }
        }
        legend!(chart, SeriesLabelPosition::UpperLeft);
        Ok(())
    })
}

/// A model whose nodes lie on the x axis with a y DOF (a beam).
fn is_line_model(model: &ModalModel) -> bool {
    model.dofs().contains(&Dof::Y)
        && model
            .coordinates()
            .is_some_and(|c| c.iter().all(|p| p[1] == 0.0 && p[2] == 0.0))
}

/// The y mode shapes of a beam vs x (m), one curve per mode, each scaled to
/// a largest |value| of 1. Not a beam: nothing is drawn.
pub fn mode_shapes(dir: &Path, model: &ModalModel) -> Result<(), CliError> {
    if !is_line_model(model) {
        return Ok(());
    }
    let Some(coords) = model.coordinates() else {
        return Ok(());
    };
    let x: Vec<f64> = coords.iter().map(|p| p[0]).collect();
    let mut curves = Vec::new();
    for j in 0..model.n_modes() {
        let y: Vec<f64> = model
            .node_ids()
            .iter()
            .map(|&id| model.mode_shape(id, Dof::Y).map(|r| r[j]).unwrap_or(0.0))
            .collect();
        let max = y.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(f64::MIN_POSITIVE);
        curves.push((
            format!("mode {} ({:.2} Hz)", model.mode_numbers()[j], model.frequencies_hz()[j]),
            x.as_slice(),
            y.iter().map(|v| v / max).collect::<Vec<_>>(),
        ));
    }
    both!(dir, "mode_shapes", |root| {
        line_chart(
            &root,
            "Mode shapes (y, normalised to max |phi| = 1)",
            "x (m)",
            "phi_y / max |phi_y|",
            &curves,
            false,
        )
    })
}

/// The single-location placement score vs x (m) along a beam, one curve per
/// candidate DOF (`curves`: label, score per node in node order). Not a
/// beam: nothing is drawn.
pub fn placement_scores(dir: &Path, model: &ModalModel, curves: &[(String, Vec<f64>)]) -> Result<(), CliError> {
    if !is_line_model(model) {
        return Ok(());
    }
    let Some(coords) = model.coordinates() else {
        return Ok(());
    };
    let x: Vec<f64> = coords.iter().map(|p| p[0]).collect();
    let curves: Vec<(String, &[f64], Vec<f64>)> = curves
        .iter()
        .map(|(label, score)| {
            (
                label.clone(),
                x.as_slice(),
                score.iter().map(|v| if v.is_finite() { *v } else { 0.0 }).collect(),
            )
        })
        .collect();
    both!(dir, "placement_score", |root| {
        line_chart(
            &root,
            "Placement score along the beam (target measure - lambda x spillover)",
            "x (m)",
            "score (dimensionless)",
            &curves,
            false,
        )
    })
}

/// Closed-loop FRF percentile bands: frequencies (Hz), the open loop (dB)
/// and the 5 / 50 / 95 % closed-loop curves (dB).
pub type FrfBands = (Vec<f64>, Vec<f64>, [Vec<f64>; 3]);

/// One designed loop's robustness curves for [`robustness`].
pub struct RobustSeries {
    /// Design label.
    pub label: String,
    /// Uniform frequency scalings.
    pub scales: Vec<f64>,
    /// Largest closed-loop real part at each scaling (1/s).
    pub shift_curve: Vec<f64>,
    /// Largest real part of every Monte-Carlo sample (1/s).
    pub max_real_parts: Vec<f64>,
    /// FRF (Hz), open loop (dB), closed-loop 5/50/95 % percentiles (dB)
    /// over sampled stable structures.
    pub bands: Option<FrfBands>,
}

/// The robustness plots: stability margin vs uniform frequency shift
/// (`robust_shift`), the Monte-Carlo histogram of the largest real part
/// (`robust_histogram_<k>`) and the closed-loop FRF percentile bands
/// (`robust_frf_<k>`), k the design's 1-based position.
pub fn robustness(dir: &Path, series: &[RobustSeries]) -> Result<(), CliError> {
    let curves: Vec<(String, &[f64], Vec<f64>)> = series
        .iter()
        .map(|s| (s.label.clone(), s.scales.as_slice(), s.shift_curve.clone()))
        .collect();
    both!(dir, "robust_shift", |root| {
        line_chart(
            &root,
            "Largest closed-loop real part vs uniform frequency scaling (unstable above 0)",
            "frequency scaling (true / model)",
            "largest real part (1/s)",
            &curves,
            false,
        )
    })?;
    for (k, s) in series.iter().enumerate() {
        let stem = format!("robust_histogram_{}", k + 1);
        both!(dir, &stem, |root| { histogram(&root, &s.label, &s.max_real_parts) })?;
        if let Some((f, open, [p5, p50, p95])) = &s.bands {
            let curves = vec![
                ("open loop (model)".to_string(), f.as_slice(), open.clone()),
                ("closed loop, 5 %".to_string(), f.as_slice(), p5.clone()),
                ("closed loop, median".to_string(), f.as_slice(), p50.clone()),
                ("closed loop, 95 %".to_string(), f.as_slice(), p95.clone()),
            ];
            let stem = format!("robust_frf_{}", k + 1);
            let title = format!("{}: |H| over sampled structures", s.label);
            both!(dir, &stem, |root| {
                line_chart(
                    &root,
                    &title,
                    "frequency (Hz)",
                    "|H| (dB re 1 sensor unit / N)",
                    &curves,
                    true,
                )
            })?;
        }
    }
    Ok(())
}

/// Histogram of `values` (finite ones), 50 bins, with the stability
/// boundary (0) marked.
fn histogram<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, label: &str, values: &[f64]) -> Result<(), String> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let (lo, hi) = range(v.iter().copied().chain([0.0]));
    const BINS: usize = 50;
    let width = (hi - lo) / BINS as f64;
    let mut counts = [0usize; BINS];
    for x in &v {
        let b = (((x - lo) / width) as usize).min(BINS - 1);
        counts[b] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
    let unstable = v.iter().filter(|x| **x >= 0.0).count();
    let title = format!(
        "{label}: largest real part of {} sampled structures ({unstable} unstable)",
        v.len()
    );
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(|e| e.to_string())?;
    mesh!(chart, "largest real part (1/s)", "samples");
    chart
        .draw_series(counts.iter().enumerate().map(|(b, &c)| {
            let x0 = lo + b as f64 * width;
            let colour = if x0 + width > 0.0 {
                RGBColor(214, 39, 40)
            } else {
                RGBColor(31, 119, 180)
            };
            Rectangle::new([(x0, 0.0), (x0 + width, c as f64)], colour.filled())
        }))
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(LineSeries::new([(0.0, 0.0), (0.0, top)], BLACK.stroke_width(2)))
        .map_err(|e| e.to_string())?;
    Ok(())
}
