//! The static scene, logged once per recording: the model's description, the frames, the URDF's
//! visuals per link, and the styles of the 3D entities that [`tick`](super::tick) fills.

use crate::paths::{
    self, CABLES, HOOKED, LINKS, LOADS, MODEL, PADS, PAYLOAD, PLACED, PULLEYS, SLING, TARGET,
    TRAIL, VISUAL_BOXES, VISUAL_CYLINDERS, VISUAL_SPHERES, WORLD,
};
use crate::visuals::{f3, q4, shapes, Shape, ShapeKind};
use crate::RecordError;
use lsms_control::trajectory::JOINT_NAMES;
use lsms_control::Point;
use lsms_model::CraneModel;
use rerun::{
    Arrows3D, Boxes3D, Color, Cylinders3D, Ellipsoids3D, FillMode, LineStrips3D, Points3D,
    Quaternion, RecordingStream, TextDocument, TransformAxes3D, ViewCoordinates,
};

/// The model's description as markdown: source, frames, joints, points, cables.
fn model_markdown(model: &CraneModel) -> String {
    let mut s = format!(
        "# {}\n\nURDF robot `{}`{}.\n\n**Frames:** base = {{G}} (north-east-down), kingpost = {{0}}, arm = {{1}}, forearm = {{2}}.\n\n**Joints:** {}.\n\n**Points:** ",
        model.name,
        model.robot.name,
        model
            .source
            .as_ref()
            .map(|p| format!(" from `{}`", p.display()))
            .unwrap_or_default(),
        JOINT_NAMES.join(", ")
    );
    let pts: Vec<String> = Point::ALL
        .iter()
        .map(|p| format!("{p} ({})", p.frame().child_link()))
        .collect();
    s.push_str(&pts.join(", "));
    s.push_str("\n\n**Cables:**\n");
    for c in &model.cables {
        let pulleys: Vec<String> = c.pulleys.iter().map(|p| p.point.to_string()).collect();
        s.push_str(&format!(
            "- {}: spool {} → pulleys {} → attached at {}\n",
            c.name,
            c.spool,
            pulleys.join(", "),
            c.attach
        ));
    }
    s
}

/// Log the model's description.
pub(super) fn log_model(rec: &RecordingStream, model: &CraneModel) -> Result<(), RecordError> {
    rec.log_static(MODEL, &TextDocument::from_markdown(model_markdown(model)))?;
    Ok(())
}

/// Log {G}'s orientation (north-east-down) and the axes of {G} and of the moving links.
pub(super) fn log_frames(rec: &RecordingStream) -> Result<(), RecordError> {
    rec.log_static(WORLD, &ViewCoordinates::FRD())?;
    rec.log_static(WORLD, &TransformAxes3D::new(0.3))?;
    for link in &LINKS[1..] {
        rec.log_static(*link, &TransformAxes3D::new(0.15))?;
    }
    Ok(())
}

/// The colour of a shape.
fn colour(s: &Shape) -> Color {
    Color::from_unmultiplied_rgba(s.rgba[0], s.rgba[1], s.rgba[2], s.rgba[3])
}

/// The orientation of a shape in its link's frame.
fn quaternion(s: &Shape) -> Quaternion {
    Quaternion::from_xyzw(q4(&s.pose.rotation))
}

/// Log the URDF's visuals, as boxes, cylinders and spheres under each carrier link's path.
pub(super) fn log_visuals(rec: &RecordingStream, model: &CraneModel) -> Result<(), RecordError> {
    let all = shapes(model);
    for (ci, link) in LINKS.iter().enumerate() {
        let mine: Vec<&Shape> = all
            .iter()
            .filter(|(c, _)| *c == ci)
            .map(|(_, s)| s)
            .collect();
        log_boxes(rec, link, &mine)?;
        log_cylinders(rec, link, &mine)?;
        log_spheres(rec, link, &mine)?;
    }
    Ok(())
}

/// Log the boxes among `shapes` (if any) under `link`.
fn log_boxes(rec: &RecordingStream, link: &str, shapes: &[&Shape]) -> Result<(), RecordError> {
    let boxes: Vec<_> = shapes
        .iter()
        .filter_map(|s| match s.kind {
            ShapeKind::Box(size) => Some((*s, size)),
            _ => None,
        })
        .collect();
    if boxes.is_empty() {
        return Ok(());
    }
    rec.log_static(
        paths::visual(link, VISUAL_BOXES),
        &Boxes3D::from_centers_and_half_sizes(
            boxes.iter().map(|(s, _)| f3(&s.pose.translation.vector)),
            boxes
                .iter()
                .map(|(_, z)| [z[0] as f32 / 2.0, z[1] as f32 / 2.0, z[2] as f32 / 2.0]),
        )
        .with_quaternions(boxes.iter().map(|(s, _)| quaternion(s)))
        .with_colors(boxes.iter().map(|(s, _)| colour(s)))
        .with_fill_mode(FillMode::Solid),
    )?;
    Ok(())
}

/// Log the cylinders among `shapes` (if any) under `link`.
fn log_cylinders(rec: &RecordingStream, link: &str, shapes: &[&Shape]) -> Result<(), RecordError> {
    let cyl: Vec<_> = shapes
        .iter()
        .filter_map(|s| match s.kind {
            ShapeKind::Cylinder { radius, length } => Some((*s, radius, length)),
            _ => None,
        })
        .collect();
    if cyl.is_empty() {
        return Ok(());
    }
    rec.log_static(
        paths::visual(link, VISUAL_CYLINDERS),
        &Cylinders3D::from_lengths_and_radii(
            cyl.iter().map(|c| c.2 as f32),
            cyl.iter().map(|c| c.1 as f32),
        )
        .with_centers(cyl.iter().map(|c| f3(&c.0.pose.translation.vector)))
        .with_quaternions(cyl.iter().map(|c| quaternion(c.0)))
        .with_colors(cyl.iter().map(|c| colour(c.0)))
        .with_fill_mode(FillMode::Solid),
    )?;
    Ok(())
}

