//! Pictures for people: inference surfaces as heat maps and membership functions as curves
//! (plotters, bitmap backend, with the DejaVu Sans font embedded so no system font is needed).

use std::path::Path;
use std::sync::Once;

use fuzzy_engine::surface::grid;
use fuzzy_engine::{Engine, Surface};
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::FontStyle;

use crate::{Error, Result};

/// Samples per membership curve.
const CURVE_SAMPLES: usize = 401;

static FONT: Once = Once::new();

pub(crate) fn register_font() {
    FONT.call_once(|| {
        // The font is a valid TTF shipped by the dejavu crate; failure would only mean
        // missing labels, so it is not an error of the picture.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

/// Checks that a picture can be written at `path` before drawing it: the drawing library
/// reports these as its own debug structures, which say nothing to a person.
///
/// # Errors
/// A name that does not end in `.png`, or a folder that does not exist.
pub fn check_png_path(path: &Path) -> Result<()> {
    let err = |message: String| Error::Plot {
        path: path.to_path_buf(),
        message,
    };
    let png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        return Err(err(
            "pictures are written as PNG: name the file NAME.png".into()
        ));
    }
    if path.is_dir() {
        return Err(err("this is a folder; name a file NAME.png in it".into()));
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(dir) = parent {
        if !dir.is_dir() {
            return Err(err(format!("the folder {} does not exist", dir.display())));
        }
    }
    Ok(())
}

fn plot_err(path: &Path) -> impl Fn(String) -> Error + '_ {
    move |message| Error::Plot {
        path: path.to_path_buf(),
        message,
    }
}

/// A diverging colour for `t` in [-1, 1]: blue for negative, white at 0, red for positive.
#[must_use]
pub fn diverging(t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(-1.0, 1.0) };
    let fade = |c: u8, w: f64| (f64::from(c) * w + 255.0 * (1.0 - w)).round() as u8;
    if t < 0.0 {
        RGBColor(fade(33, -t), fade(102, -t), fade(172, -t))
    } else {
        RGBColor(fade(178, t), fade(24, t), fade(43, t))
    }
}

/// What a surface's picture labels its axes and colour bar with, from the engine it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceAxes {
    /// The column input's unit (empty when it has none).
    pub x_unit: String,
    /// The row input's unit.
    pub y_unit: String,
    /// The output's unit.
    pub output_unit: String,
    /// The output's universe `(min, max)`: the colour scale spans it, so two pictures of one
    /// output compare by colour.
    pub output_range: (f64, f64),
}

impl SurfaceAxes {
    /// The units and output universe of `surface`'s variables in `engine` (by name).
    #[must_use]
    pub fn of(engine: &Engine, surface: &Surface) -> Self {
        let unit = |name: Option<&str>| {
            name.and_then(|n| engine.inputs().iter().find(|v| v.name == n))
                .map_or(String::new(), |v| v.unit.clone())
        };
        let out = engine
            .outputs()
            .iter()
            .find(|o| o.var.name == surface.output_name);
        Self {
            x_unit: unit(Some(&surface.x_name)),
            y_unit: unit(surface.y_name.as_deref()),
            output_unit: out.map_or(String::new(), |o| o.var.unit.clone()),
            output_range: out.map_or((-1.0, 1.0), |o| (o.var.universe.min, o.var.universe.max)),
        }
    }
}

