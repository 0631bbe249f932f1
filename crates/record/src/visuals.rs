//! The URDF's visual shapes, grouped by the link that carries them and posed in that link's frame.

use lsms_model::CraneModel;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// The links whose poses a [`lsms_sim::runner::Scene`] gives, plus the ground.
pub(crate) const CARRIERS: [&str; 4] = ["base", "kingpost", "arm", "forearm"];

/// One visual shape in its carrier link's frame.
#[derive(Clone, Debug)]
pub(crate) struct Shape {
    /// Pose of the shape's own frame in the carrier's frame.
    pub pose: Isometry3<f64>,
    /// The geometry.
    pub kind: ShapeKind,
    /// RGBA colour.
    pub rgba: [u8; 4],
}

/// URDF geometry kinds that the recorder draws.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ShapeKind {
    /// Box with full side lengths.
    Box([f64; 3]),
    /// Cylinder along its z axis.
    Cylinder { radius: f64, length: f64 },
    /// Sphere.
    Sphere(f64),
}

fn origin(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

fn colour(robot: &urdf_rs::Robot, m: &Option<urdf_rs::Material>) -> [u8; 4] {
    let rgba = m.as_ref().and_then(|m| {
        m.color.as_ref().map(|c| c.rgba.0).or_else(|| {
            robot
                .materials
                .iter()
                .find(|x| x.name == m.name)
                .and_then(|x| x.color.as_ref().map(|c| c.rgba.0))
        })
    });
    let c = rgba.unwrap_or([0.7, 0.7, 0.7, 1.0]);
    c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// Every visual of the URDF, as (carrier link index into [`CARRIERS`], shape). Visuals of links hung
/// from a carrier by fixed joints (the `point_X` links) are moved into the carrier's frame.
pub(crate) fn shapes(model: &CraneModel) -> Vec<(usize, Shape)> {
    let robot = &model.robot;
    let mut out = Vec::new();
    for link in &robot.links {
        if link.visual.is_empty() {
            continue;
        }
        let mut pose = Isometry3::identity();
        let mut name = link.name.as_str();
        let mut carrier = CARRIERS.iter().position(|c| *c == name);
        let mut hops = 0;
        while carrier.is_none() && hops < 16 {
            let Some(j) = robot.joints.iter().find(|j| j.child.link == name) else {
                break;
            };
            if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                break;
            }
            pose = origin(&j.origin) * pose;
            name = j.parent.link.as_str();
            carrier = CARRIERS.iter().position(|c| *c == name);
            hops += 1;
        }
        let Some(ci) = carrier else { continue };
        for v in &link.visual {
            let kind = match &v.geometry {
                urdf_rs::Geometry::Box { size } => ShapeKind::Box(size.0),
                urdf_rs::Geometry::Cylinder { radius, length } => ShapeKind::Cylinder {
                    radius: *radius,
                    length: *length,
                },
                urdf_rs::Geometry::Sphere { radius } => ShapeKind::Sphere(*radius),
                _ => continue,
            };
            out.push((
                ci,
                Shape {
                    pose: pose * origin(&v.origin),
                    kind,
                    rgba: colour(robot, &v.material),
                },
            ));
        }
    }
    out
}

/// An f32 point.
pub(crate) fn f3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// A quaternion as x, y, z, w in f32.
pub(crate) fn q4(q: &UnitQuaternion<f64>) -> [f32; 4] {
    let c = q.coords;
    [c.x as f32, c.y as f32, c.z as f32, c.w as f32]
}
