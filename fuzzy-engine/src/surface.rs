//! Inference surfaces: an output over a grid of two inputs, as a readable table and as a
//! precomputed lookup for the control loop.

use std::fmt::Write as _;

use crate::engine::{Engine, Scratch};
use crate::error::EvalError;

/// An output evaluated over a grid of one or two inputs, the others held at their universe
/// midpoints.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    /// Name of the input along the columns.
    pub x_name: String,
    /// Name of the input along the rows (`None` for a one-input system).
    pub y_name: Option<String>,
    /// Name of the output.
    pub output_name: String,
    /// Column values.
    pub xs: Vec<f64>,
    /// Row values (one row for a one-input system).
    pub ys: Vec<f64>,
    /// `values[row][column]`; NaN where no rule fired and there is no default.
    pub values: Vec<Vec<f64>>,
}

/// `n` evenly spaced values from `min` to `max` inclusive.
#[must_use]
pub fn grid(min: f64, max: f64, n: usize) -> Vec<f64> {
    if n < 2 {
        return vec![0.5 * (min + max)];
    }
    (0..n)
        .map(|i| {
            let t = i as f64 / (n - 1) as f64;
            // Exact ends and an exact centre on symmetric universes keep tables readable.
            if i == n - 1 {
                max
            } else {
                min + t * (max - min)
            }
        })
        .map(|v| {
            if v.abs() < 1e-12 * (max - min).abs() {
                0.0
            } else {
                v
            }
        })
        .collect()
}

impl Surface {
    /// Evaluates output `output` over `nx` values of input `x` and `ny` of input `y`.
    ///
    /// # Errors
    /// Only for indices out of range or a NaN produced by the engine's inputs (never for grid
    /// values); no-rule-fired points become NaN cells.
    pub fn compute(
        engine: &Engine,
        x: usize,
        y: Option<usize>,
        output: usize,
        nx: usize,
        ny: usize,
    ) -> Result<Self, EvalError> {
        let arity = |what, expected, got| EvalError::Arity {
            what,
            expected,
            got,
        };
        let inputs = engine.inputs();
        if x >= inputs.len() || y.is_some_and(|y| y >= inputs.len()) {
            return Err(arity("inputs", inputs.len(), x.max(y.unwrap_or(0)) + 1));
        }
        if output >= engine.outputs().len() {
            return Err(arity("outputs", engine.outputs().len(), output + 1));
        }
        let xs = grid(inputs[x].universe.min, inputs[x].universe.max, nx);
        let ys = match y {
            Some(y) => grid(inputs[y].universe.min, inputs[y].universe.max, ny),
            None => vec![f64::NAN],
        };
        let mut point: Vec<f64> = inputs
            .iter()
            .map(|v| 0.5 * (v.universe.min + v.universe.max))
            .collect();
        let mut out = vec![0.0; engine.outputs().len()];
        let mut scratch = engine.scratch();
        let mut values = Vec::with_capacity(ys.len());
        for &yv in &ys {
            let mut row = Vec::with_capacity(xs.len());
            if let Some(y) = y {
                point[y] = yv;
            }
            for &xv in &xs {
                point[x] = xv;
                row.push(match engine.evaluate(&point, &mut out, &mut scratch) {
                    Ok(_) | Err(EvalError::NoRuleFired { .. }) => out[output],
                    Err(e) => return Err(e),
                });
            }
            values.push(row);
        }
        Ok(Self {
            x_name: inputs[x].name.clone(),
            y_name: y.map(|y| inputs[y].name.clone()),
            output_name: engine.outputs()[output].var.name.clone(),
            xs,
            ys,
            values,
        })
    }

    /// The surface for the first output over the first two inputs (or the only one).
    ///
    /// # Errors
    /// As [`Surface::compute`].
    pub fn default_for(engine: &Engine, n: usize) -> Result<Self, EvalError> {
        let y = (engine.inputs().len() > 1).then_some(1);
        Self::compute(engine, 0, y, 0, n, n)
    }

    /// The table as text: `x` values across the top, `y` values down the left, with
    /// `decimals` digits.
    #[must_use]
    pub fn to_text(&self, decimals: usize) -> String {
        let cell_width = decimals + 4;
        let mut s = String::new();
        let y_label = self.y_name.as_deref().unwrap_or("");
        let _ = writeln!(
            s,
            "{} over {} (columns){}",
            self.output_name,
            self.x_name,
            self.y_name
                .as_ref()
                .map(|n| format!(" and {n} (rows)"))
                .unwrap_or_default()
        );
        let label_width = cell_width.max(y_label.len() + 1);
        let _ = write!(
            s,
            "{:>label_width$} |",
            format!("{y_label}\\{}", self.x_name)
                .chars()
                .take(label_width)
                .collect::<String>()
        );
        for x in &self.xs {
            let _ = write!(s, " {:>cell_width$}", fmt_num(*x, decimals));
        }
        s.push('\n');
        let _ = writeln!(
            s,
            "{}-+{}",
            "-".repeat(label_width),
            "-".repeat((cell_width + 1) * self.xs.len())
        );
        for (y, row) in self.ys.iter().zip(&self.values) {
            let label = if y.is_nan() {
                String::new()
            } else {
                fmt_num(*y, decimals)
            };
            let _ = write!(s, "{label:>label_width$} |");
            for v in row {
                let _ = write!(s, " {:>cell_width$}", fmt_num(*v, decimals));
            }
            s.push('\n');
        }
        s
    }

