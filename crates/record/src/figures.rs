//! PNG figures shaped like the paper's Figs. 5–8: (a) desired and actual joint angles, (b) errors,
//! (c) motor commands, and the spreader-configuration bars of cables A and B. Text is drawn with the
//! DejaVu Sans font shipped in the crate, so no system fonts are needed.

use crate::RecordError;
use lsms_control::trajectory::JOINT_NAMES;
use lsms_control::CableBConfig;
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::Tick;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// Width and height (px) of the figures `lsms suite --plots` writes.
pub const FIGURE_SIZE: (u32, u32) = (1400, 1500);

/// Most points drawn per curve (longer runs are decimated).
const MAX_POINTS: usize = 3000;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static FONT_ONCE: Once = Once::new();

/// Register the shipped font for plotters' `sans-serif` (once).
pub(crate) fn register_font() {
    FONT_ONCE.call_once(|| {
        for style in [
            FontStyle::Normal,
            FontStyle::Bold,
            FontStyle::Italic,
            FontStyle::Oblique,
        ] {
            let _ = plotters::style::register_font("sans-serif", style, FONT);
        }
    });
}

/// Which joints a suite test's figure shows, as the paper does (Fig. 5 only the waist; Figs. 6–7
/// shoulder and elbow; Fig. 8 all three).
pub fn figure_joints(test: SuiteTest) -> [bool; 3] {
    match test {
        SuiteTest::Waist => [true, false, false],
        SuiteTest::Shoulder | SuiteTest::Elbow => [false, true, true],
        SuiteTest::All => [true, true, true],
    }
}

/// The paper's figure number of a suite test (5–8).
pub fn figure_number(test: SuiteTest) -> u32 {
    match test {
        SuiteTest::Waist => 5,
        SuiteTest::Shoulder => 6,
        SuiteTest::Elbow => 7,
        SuiteTest::All => 8,
    }
}

const COLOURS: [RGBColor; 3] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x2c, 0xa0, 0x2c),
];
const CONFIG_COLOURS: [RGBColor; 3] = [
    RGBColor(0x4c, 0x9b, 0xe8),
    RGBColor(0xf2, 0xa9, 0x3b),
    RGBColor(0x6c, 0xc2, 0x6c),
];

fn err<E: std::fmt::Display>(e: E) -> RecordError {
    RecordError(format!("figure: {e}"))
}

fn decimate(ticks: &[Tick]) -> Vec<&Tick> {
    let stride = ticks.len().div_ceil(MAX_POINTS).max(1);
    let mut v: Vec<&Tick> = ticks.iter().step_by(stride).collect();
    if let (Some(last), Some(l)) = (ticks.last(), v.last()) {
        if !std::ptr::eq(last, *l) {
            v.push(last);
        }
    }
    v
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.08).max(1e-3);
    (lo - pad, hi + pad)
}

type Series<'a> = (String, RGBColor, bool, Vec<(f64, f64)>);

/// One panel of time series; `right` series (if any) go on a secondary axis described by
/// `right_desc`, as Fig. 8c does for the waist command.
fn panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    caption: &str,
    y_desc: &str,
    t: (f64, f64),
    series: &[Series<'_>],
    right: &[Series<'_>],
    right_desc: &str,
) -> Result<(), RecordError> {
    let (y0, y1) = range(series.iter().flat_map(|s| s.3.iter().map(|p| p.1)));
    let (r0, r1) = range(right.iter().flat_map(|s| s.3.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 24))
        .margin(12)
        .margin_right(30)
        .x_label_area_size(36)
        .y_label_area_size(80)
        .right_y_label_area_size(80)
        .build_cartesian_2d(t.0..t.1, y0..y1)
        .map_err(err)?
        .set_secondary_coord(t.0..t.1, r0..r1);
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_desc)
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    if !right.is_empty() {
        chart
            .configure_secondary_axes()
            .y_desc(right_desc)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .draw()
            .map_err(err)?;
    }
    for (name, colour, _, pts) in right {
        let c = *colour;
        let pts: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.1.is_finite()).collect();
        chart
            .draw_secondary_series(LineSeries::new(pts, colour.stroke_width(3)))
            .map_err(err)?
            .label(format!("{name} (right axis)"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3)));
    }
    for (name, colour, dashed, pts) in series {
        let style = colour.stroke_width(if *dashed { 2 } else { 3 });
        let c = *colour;
        let d = *dashed;
        let legend = move |(x, y): (i32, i32)| {
            let w = if d { 1 } else { 3 };
            PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(w))
        };
        let pts: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.1.is_finite()).collect();
        if *dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 10, 6, style))
                .map_err(err)?
                .label(name.as_str())
                .legend(legend);
        } else {
            chart
                .draw_series(LineSeries::new(pts, style))
                .map_err(err)?
                .label(name.as_str())
                .legend(legend);
        }
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(())
}

