//! Percentile-distribution plots of latency histograms (as HdrHistogram's own plotter: x is
//! `1/(1-p)` on a log axis, so p90, p99, p99.9 are evenly spaced).

use std::path::Path;

use plotters::prelude::*;

use crate::timing::LatencyHistogram;

/// Writes a PNG with one line per non-empty histogram.
pub fn plot_percentiles(
    path: &Path,
    title: &str,
    histograms: &[&LatencyHistogram],
) -> Result<(), String> {
    super::register_font();
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (1200, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let series: Vec<(&str, Vec<(f64, f64)>)> = histograms
        .iter()
        .filter(|h| h.count() > 0)
        .map(|h| {
            let points = h
                .histogram
                .iter_quantiles(4)
                .filter(|v| v.quantile_iterated_to() < 1.0)
                .map(|v| {
                    (
                        1.0 / (1.0 - v.quantile_iterated_to()),
                        (v.value_iterated_to() as f64 / 1e3).max(0.01),
                    )
                })
                .collect();
            (h.name.as_str(), points)
        })
        .collect();
    let y_max = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|x| x.1))
        .fold(1.0_f64, f64::max)
        * 1.5;
    let x_max = series
        .iter()
        .flat_map(|(_, p)| p.iter().map(|x| x.0))
        .fold(10.0_f64, f64::max)
        * 1.5;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 26))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((1.0_f64..x_max).log_scale(), (0.01_f64..y_max).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("percentile (x = 1/(1-p): 10 = p90, 100 = p99, 1000 = p99.9)")
        .y_desc("latency [us]")
        .draw()
        .map_err(|e| err(&e))?;
    for (k, (name, points)) in series.into_iter().enumerate() {
        let color = super::PALETTE[k % super::PALETTE.len()];
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}