/// Log the spheres among `shapes` (if any) under `link`.
fn log_spheres(rec: &RecordingStream, link: &str, shapes: &[&Shape]) -> Result<(), RecordError> {
    let sph: Vec<_> = shapes
        .iter()
        .filter_map(|s| match s.kind {
            ShapeKind::Sphere(r) => Some((*s, r)),
            _ => None,
        })
        .collect();
    if sph.is_empty() {
        return Ok(());
    }
    rec.log_static(
        paths::visual(link, VISUAL_SPHERES),
        &Ellipsoids3D::from_centers_and_radii(
            sph.iter().map(|s| f3(&s.0.pose.translation.vector)),
            sph.iter().map(|s| s.1 as f32),
        )
        .with_colors(sph.iter().map(|s| colour(s.0)))
        .with_fill_mode(FillMode::Solid),
    )?;
    Ok(())
}

/// Log the static styles of the 3D entities logged per frame: cables, pulleys, points, payload,
/// target, trail.
pub(super) fn log_scene_styles(rec: &RecordingStream) -> Result<(), RecordError> {
    rec.log_static(
        CABLES,
        &LineStrips3D::update_fields().with_radii([0.006f32]),
    )?;
    rec.log_static(
        PULLEYS,
        &Points3D::update_fields()
            .with_radii([0.035f32])
            .with_colors([Color::from_rgb(40, 220, 90)])
            .with_show_labels(false),
    )?;
    rec.log_static(
        paths::POINTS,
        &Points3D::update_fields()
            .with_radii([0.012f32])
            .with_colors([Color::from_rgb(30, 200, 60)])
            .with_labels(Point::ALL.iter().map(|p| p.to_string())),
    )?;
    rec.log_static(
        PAYLOAD,
        &Ellipsoids3D::update_fields()
            .with_half_sizes([[0.06f32, 0.06, 0.06]])
            .with_colors([Color::from_rgb(230, 160, 40)])
            .with_fill_mode(FillMode::Solid),
    )?;
    rec.log_static(
        TARGET,
        &Points3D::update_fields()
            .with_radii([0.03f32])
            .with_colors([Color::from_rgb(220, 40, 220)])
            .with_labels(["K_d"]),
    )?;
    rec.log_static(
        TRAIL,
        &LineStrips3D::update_fields()
            .with_colors([Color::from_rgb(255, 140, 0)])
            .with_radii([0.004f32]),
    )?;
    // A mission's payloads: on the hook (orange, as the payload at K), set down (brown), the
    // sling, and the pads (grey slabs).
    rec.log_static(
        HOOKED,
        &Ellipsoids3D::update_fields()
            .with_half_sizes([[0.05f32, 0.05, 0.05]])
            .with_colors([Color::from_rgb(230, 160, 40)])
            .with_fill_mode(FillMode::Solid),
    )?;
    rec.log_static(
        PLACED,
        &Ellipsoids3D::update_fields()
            .with_half_sizes([[0.05f32, 0.05, 0.05]])
            .with_colors([Color::from_rgb(150, 95, 40)])
            .with_fill_mode(FillMode::Solid),
    )?;
    rec.log_static(
        SLING,
        &LineStrips3D::update_fields()
            .with_colors([Color::from_rgb(90, 90, 90)])
            .with_radii([0.003f32]),
    )?;
    rec.log_static(
        LOADS,
        &Arrows3D::update_fields()
            .with_colors([
                Color::from_rgb(240, 60, 60),
                Color::from_rgb(60, 120, 240),
                Color::from_rgb(240, 140, 60),
                Color::from_rgb(60, 190, 220),
                Color::from_rgb(220, 60, 160),
                Color::from_rgb(120, 80, 230),
            ])
            .with_labels([
                "force at the base",
                "moment at the base",
                "force at the shoulder",
                "moment at the shoulder",
                "force at the elbow",
                "moment at the elbow",
            ])
            .with_radii([0.01f32]),
    )?;
    rec.log_static(
        PADS,
        &Boxes3D::update_fields()
            .with_colors([Color::from_rgb(150, 150, 160)])
            .with_fill_mode(FillMode::Solid),
    )?;
    Ok(())
}

/// Thickness (m) of a pad's slab as drawn: its top is the pad's surface.
const PAD_SLAB_M: f64 = 0.03;

/// Log the pads of a mission's terrain (static): each a slab whose top is its surface.
pub(super) fn log_pads(
    rec: &RecordingStream,
    terrain: &lsms_twin::twin::hook::Terrain,
) -> Result<(), RecordError> {
    let pads: Vec<_> = terrain.pads().collect();
    if pads.is_empty() {
        return Ok(());
    }
    rec.log_static(
        PADS,
        &Boxes3D::from_centers_and_half_sizes(
            pads.iter().map(|p| {
                [
                    p.centre[0] as f32,
                    p.centre[1] as f32,
                    (p.surface_z + PAD_SLAB_M / 2.0) as f32,
                ]
            }),
            pads.iter().map(|p| {
                let h = p.half_side as f32;
                [h, h, (PAD_SLAB_M / 2.0) as f32]
            }),
        )
        .with_colors([Color::from_rgb(150, 150, 160)])
        .with_fill_mode(FillMode::Solid),
    )?;
    Ok(())
}