    /// Largest absolute difference from `other` over the same grid, with its position
    /// `(x, y, self value, other value)`; `None` when the grids differ.
    #[must_use]
    pub fn max_difference(&self, other: &Self) -> Option<(f64, f64, f64, f64, f64)> {
        if self.xs != other.xs || self.ys.len() != other.ys.len() {
            return None;
        }
        let mut best: Option<(f64, f64, f64, f64, f64)> = None;
        for (r, (a_row, b_row)) in self.values.iter().zip(&other.values).enumerate() {
            for (c, (&a, &b)) in a_row.iter().zip(b_row).enumerate() {
                let d = if a.is_nan() && b.is_nan() {
                    0.0
                } else if a.is_nan() || b.is_nan() {
                    f64::INFINITY
                } else {
                    (a - b).abs()
                };
                if best.is_none_or(|bst| d > bst.0) {
                    best = Some((d, self.xs[c], self.ys[r], a, b));
                }
            }
        }
        best
    }
}

/// A number for tables: fixed decimals, no negative zero, `none` for NaN.
#[must_use]
pub fn fmt_num(v: f64, decimals: usize) -> String {
    if v.is_nan() {
        return "none".to_string();
    }
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// A precomputed two-input surface with bilinear interpolation: the control loop's fastest path.
///
/// Between grid nodes the true surface is not bilinear; [`SurfaceTable::error_bound`] measures
/// how far it strays.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceTable {
    x_min: f64,
    x_max: f64,
    y_min: f64,
    y_max: f64,
    nx: usize,
    ny: usize,
    x_scale: f64,
    y_scale: f64,
    values: Vec<f64>,
}

impl SurfaceTable {
    /// Tabulates output `output` of a two-input engine on an `nx` x `ny` grid (each at least 2).
    ///
    /// # Errors
    /// When the engine does not have exactly two inputs, or a grid point has no rule fired and
    /// the output no default.
    pub fn build(engine: &Engine, output: usize, nx: usize, ny: usize) -> Result<Self, EvalError> {
        if engine.inputs().len() != 2 {
            return Err(EvalError::Arity {
                what: "inputs",
                expected: 2,
                got: engine.inputs().len(),
            });
        }
        let (nx, ny) = (nx.max(2), ny.max(2));
        let s = Surface::compute(engine, 0, Some(1), output, nx, ny)?;
        if s.values.iter().flatten().any(|v| v.is_nan()) {
            return Err(EvalError::NoRuleFired {
                output: s.output_name,
            });
        }
        let (xu, yu) = (engine.inputs()[0].universe, engine.inputs()[1].universe);
        Ok(Self {
            x_min: xu.min,
            x_max: xu.max,
            y_min: yu.min,
            y_max: yu.max,
            nx,
            ny,
            x_scale: (nx - 1) as f64 / xu.width(),
            y_scale: (ny - 1) as f64 / yu.width(),
            values: s.values.into_iter().flatten().collect(),
        })
    }

    /// Interpolated output at `(x, y)`, inputs clamped to their universes; NaN in gives NaN out
    /// (check inputs before, as [`Engine::evaluate`] does).
    #[must_use]
    #[inline]
    pub fn lookup(&self, x: f64, y: f64) -> f64 {
        let fx = ((x.clamp(self.x_min, self.x_max) - self.x_min) * self.x_scale)
            .min((self.nx - 1) as f64);
        let fy = ((y.clamp(self.y_min, self.y_max) - self.y_min) * self.y_scale)
            .min((self.ny - 1) as f64);
        let ix = (fx as usize).min(self.nx - 2);
        let iy = (fy as usize).min(self.ny - 2);
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let row = iy * self.nx + ix;
        let v00 = self.values[row];
        let v01 = self.values[row + 1];
        let v10 = self.values[row + self.nx];
        let v11 = self.values[row + self.nx + 1];
        let top = v00 + (v01 - v00) * tx;
        let bottom = v10 + (v11 - v10) * tx;
        top + (bottom - top) * ty
    }

    /// The largest |table - engine| found on a grid `refine` times finer than the table's
    /// (cell corners, edges and interiors), with the point where it occurs.
    ///
    /// # Errors
    /// As [`Engine::evaluate`].
    pub fn error_bound(
        &self,
        engine: &Engine,
        output: usize,
        refine: usize,
    ) -> Result<(f64, f64, f64), EvalError> {
        let refine = refine.max(1);
        let mut scratch: Scratch = engine.scratch();
        let mut out = vec![0.0; engine.outputs().len()];
        let mut worst = (0.0, self.x_min, self.y_min);
        for x in grid(self.x_min, self.x_max, (self.nx - 1) * refine + 1) {
            for y in grid(self.y_min, self.y_max, (self.ny - 1) * refine + 1) {
                engine.evaluate(&[x, y], &mut out, &mut scratch)?;
                let e = (self.lookup(x, y) - out[output]).abs();
                if e > worst.0 {
                    worst = (e, x, y);
                }
            }
        }
        Ok(worst)
    }
}
