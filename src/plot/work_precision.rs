//! Work-precision plots: error against cost, both on log axes, one line of points per
//! integrator family (as in Hairer and Wanner's comparisons of ODE solvers).

use std::path::Path;

use plotters::prelude::*;

/// One family of settings: its name and `(cost, error, label)` per setting.
pub struct WorkPrecisionSeries<'a> {
    pub name: &'a str,
    pub points: Vec<(f64, f64, String)>,
}

/// Writes a PNG: x is the cost (`x_desc`, log), y the error (`y_desc`, log); each point
/// carries its label. Non-positive values are drawn at the axis floor.
pub fn plot_work_precision(
    path: &Path,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[WorkPrecisionSeries],
) -> Result<(), String> {
    super::register_font();
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let all = || series.iter().flat_map(|s| s.points.iter());
    let bounds = |f: fn(&(f64, f64, String)) -> f64| {
        let (lo, hi) = all()
            .map(f)
            .filter(|v| *v > 0.0 && v.is_finite())
            .fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| {
                (lo.min(v), hi.max(v))
            });
        if lo.is_finite() {
            (lo / 2.0, hi * 2.0)
        } else {
            (1e-3, 1.0)
        }
    };
    let (x_lo, x_hi) = bounds(|p| p.0);
    let (y_lo, y_hi) = bounds(|p| p.1);
    let root = BitMapBackend::new(path, (1200, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d((x_lo..x_hi).log_scale(), (y_lo..y_hi).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&|v| format!("{v:.3}"))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(|e| err(&e))?;
    for (k, s) in series.iter().enumerate() {
        let color = super::PALETTE[k % super::PALETTE.len()];
        let xy: Vec<(f64, f64)> = s
            .points
            .iter()
            .map(|(x, y, _)| (x.max(x_lo), y.max(y_lo)))
            .collect();
        chart
            .draw_series(LineSeries::new(xy.clone(), color.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(s.name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(xy.iter().zip(&s.points).map(|(&(x, y), (_, _, label))| {
                EmptyElement::at((x, y))
                    + Circle::new((0, 0), 4, color.filled())
                    + Text::new(label.clone(), (6, -14), ("sans-serif", 14))
            }))
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}