fn bars(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    t: (f64, f64),
    ticks: &[Tick],
) -> Result<(), RecordError> {
    let mut chart = ChartBuilder::on(area)
        .caption(
            "spreader configurations (believed by the controller)",
            ("sans-serif", 20),
        )
        .margin(12)
        .margin_right(30)
        .x_label_area_size(36)
        .y_label_area_size(80)
        .right_y_label_area_size(80)
        .build_cartesian_2d(t.0..t.1, 0.0..2.0)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("t [s]")
        .y_labels(2)
        .y_label_formatter(&|y| {
            if *y >= 1.0 {
                "cable A".into()
            } else {
                "cable B".into()
            }
        })
        .label_style(("sans-serif", 16))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    // Runs of equal configuration, as (lane, config index, from, to).
    let mut runs: Vec<(usize, usize, f64, f64)> = Vec::new();
    let idx = |k: &Tick| -> [usize; 2] {
        [
            if k.config_a.letter() == 'a' { 0 } else { 1 },
            match k.config_b {
                CableBConfig::A => 0,
                CableBConfig::B => 1,
                CableBConfig::C => 2,
            },
        ]
    };
    for lane in 0..2 {
        let mut start = 0usize;
        for k in 1..=ticks.len() {
            if k == ticks.len() || idx(&ticks[k])[lane] != idx(&ticks[start])[lane] {
                let to = if k == ticks.len() {
                    ticks[k - 1].t
                } else {
                    ticks[k].t
                };
                runs.push((lane, idx(&ticks[start])[lane], ticks[start].t, to));
                start = k;
            }
        }
    }
    chart
        .draw_series(runs.iter().map(|&(lane, c, a, b)| {
            let y = if lane == 0 { 1.1 } else { 0.1 };
            Rectangle::new([(a, y), (b, y + 0.8)], CONFIG_COLOURS[c].filled())
        }))
        .map_err(err)?;
    let font = ("sans-serif", 16).into_font().color(&BLACK);
    chart
        .draw_series(
            runs.iter()
                .filter(|r| (r.3 - r.2) > (t.1 - t.0) * 0.02)
                .map(|&(lane, c, a, b)| {
                    let y = if lane == 0 { 1.7 } else { 0.7 };
                    Text::new(
                        format!("({})", ['a', 'b', 'c'][c]),
                        ((a + b) / 2.0, y),
                        font.clone(),
                    )
                }),
        )
        .map_err(err)?;
    Ok(())
}

