//! Pictures for people: inference surfaces as heat maps and membership functions as curves
//! (plotters, bitmap backend, with the DejaVu Sans font embedded so no system font is needed).

use std::path::Path;
use std::sync::Once;

use fuzzy_engine::surface::grid;
use fuzzy_engine::{Engine, Surface};
use plotters::prelude::*;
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

/// Draws `surface` as a heat map with its axes and a colour bar into a PNG.
///
/// # Errors
/// When the picture cannot be drawn or written.
pub fn surface_png(surface: &Surface, path: &Path) -> Result<()> {
    check_png_path(path)?;
    register_font();
    let err = plot_err(path);
    let root = BitMapBackend::new(path, (900, 760)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let (main, bar) = root.split_horizontally(780);
    let finite: Vec<f64> = surface
        .values
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let vmax = finite.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12);
    let xs = &surface.xs;
    let ys = if surface.y_name.is_some() {
        surface.ys.clone()
    } else {
        vec![0.0]
    };
    let half = |v: &[f64]| {
        if v.len() > 1 {
            0.5 * (v[1] - v[0])
        } else {
            0.5
        }
    };
    let (hx, hy) = (half(xs), half(&ys));
    let x_range = (xs[0] - hx)..(xs[xs.len() - 1] + hx);
    let y_range = (ys[0] - hy)..(ys[ys.len() - 1] + hy);
    let title = format!(
        "{} over {} and {}",
        surface.output_name,
        surface.x_name,
        surface.y_name.as_deref().unwrap_or("-")
    );
    let mut chart = ChartBuilder::on(&main)
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(x_range, y_range)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(surface.x_name.as_str())
        .y_desc(surface.y_name.as_deref().unwrap_or(""))
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let cells = ys.iter().zip(&surface.values).flat_map(|(&y, row)| {
        xs.iter().zip(row).map(move |(&x, &v)| {
            Rectangle::new(
                [(x - hx, y - hy), (x + hx, y + hy)],
                diverging(v / vmax).filled(),
            )
        })
    });
    chart.draw_series(cells).map_err(|e| err(e.to_string()))?;

    let mut legend = ChartBuilder::on(&bar)
        .margin_top(48)
        .margin_bottom(60)
        .margin_right(8)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, -vmax..vmax)
        .map_err(|e| err(e.to_string()))?;
    legend
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    let steps = 100;
    let dv = 2.0 * vmax / f64::from(steps);
    legend
        .draw_series((0..steps).map(|i| {
            let v = -vmax + dv * f64::from(i);
            Rectangle::new(
                [(0.0, v), (1.0, v + dv)],
                diverging((v + 0.5 * dv) / vmax).filled(),
            )
        }))
        .map_err(|e| err(e.to_string()))?;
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
