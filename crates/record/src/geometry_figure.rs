//! A PNG of the cable geometry at one pose, in the crane's plane: links, pulleys drawn at their
//! radius, and cables A and B as the twin's wrap model lays them — straight spans tangent to the
//! pulleys and the arcs they wrap (the sheave model of `lsms_control::sheave` in closed form gives
//! the same lengths to 1e-15 m). The whole crane on the left; the spreaders magnified on the right.

use crate::figures::{encode_png, register_font};
use crate::RecordError;
use lsms_control::geometry::forward_kinematics;
use lsms_control::{Point, Pulley, Vec3};
use lsms_model::CraneModel;
use lsms_twin::{Twin, TwinOptions};
use plotters::prelude::*;

/// Size (px) of the geometry figure.
pub const GEOMETRY_FIGURE_SIZE: (u32, u32) = (1500, 800);

/// Crane-plane coordinates of a point of {G} at θ0 = 0: x forward, up = −z (NED).
fn plane(p: &Vec3) -> (f64, f64) {
    (p.x, -p.z)
}

fn err<E: std::fmt::Display>(e: E) -> RecordError {
    RecordError(format!("geometry figure: {e}"))
}

/// The pieces of polyline `pts` inside the rectangle [x0, x1] × [y0, y1] (Liang–Barsky on each
/// segment), so that nothing outside a view is drawn on its border.
fn clip(pts: &[(f64, f64)], (x0, x1): (f64, f64), (y0, y1): (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - x0),
            (dx, x1 - a.0),
            (-dy, a.1 - y0),
            (dy, y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
            }
        }
        if !visible || t0 > t1 {
            open = false;
            continue;
        }
        let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
        if !(open && t0 == 0.0) {
            pieces.push(vec![at(t0)]);
        }
        pieces.last_mut().expect("a piece is open").push(at(t1));
        open = t1 == 1.0;
    }
    pieces
}