/// Draw a figure of `ticks` into `area`: title, panels (a)–(c) for the `joints` shown, and the bars.
fn draw(
    root: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    ticks: &[Tick],
    joints: [bool; 3],
) -> Result<(), RecordError> {
    register_font();
    root.fill(&WHITE).map_err(err)?;
    if ticks.is_empty() {
        return Err(RecordError("figure: no ticks to draw".into()));
    }
    let root = root.titled(title, ("sans-serif", 30)).map_err(err)?;
    let (_, h) = root.dim_in_pixel();
    let hb = (h as f64 * 0.14) as u32;
    let hp = (h - hb) / 3;
    let areas = root.split_by_breakpoints([] as [u32; 0], [hp, 2 * hp, 3 * hp]);
    let t = (ticks[0].t, ticks[ticks.len() - 1].t.max(ticks[0].t + 1e-6));
    let d = decimate(ticks);
    let shown: Vec<usize> = (0..3).filter(|&j| joints[j]).collect();
    let mut angles = Vec::new();
    let mut errors = Vec::new();
    let mut commands = Vec::new();
    // With a state estimator in the loop, panel (b) also traces its error θ̂ − θ (dashed).
    let filtered = ticks
        .iter()
        .any(|k| k.theta_hat_std.iter().any(|s| *s > 0.0));
    for &j in &shown {
        let name = JOINT_NAMES[j];
        angles.push((
            format!("θ{j} {name}"),
            COLOURS[j],
            false,
            d.iter().map(|k| (k.t, k.theta[j].to_degrees())).collect(),
        ));
        angles.push((
            format!("θd{j} desired"),
            COLOURS[j],
            true,
            d.iter().map(|k| (k.t, k.theta_d[j].to_degrees())).collect(),
        ));
        errors.push((
            format!("e{j} {name}"),
            COLOURS[j],
            false,
            d.iter().map(|k| (k.t, k.e[j].to_degrees())).collect(),
        ));
        if filtered {
            errors.push((
                format!("θ̂{j} − θ{j} estimate"),
                COLOURS[j],
                true,
                d.iter()
                    .map(|k| (k.t, (k.theta_hat[j] - k.theta[j]).to_degrees()))
                    .collect(),
            ));
        }
        commands.push((
            format!(
                "ω{}c {}",
                ["0", "A", "B"][j],
                ["waist motor", "motor A", "motor B"][j]
            ),
            COLOURS[j],
            false,
            d.iter().map(|k| (k.t, k.omega_c[j])).collect(),
        ));
    }
    // With the cable motors, the waist command goes on a right axis (as in Fig. 8c).
    let right: Vec<Series<'_>> = if commands.len() > 1 && joints[0] {
        vec![commands.remove(0)]
    } else {
        Vec::new()
    };
    panel(
        &areas[0],
        "(a) desired (dashed) and actual joint angles",
        "angle [deg]",
        t,
        &angles,
        &[],
        "",
    )?;
    panel(
        &areas[1],
        if filtered {
            "(b) tracking errors θ − θd, estimate errors θ̂ − θ (dashed)"
        } else {
            "(b) tracking errors θ − θd"
        },
        "error [deg]",
        t,
        &errors,
        &[],
        "",
    )?;
    panel(
        &areas[2],
        "(c) motor commands",
        "ωc [rad/s]",
        t,
        &commands,
        &right,
        "waist ω0c [rad/s]",
    )?;
    bars(&areas[3], t, ticks)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Render a figure of `ticks` into an RGB buffer of `size` (width × height × 3 bytes).
pub fn render_rgb(
    title: &str,
    ticks: &[Tick],
    joints: [bool; 3],
    size: (u32, u32),
) -> Result<Vec<u8>, RecordError> {
    let mut buf = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        draw(&root, title, ticks, joints)?;
    }
    Ok(buf)
}

/// PNG bytes of an RGB buffer of `size` (px).
pub(crate) fn encode_png(buf: &[u8], size: (u32, u32)) -> Result<Vec<u8>, image::ImageError> {
    use image::ImageEncoder;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png).write_image(
        buf,
        size.0,
        size.1,
        image::ColorType::Rgb8,
    )?;
    Ok(png)
}

/// A figure of `ticks` as PNG bytes of `size` (px).
pub fn png(
    title: &str,
    ticks: &[Tick],
    joints: [bool; 3],
    size: (u32, u32),
) -> Result<Vec<u8>, RecordError> {
    let buf = render_rgb(title, ticks, joints, size)?;
    encode_png(&buf, size).map_err(|e| RecordError(format!("figure: {e}")))
}

/// The figure of a suite test (Figs. 5–8): its file name `fig<N>_<test>.png` and its PNG bytes.
pub fn suite_figure(test: SuiteTest, ticks: &[Tick]) -> Result<(String, Vec<u8>), RecordError> {
    let n = figure_number(test);
    let name = format!("fig{n}_{}.png", test.key());
    let title = format!("Fig. {n}: {} (LSMS-L35 twin)", test.title());
    Ok((name, png(&title, ticks, figure_joints(test), FIGURE_SIZE)?))
}

/// Read a PNG back as (width, height, RGB bytes), for checks.
pub fn read_png(path: &Path) -> Result<(u32, u32, Vec<u8>), RecordError> {
    let img = image::open(path).map_err(|e| RecordError(format!("{}: {e}", path.display())))?;
    let rgb = img.to_rgb8();
    Ok((rgb.width(), rgb.height(), rgb.into_raw()))
}
