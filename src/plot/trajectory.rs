//! The PNG plots of a run's trajectory: joints, tracking errors, torques, one panel per joint.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::record::{Row, RunRecord};

/// One line on a panel.
struct Line {
    label: &'static str,
    color: RGBColor,
    points: Vec<(f64, f64)>,
}

/// Draws one panel per joint in a grid of three columns.
fn joint_grid(path: &Path, title: &str, unit: &str, panels: &[Vec<Line>]) -> Result<(), String> {
    super::register_font();
    let n = panels.len();
    let rows = n.div_ceil(3);
    let root = BitMapBackend::new(path, (1500, 380 * rows as u32 + 50)).into_drawing_area();
    let err = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(title, ("sans-serif", 26))
        .map_err(|e| err(&e))?;
    for (i, (area, lines)) in root.split_evenly((rows, 3)).iter().zip(panels).enumerate() {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for line in lines {
            for &(x, y) in &line.points {
                if y.is_finite() {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        if x0 >= x1 {
            continue;
        }
        let pad = ((y1 - y0) * 0.05).max(1e-12);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("joint {}", i + 1), ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("t [s]")
            .y_desc(unit)
            .y_label_formatter(&|v| format!("{v:.2e}"))
            .draw()
            .map_err(|e| err(&e))?;
        for line in lines {
            let color = line.color;
            chart
                .draw_series(LineSeries::new(
                    line.points.iter().copied(),
                    color.stroke_width(2),
                ))
                .map_err(|e| err(&e))?
                .label(line.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))
}

const PLANT: RGBColor = RGBColor(31, 119, 180);
const IDEAL: RGBColor = RGBColor(214, 39, 40);
const DESIRED: RGBColor = RGBColor(40, 40, 40);

/// Writes `joints.png` (desired vs actual, plant vs ideal model), `errors.png` (tracking
/// errors, when there is a reference) and `torques.png` into `dir`.
pub fn write_plots<const N: usize>(
    dir: &Path,
    plant: &RunRecord<N>,
    ideal: Option<&RunRecord<N>>,
) -> Result<Vec<PathBuf>, String> {
    type Quantity<'a, const N: usize> = &'a dyn Fn(&Row<N>, usize) -> f64;
    let series = |record: &RunRecord<N>, f: Quantity<N>, i: usize| -> Vec<(f64, f64)> {
        record.rows.iter().map(|r| (r.t, f(r, i))).collect()
    };
    // Per joint: the plant's line, the ideal model's (when compared) and optionally the
    // desired trajectory's, all of one quantity.
    let panels = |quantity: Quantity<N>, desired: Option<Quantity<N>>| -> Vec<Vec<Line>> {
        (0..N)
            .map(|i| {
                let mut lines = Vec::new();
                if let Some(d) = desired {
                    lines.push(Line {
                        label: "desired",
                        color: DESIRED,
                        points: series(plant, d, i),
                    });
                }
                lines.push(Line {
                    label: "plant (PM)",
                    color: PLANT,
                    points: series(plant, quantity, i),
                });
                if let Some(ideal) = ideal {
                    lines.push(Line {
                        label: "ideal model (MM)",
                        color: IDEAL,
                        points: series(ideal, quantity, i),
                    });
                }
                lines
            })
            .collect()
    };
    let has_reference = plant.rows.first().is_some_and(|r| r.desired.is_some());
    let desired_q = |r: &Row<N>, i: usize| r.desired.map_or(f64::NAN, |d| d.q[i]);
    let error = |r: &Row<N>, i: usize| r.desired.map_or(f64::NAN, |d| d.q[i] - r.q[i]);
    let mut figures: Vec<(&str, &str, &str, Vec<Vec<Line>>)> = vec![(
        "joints.png",
        "Joint positions",
        "q [rad]",
        panels(
            &|r, i| r.q[i],
            has_reference.then_some(&desired_q as Quantity<N>),
        ),
    )];
    if has_reference {
        figures.push((
            "errors.png",
            "Tracking error e = q_des - q",
            "e [rad]",
            panels(&error, None),
        ));
    }
    figures.push((
        "torques.png",
        "Commanded torque",
        "tau [N m]",
        panels(&|r, i| r.tau[i], None),
    ));
    let mut written = Vec::new();
    for (file, title, unit, lines) in figures {
        let path = dir.join(file);
        joint_grid(&path, title, unit, &lines)?;
        written.push(path);
    }
    Ok(written)
}