/// The polyline of one cable: its spans, and each wrapped arc sampled around its pulley centre.
fn cable_polyline(points: &[Vec3], centres: &[(Vec3, f64)]) -> Vec<(f64, f64)> {
    let mut out = vec![plane(&points[0])];
    // Path points are start, (entry, exit) per wrapped pulley, end; `centres` holds the wrapped
    // pulleys in order with their radii.
    for (k, (c, r)) in centres.iter().enumerate() {
        let (entry, exit) = (plane(&points[1 + 2 * k]), plane(&points[2 + 2 * k]));
        let c = plane(c);
        let a0 = (entry.1 - c.1).atan2(entry.0 - c.0);
        let mut da = (exit.1 - c.1).atan2(exit.0 - c.0) - a0;
        da = (da + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        for i in 0..=24 {
            let a = a0 + da * i as f64 / 24.0;
            out.push((c.0 + r * a.cos(), c.1 + r * a.sin()));
        }
    }
    out.push(plane(points.last().expect("a path has an end")));
    out
}

/// Draw the cables of the wrap model at θ (rad) with all pulley radii `radius` (m; `None` = the
/// URDF's), as PNG bytes.
pub fn geometry_figure_png(
    crane: &CraneModel,
    theta: [f64; 3],
    radius: Option<f64>,
) -> Result<Vec<u8>, RecordError> {
    register_font();
    let twin = Twin::new(
        crane,
        TwinOptions {
            initial_theta: theta,
            pulley_radius: radius,
            ..TwinOptions::default()
        },
    )
    .map_err(err)?;
    let s = twin.state();
    let q = forward_kinematics(&crane.geometry.points, &theta);
    let radii = radius.map_or(crane.pulley_radii(), lsms_control::PulleyRadii::uniform);
    let centre = |p: Pulley| q[p.point()];
    // Wrapped pulleys of each cable in routing order.
    let routing = [vec![Pulley::D], vec![Pulley::F, Pulley::H, Pulley::I]];
    let mut cables = Vec::new();
    for c in 0..2 {
        let wrapped: Vec<(Vec3, f64)> = routing[c]
            .iter()
            .zip(&s.paths[c].pulleys)
            .filter(|(_, pc)| pc.in_contact)
            .map(|(&p, _)| (centre(p), radii[p]))
            .collect();
        cables.push(cable_polyline(s.paths[c].points(), &wrapped));
    }
    let (w, h) = GEOMETRY_FIGURE_SIZE;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let title = format!(
            "Cable geometry at theta1 = {:.1} deg, theta2 = {:.1} deg: spans tangent to the pulleys and the arcs they wrap",
            theta[1].to_degrees(),
            theta[2].to_degrees()
        );
        let root = root.titled(&title, ("sans-serif", 22)).map_err(err)?;
        let (left, right) = root.split_horizontally(750);
        let (d_zoom, elbow_zoom) = right.split_vertically(385);
        let g = plane(&q.g);
        let d = plane(&q.d);
        let (h_, i_) = (plane(&q.h), plane(&q.i));
        let views = [
            (&left, "the crane", (1.4, 0.9), 2.1),
            (&d_zoom, "spreader D (cable A)", d, 0.075),
            (
                &elbow_zoom,
                "spreaders H, I at the elbow (cable B)",
                (0.5 * (h_.0 + i_.0), 0.5 * (h_.1 + i_.1)),
                0.3,
            ),
        ];
        for (area, name, centre_xy, half_w) in views {
            // Equal scales on both axes, so pulleys are circles: the plot area's aspect ratio.
            let (pw, ph) = area.dim_in_pixel();
            let aspect = (ph as f64 - 85.0) / (pw as f64 - 65.0);
            let half_h = half_w * aspect;
            let xr = (centre_xy.0 - half_w, centre_xy.0 + half_w);
            let yr = (centre_xy.1 - half_h, centre_xy.1 + half_h);
            let inside = |(x, y): (f64, f64)| x >= xr.0 && x <= xr.1 && y >= yr.0 && y <= yr.1;
            let mut chart = ChartBuilder::on(area)
                .caption(name, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(45)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("x [m]")
                .y_desc("up [m]")
                .light_line_style(WHITE)
                .draw()
                .map_err(err)?;
            // Links: kingpost base → C, arm C → G, forearm G → K, and the struts to the pulleys.
            let link = ShapeStyle::from(&RGBColor(90, 90, 90)).stroke_width(3);
            let base = plane(&Vec3::zeros());
            for seg in [
                [base, plane(&q.c)],
                [plane(&q.c), g],
                [g, plane(&q.k)],
                [plane(&q.c), d],
                [plane(&q.c), plane(&q.f)],
                [g, plane(&q.h)],
                [g, plane(&q.i)],
            ] {
                for piece in clip(&seg, xr, yr) {
                    chart
                        .draw_series(LineSeries::new(piece, link))
                        .map_err(err)?;
                }
            }
            // Pulleys at their radius, green while they carry their cable.
            for p in Pulley::ALL {
                let c = plane(&centre(p));
                let r = radii[p];
                let on = s.pulley(p).in_contact;
                let ring: Vec<(f64, f64)> = (0..=48)
                    .map(|i| {
                        let a = std::f64::consts::TAU * i as f64 / 48.0;
                        (c.0 + r * a.cos(), c.1 + r * a.sin())
                    })
                    .collect();
                let colour = if on {
                    RGBColor(40, 160, 60)
                } else {
                    RGBColor(150, 150, 150)
                };
                for piece in clip(&ring, xr, yr) {
                    chart
                        .draw_series(LineSeries::new(piece, colour.stroke_width(2)))
                        .map_err(err)?;
                }
            }
            for (c, pts) in cables.iter().enumerate() {
                let colour = if c == 0 {
                    RGBColor(214, 39, 40)
                } else {
                    RGBColor(31, 119, 180)
                };
                for piece in clip(pts, xr, yr) {
                    chart
                        .draw_series(LineSeries::new(piece, colour.stroke_width(2)))
                        .map_err(err)?;
                }
                // The legend entry (an empty series carrying the label).
                chart
                    .draw_series(LineSeries::new(
                        Vec::<(f64, f64)>::new(),
                        colour.stroke_width(2),
                    ))
                    .map_err(err)?
                    .label(format!(
                        "cable {} ({:.4} m)",
                        if c == 0 { 'A' } else { 'B' },
                        s.path_length[c]
                    ))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            chart
                .draw_series(
                    Point::ALL
                        .iter()
                        .map(|&p| (p, plane(&q[p])))
                        .filter(|&(_, xy)| inside(xy))
                        .map(|(p, xy)| Text::new(p.to_string(), xy, ("sans-serif", 16))),
                )
                .map_err(err)?;
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    encode_png(&buf, (w, h)).map_err(err)
}

#[cfg(test)]
mod tests {
    use super::clip;

    #[test]
    fn clipping_keeps_what_is_inside_and_cuts_at_the_border() {
        let r = ((0.0, 1.0), (0.0, 1.0));
        // Entirely inside: one piece, unchanged.
        assert_eq!(
            clip(&[(0.2, 0.2), (0.8, 0.5)], r.0, r.1),
            vec![vec![(0.2, 0.2), (0.8, 0.5)]]
        );
        // Crossing the right border: cut at x = 1.
        assert_eq!(
            clip(&[(0.5, 0.5), (1.5, 0.5)], r.0, r.1),
            vec![vec![(0.5, 0.5), (1.0, 0.5)]]
        );
        // Outside, then back in: two pieces.
        let p = clip(&[(0.5, 0.5), (2.0, 0.5), (2.0, 0.2), (0.5, 0.2)], r.0, r.1);
        assert_eq!(p.len(), 2, "{p:?}");
        // Entirely outside: nothing.
        assert!(clip(&[(2.0, 2.0), (3.0, 3.0)], r.0, r.1).is_empty());
    }
}
