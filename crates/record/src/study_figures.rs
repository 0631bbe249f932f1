//! PNG figures of a Monte Carlo study (`lsms montecarlo`): histograms of max |e_i| per joint with the
//! bound of Theorem 1 or 2 drawn, and a scatter of an error against one dispersed parameter.

use crate::figures::{encode_png, register_font};
use crate::RecordError;
use plotters::prelude::*;

/// Size (px) of the histogram figure (three panels side by side).
pub const HISTOGRAM_SIZE: (u32, u32) = (1500, 550);
/// Size (px) of the scatter figure.
pub const SCATTER_SIZE: (u32, u32) = (900, 650);

/// One histogram panel: a title, the values, and a bound to draw as a vertical line (the smallest
/// bound over the runs and the median, as the bound varies from run to run).
pub struct HistogramPanel<'a> {
    /// Panel title, e.g. `max |e1| [deg]`.
    pub title: String,
    /// The values (NaN ignored).
    pub values: &'a [f64],
    /// Bounds drawn as vertical lines, with their labels.
    pub bounds: Vec<(f64, String)>,
}

fn err<E: std::fmt::Display>(e: E) -> RecordError {
    RecordError(format!("study figure: {e}"))
}

fn save(buf: &[u8], size: (u32, u32)) -> Result<Vec<u8>, RecordError> {
    encode_png(buf, size).map_err(err)
}

/// Number of bins of a histogram of n values (√n, at least 10, at most 60).
fn bins(n: usize) -> usize {
    ((n as f64).sqrt().ceil() as usize).clamp(10, 60)
}

/// Histograms of the panels side by side, as PNG bytes.
pub fn histograms_png(title: &str, panels: &[HistogramPanel]) -> Result<Vec<u8>, RecordError> {
    register_font();
    let size = HISTOGRAM_SIZE;
    let mut buf = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 24)).map_err(err)?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (p, area) in panels.iter().zip(areas.iter()) {
            let v: Vec<f64> = p.values.iter().copied().filter(|x| x.is_finite()).collect();
            let hi_v = v.iter().copied().fold(0.0, f64::max);
            let hi_b = p
                .bounds
                .iter()
                .map(|b| b.0)
                .filter(|b| b.is_finite())
                .fold(0.0, f64::max);
            let hi = (hi_v.max(hi_b) * 1.08).max(1e-6);
            let nb = bins(v.len());
            let w = hi_v.max(1e-12) * 1.0001 / nb as f64;
            let mut counts = vec![0u32; nb];
            for x in &v {
                counts[((x / w) as usize).min(nb - 1)] += 1;
            }
            let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
            let mut chart = ChartBuilder::on(area)
                .caption(&p.title, ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(0.0..hi, 0.0..top)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc(p.title.as_str())
                .y_desc("runs")
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(err)?;
            chart
                .draw_series(counts.iter().enumerate().map(|(i, &c)| {
                    Rectangle::new(
                        [(i as f64 * w, 0.0), ((i + 1) as f64 * w, c as f64)],
                        RGBColor(70, 110, 180).filled(),
                    )
                }))
                .map_err(err)?;
            let colors = [RGBColor(200, 40, 40), RGBColor(230, 140, 20)];
            for (k, (b, label)) in p.bounds.iter().enumerate() {
                if !b.is_finite() {
                    continue;
                }
                let c = colors[k % colors.len()];
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(*b, 0.0), (*b, top)],
                        c.stroke_width(3),
                    )))
                    .map_err(err)?
                    .label(label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                    });
            }
            if !p.bounds.is_empty() {
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font(("sans-serif", 14))
                    .position(SeriesLabelPosition::UpperRight)
                    .draw()
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    save(&buf, size)
}

/// A scatter of `ys` against `xs` (NaN pairs ignored) with an optional second series (e.g. the
/// run's own bound), as PNG bytes.
pub fn scatter_png(
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    ys: &[f64],
    bounds: Option<&[f64]>,
) -> Result<Vec<u8>, RecordError> {
    register_font();
    let size = SCATTER_SIZE;
    let mut buf = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let pts: Vec<(f64, f64)> = xs
            .iter()
            .zip(ys)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| (*x, *y))
            .collect();
        let bpts: Vec<(f64, f64)> = bounds
            .map(|b| {
                xs.iter()
                    .zip(b)
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .map(|(x, y)| (*x, *y))
                    .collect()
            })
            .unwrap_or_default();
        let all = pts.iter().chain(bpts.iter());
        let (mut x0, mut x1, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
        for (x, y) in all {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y1 = y1.max(*y);
        }
        if !(x0.is_finite() && x1.is_finite()) {
            // No run to draw: an empty frame.
            (x0, x1) = (0.0, 1.0);
        }
        if !(x0 < x1) {
            x0 -= 0.5;
            x1 += 0.5;
        }
        let pad = (x1 - x0) * 0.03;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), 0.0..(y1 * 1.08).max(1e-6))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        let blue = RGBColor(70, 110, 180);
        chart
            .draw_series(pts.iter().map(|p| Circle::new(*p, 3, blue.filled())))
            .map_err(err)?
            .label(y_label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, blue.filled()));
        if !bpts.is_empty() {
            let red = RGBColor(200, 40, 40);
            chart
                .draw_series(bpts.iter().map(|p| Cross::new(*p, 3, red.stroke_width(1))))
                .map_err(err)?
                .label("the run's bound")
                .legend(move |(x, y)| Cross::new((x + 10, y), 4, red.stroke_width(1)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    save(&buf, size)
}

/// Size (px) of the workspace figure.
pub const WORKSPACE_SIZE: (u32, u32) = (900, 750);

/// The workspace of the end effector in the arm's plane, as PNG bytes: the sampled K positions
/// (reach, height in m) shaded by inverse-kinematics branch (`plus[i]`), the boundary of Ω_s's
/// image, and the singular elbow-straight curve.
pub fn workspace_png(
    title: &str,
    points: &[(f64, f64)],
    plus: &[bool],
    boundary: &[(f64, f64)],
    singular: &[(f64, f64)],
) -> Result<Vec<u8>, RecordError> {
    register_font();
    let size = WORKSPACE_SIZE;
    let mut buf = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for (x, y) in points.iter().chain(boundary) {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        if !(x0 < x1 && y0 < y1) {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        // Equal scales on both axes (the plot area is about 0.8 as high as wide), so that the arm
        // plane is not distorted.
        let (w, h) = (x1 - x0, y1 - y0);
        let span_y = h.max(0.8 * w) * 1.08;
        let span_x = span_y / 0.8;
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(
                (cx - span_x / 2.0)..(cx + span_x / 2.0),
                (cy - span_y / 2.0)..(cy + span_y / 2.0),
            )
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("reach from the waist axis [m]")
            .y_desc("height above the base [m]")
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        let (blue, orange) = (RGBColor(70, 110, 180), RGBColor(230, 140, 40));
        for (colour, want, label) in [(blue, true, "branch plus"), (orange, false, "branch minus")]
        {
            chart
                .draw_series(
                    points
                        .iter()
                        .zip(plus)
                        .filter(|(_, p)| **p == want)
                        .map(|(q, _)| Circle::new(*q, 2, colour.mix(0.6).filled())),
                )
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                boundary.to_vec(),
                BLACK.stroke_width(2),
            )))
            .map_err(err)?
            .label("boundary of Ω_s")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        let red = RGBColor(200, 40, 40);
        chart
            .draw_series(std::iter::once(PathElement::new(
                singular.to_vec(),
                red.stroke_width(2),
            )))
            .map_err(err)?
            .label("singular: forearm in line with the arm")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    save(&buf, size)
}