/// `name [unit]`, or the name alone.
fn with_unit(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

/// The colour of `v` on a scale: sequential (viridis) over `range`, or diverging around 0 for
/// differences (`range` then +-its larger end).
fn scale_colour(v: f64, (lo, hi): (f64, f64), diverging_scale: bool) -> RGBColor {
    if !v.is_finite() {
        return RGBColor(200, 200, 200);
    }
    if diverging_scale {
        let m = lo.abs().max(hi.abs()).max(1e-12);
        return diverging(v / m);
    }
    let span = (hi - lo).max(1e-12);
    let t = ((v - lo) / span).clamp(0.0, 1.0);
    let c = ViridisRGB::get_color_normalized(t, 0.0, 1.0);
    RGBColor(c.0, c.1, c.2)
}

/// One panel of a surface picture: a heat map of a two-input surface (grey where no rule
/// fired), or the curve of a one-input system.
#[allow(clippy::too_many_arguments)]
fn surface_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    surface: &Surface,
    axes: &SurfaceAxes,
    title: &str,
    range: (f64, f64),
    diverging_scale: bool,
    value_label: &str,
    err: &dyn Fn(String) -> Error,
) -> Result<()> {
    let xs = &surface.xs;
    let half = |v: &[f64]| {
        if v.len() > 1 {
            0.5 * (v[1] - v[0])
        } else {
            0.5
        }
    };
    if surface.y_name.is_none() {
        // One input: the output over it, with the universe as the value axis.
        let (lo, hi) = range;
        let pad = 0.05 * (hi - lo).abs().max(1e-9);
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(xs[0]..xs[xs.len() - 1], (lo - pad)..(hi + pad))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(with_unit(&surface.x_name, &axes.x_unit))
            .y_desc(value_label)
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let row = surface.values.first().cloned().unwrap_or_default();
        // No rule fired: a gap in the line, not a fall to zero.
        let mut run = Vec::new();
        for (&x, &v) in xs.iter().zip(&row) {
            if v.is_finite() {
                run.push((x, v));
            } else if !run.is_empty() {
                chart
                    .draw_series(LineSeries::new(
                        std::mem::take(&mut run),
                        BLUE.stroke_width(2),
                    ))
                    .map_err(|e| err(e.to_string()))?;
            }
        }
        if !run.is_empty() {
            chart
                .draw_series(LineSeries::new(run, BLUE.stroke_width(2)))
                .map_err(|e| err(e.to_string()))?;
        }
        return Ok(());
    }
    let ys = &surface.ys;
    let (hx, hy) = (half(xs), half(ys));
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(
            (xs[0] - hx)..(xs[xs.len() - 1] + hx),
            (ys[0] - hy)..(ys[ys.len() - 1] + hy),
        )
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(with_unit(&surface.x_name, &axes.x_unit))
        .y_desc(with_unit(
            surface.y_name.as_deref().unwrap_or(""),
            &axes.y_unit,
        ))
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let cells = ys.iter().zip(&surface.values).flat_map(|(&y, row)| {
        xs.iter().zip(row).map(move |(&x, &v)| {
            Rectangle::new(
                [(x - hx, y - hy), (x + hx, y + hy)],
                scale_colour(v, range, diverging_scale).filled(),
            )
        })
    });
    chart.draw_series(cells).map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// A colour bar for `range`, labelled `label`.
fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    range: (f64, f64),
    diverging_scale: bool,
    label: &str,
    err: &dyn Fn(String) -> Error,
) -> Result<()> {
    let (lo, hi) = if diverging_scale {
        let m = range.0.abs().max(range.1.abs()).max(1e-12);
        (-m, m)
    } else {
        range
    };
    let mut legend = ChartBuilder::on(area)
        .margin_top(48)
        .margin_bottom(60)
        .margin_right(8)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| err(e.to_string()))?;
    legend
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let steps = 100;
    let dv = (hi - lo) / f64::from(steps);
    legend
        .draw_series((0..steps).map(|i| {
            let v = lo + dv * f64::from(i);
            Rectangle::new(
                [(0.0, v), (1.0, v + dv)],
                scale_colour(v + 0.5 * dv, (lo, hi), diverging_scale).filled(),
            )
        }))
        .map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Draws `surface` into a PNG: a heat map over its two inputs with labelled axes (units from
/// `axes`) and a colour bar spanning the output's universe, or for a one-input system the
/// output's curve.
///
/// # Errors
/// When the picture cannot be drawn or written.
pub fn surface_png(surface: &Surface, axes: &SurfaceAxes, path: &Path) -> Result<()> {
    check_png_path(path)?;
    register_font();
    let err = plot_err(path);
    let root = BitMapBackend::new(path, (940, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let label = with_unit(&surface.output_name, &axes.output_unit);
    let title = match &surface.y_name {
        Some(y) => format!("{} over {} and {y}", surface.output_name, surface.x_name),
        None => format!("{} over {}", surface.output_name, surface.x_name),
    };
    if surface.y_name.is_none() {
        surface_panel(
            &root,
            surface,
            axes,
            &title,
            axes.output_range,
            false,
            &label,
            &err,
        )?;
    } else {
        let (main, bar) = root.split_horizontally(800);
        surface_panel(
            &main,
            surface,
            axes,
            &title,
            axes.output_range,
            false,
            &label,
            &err,
        )?;
        colour_bar(&bar, axes.output_range, false, &label, &err)?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Draws a difference of two surfaces of one output into a PNG: A, B (on the output's
/// universe) and B - A (diverging around 0), side by side.
///
/// # Errors
/// Surfaces on different grids, or a picture that cannot be drawn or written.
pub fn surface_diff_png(a: &Surface, b: &Surface, axes: &SurfaceAxes, path: &Path) -> Result<()> {
    check_png_path(path)?;
    if a.xs != b.xs || a.ys != b.ys {
        return Err(Error::Plot {
            path: path.to_path_buf(),
            message: "the two surfaces are on different grids".into(),
        });
    }
    register_font();
    let err = plot_err(path);
    let mut delta = a.clone();
    let mut largest = 0.0f64;
    for (r, row) in delta.values.iter_mut().enumerate() {
        for (c, v) in row.iter_mut().enumerate() {
            *v = b.values[r][c] - a.values[r][c];
            if v.is_finite() {
                largest = largest.max(v.abs());
            }
        }
    }
    let root = BitMapBackend::new(path, (1800, 620)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((1, 3));
    let label = with_unit(&a.output_name, &axes.output_unit);
    for (k, (surface, title)) in [(a, "A"), (b, "B")].into_iter().enumerate() {
        let (main, bar) = panels[k].split_horizontally(470);
        surface_panel(
            &main,
            surface,
            axes,
            title,
            axes.output_range,
            false,
            &label,
            &err,
        )?;
        if surface.y_name.is_some() {
            colour_bar(&bar, axes.output_range, false, &label, &err)?;
        }
    }
    let (main, bar) = panels[2].split_horizontally(470);
    let m = largest.max(1e-12);
    let delta_label = format!("B - A of {label}");
    surface_panel(
        &main,
        &delta,
        axes,
        "B - A",
        (-m, m),
        true,
        &delta_label,
        &err,
    )?;
    if delta.y_name.is_some() {
        colour_bar(&bar, (-m, m), true, &delta_label, &err)?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// Draws the membership functions of every input and output, one panel per variable, into a
/// PNG.
///
/// # Errors
/// When the picture cannot be drawn or written.
pub fn memberships_png(engine: &Engine, path: &Path) -> Result<()> {
    check_png_path(path)?;
    register_font();
    let err = plot_err(path);
    let vars: Vec<(&fuzzy_engine::engine::Variable, &str)> = engine
        .inputs()
        .iter()
        .map(|v| (v, "input"))
        .chain(engine.outputs().iter().map(|o| (&o.var, "output")))
        .collect();
    let height = 300 * vars.len() as u32;
    let root = BitMapBackend::new(path, (1000, height.max(300))).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let panels = root.split_evenly((vars.len(), 1));
    for ((var, role), panel) in vars.iter().zip(panels.iter()) {
        let u = var.universe;
        let unit = if var.unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", var.unit)
        };
        let mut chart = ChartBuilder::on(panel)
            .caption(format!("{role} {}{unit}", var.name), ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(32)
            .y_label_area_size(44)
            .build_cartesian_2d(u.min..u.max, 0.0..1.12)
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let xs = grid(u.min, u.max, CURVE_SAMPLES);
        for (k, term) in var.terms.iter().enumerate() {
            let color = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    xs.iter().map(|&x| (x, term.mf.eval(x))),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(e.to_string()))?;
            let at = term.peak.clamp(u.min, u.max);
            chart
                .draw_series(std::iter::once(Text::new(
                    term.name.clone(),
                    (at, 1.08),
                    ("sans-serif", 14).into_font().color(&color).pos(
                        plotters::style::text_anchor::Pos::new(
                            plotters::style::text_anchor::HPos::Center,
                            plotters::style::text_anchor::VPos::Center,
                        ),
                    ),
                )))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}
