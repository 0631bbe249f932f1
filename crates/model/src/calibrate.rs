//! `lsms calibrate`: turn the spreader struts D, I and H about their roots (C for D, G for H and I) so
//! that the transitions of the controller's model — point pulleys (Eq. 4–12) or sheaves of the
//! URDF's radii ([`lsms_control::sheave`]) — hit measured angles, and rewrite the URDF.

use crate::belief::CableGeometry;
use crate::urdf::{point_link, CraneModel, ModelError};
use lsms_control::sheave::PulleyRadii;
use lsms_control::transitions::{Spreader, Transitions};
use lsms_control::Pulley;
use lsms_control::{CranePoints, Vec3};
use nalgebra::Rotation3;

/// Measured transition angles to calibrate to (rad).
pub type Targets = Transitions;

/// The strut rotations found (rad, about the carrier's z axis, positive from x toward y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Calibration {
    /// Rotation of strut D about C.
    pub phi_d: f64,
    /// Rotation of strut I about G.
    pub phi_i: f64,
    /// Rotation of strut H about G.
    pub phi_h: f64,
    /// The calibrated points.
    pub points: CranePoints,
}

fn rotate(p: &Vec3, phi: f64) -> Vec3 {
    Rotation3::from_axis_angle(&Vec3::z_axis(), phi) * p
}

/// The transition of `spreader` for `points`: point pulleys (Eq. 4–12) when `radii` is `None`,
/// else the sheave model's.
fn transition_of(points: &CranePoints, s: Spreader, radii: Option<&PulleyRadii>) -> Option<f64> {
    use lsms_control::transitions::*;
    let p = points;
    if let Some(r) = radii {
        let t = lsms_control::sheave::sheave_transitions(p, r).ok()?;
        return Some(match s {
            Spreader::D => t.theta1_star,
            Spreader::I => t.theta2_star,
            Spreader::H => t.theta2_star2,
        });
    }
    match s {
        Spreader::D => solve_transition(colinearity_d(p), s, |t| betweenness_d(p, t)).ok(),
        Spreader::I => solve_transition(colinearity_i(p), s, |t| betweenness_i(p, t)).ok(),
        Spreader::H => solve_transition(colinearity_h(p), s, |t| betweenness_h(p, t)).ok(),
    }
}

/// Find φ with transition(rotated strut by φ) = target, by bisection on a bracket found by scanning.
fn solve_strut(
    base: &CranePoints,
    s: Spreader,
    target: f64,
    radii: Option<&PulleyRadii>,
    set: impl Fn(&mut CranePoints, f64),
) -> Result<f64, ModelError> {
    let transition = |phi: f64| {
        let mut p = *base;
        set(&mut p, phi);
        transition_of(&p, s, radii)
    };
    let residual =
        |phi: f64| transition(phi).map(|t| lsms_control::transitions::wrap_pi(t - target));
    // Scan outward from φ = 0 for a sign change of the residual.
    let step = 0.25f64.to_radians();
    let mut bracket = None;
    'scan: for k in 0..720 {
        for dir in [1.0, -1.0] {
            let (a, b) = (dir * k as f64 * step, dir * (k + 1) as f64 * step);
            if let (Some(ra), Some(rb)) = (residual(a), residual(b)) {
                if ra == 0.0 {
                    return Ok(a);
                }
                if ra.signum() != rb.signum() && (ra - rb).abs() < 0.5 {
                    bracket = Some((a, b, ra));
                    break 'scan;
                }
            }
        }
    }
    let (mut a, mut b, mut ra) = bracket.ok_or_else(|| {
        // The transition closest to the target that some strut rotation gives, for the message.
        let closest = (-720..720)
            .filter_map(|k| {
                let phi = k as f64 * step;
                transition(phi).map(|t| (t, phi))
            })
            .min_by(|x, y| {
                let d = |t: f64| lsms_control::transitions::wrap_pi(t - target).abs();
                d(x.0).total_cmp(&d(y.0))
            });
        let model = if radii.is_some() { "sheave" } else { "point" };
        let head = format!(
            "no strut rotation gives the transition {:.4} deg with the {model} model",
            target.to_degrees()
        );
        ModelError::Invalid {
            element: format!("{s}"),
            message: match closest {
                Some((t, phi)) => format!(
                    "{head}; the closest it reaches is {:.4} deg (strut turned {:+.2} deg)",
                    t.to_degrees(),
                    phi.to_degrees()
                ),
                None => head,
            },
        }
    })?;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        let rm = residual(m).unwrap_or(ra);
        if rm.signum() == ra.signum() {
            a = m;
            ra = rm;
        } else {
            b = m;
        }
        if (b - a).abs() < 1e-15 {
            break;
        }
    }
    Ok(0.5 * (a + b))
}

/// Rotate struts D, I, H of `model` so the transitions of `geometry`'s model equal `targets`.
pub fn calibrate(
    model: &CraneModel,
    targets: &Targets,
    geometry: CableGeometry,
) -> Result<Calibration, ModelError> {
    // The targets lie in Ω_s: θ1* within the shoulder's limits, θ2* and θ2** within the elbow's
    // (a transition outside the envelope is one the crane never reaches).
    let env = &model.envelope;
    for (name, value, joint) in [
        ("theta1*", targets.theta1_star, 1),
        ("theta2*", targets.theta2_star, 2),
        ("theta2**", targets.theta2_star2, 2),
    ] {
        let (lo, hi) = (env.theta_min[joint], env.theta_max[joint]);
        if !(value.is_finite() && lo < value && value < hi) {
            return Err(ModelError::Invalid {
                element: format!("calibration target {name}"),
                message: format!(
                    "{:.4} deg is outside Ω_s of the {} ({:.4} to {:.4} deg, the URDF's joint limits)",
                    value.to_degrees(),
                    ["waist", "shoulder", "elbow"][joint],
                    lo.to_degrees(),
                    hi.to_degrees()
                ),
            });
        }
    }
    let radii = match geometry {
        CableGeometry::Point => None,
        CableGeometry::Sheave => Some(model.pulley_radii()),
    };
    let radii = radii.as_ref();
    let mut p = model.geometry.points;
    let base_d = p.d;
    let phi_d = solve_strut(&p, Spreader::D, targets.theta1_star, radii, |q, phi| {
        q.d = rotate(&base_d, phi)
    })?;
    p.d = rotate(&base_d, phi_d);
    // θ2* depends on I (F, I, J colinear); θ2** on H and the calibrated I (F, H, I).
    let base_i = p.i;
    let phi_i = solve_strut(&p, Spreader::I, targets.theta2_star, radii, |q, phi| {
        q.i = rotate(&base_i, phi)
    })?;
    p.i = rotate(&base_i, phi_i);
    let base_h = p.h;
    let phi_h = solve_strut(&p, Spreader::H, targets.theta2_star2, radii, |q, phi| {
        q.h = rotate(&base_h, phi)
    })?;
    p.h = rotate(&base_h, phi_h);
    Ok(Calibration {
        phi_d,
        phi_i,
        phi_h,
        points: p,
    })
}

/// Rewrite the URDF text with strut `point` turned by `phi` about its carrier's origin: the fixed
/// joint's origin xyz is rotated and its yaw grows by φ (the strut's visual turns with it).
pub fn rotate_strut_in_text(text: &str, point: Pulley, phi: f64) -> Result<String, ModelError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| ModelError::Urdf(e.to_string()))?;
    let link = point_link(point.point());
    let joint = doc
        .root_element()
        .children()
        .find(|n| {
            n.has_tag_name("joint")
                && n.children()
                    .any(|c| c.has_tag_name("child") && c.attribute("link") == Some(link.as_str()))
        })
        .ok_or_else(|| ModelError::Missing(format!("the fixed joint of '{link}'")))?;
    let origin = joint
        .children()
        .find(|c| c.has_tag_name("origin"))
        .ok_or_else(|| ModelError::Missing(format!("<origin> of the joint of '{link}'")))?;
    let parse3 = |name: &str| -> Result<[f64; 3], ModelError> {
        let raw = origin.attribute(name).unwrap_or("0 0 0");
        let v: Vec<f64> = raw
            .split_whitespace()
            .filter_map(|s| s.parse().ok())
            .collect();
        if v.len() != 3 {
            return Err(ModelError::Invalid {
                element: format!("origin of the joint of '{link}'"),
                message: format!("attribute {name}='{raw}' is not three numbers"),
            });
        }
        Ok([v[0], v[1], v[2]])
    };
    let xyz = parse3("xyz")?;
    let rpy = parse3("rpy")?;
    let p = rotate(&Vec3::new(xyz[0], xyz[1], xyz[2]), phi);
    let new_xyz = format!("{:.9} {:.9} {:.9}", p.x, p.y, p.z);
    let new_rpy = format!("{} {} {}", rpy[0], rpy[1], rpy[2] + phi);
    // Splice the new attribute values into the text, last range first so the earlier stay valid.
    let mut edits: Vec<(std::ops::Range<usize>, String)> = Vec::new();
    let mut xyz_end = None;
    let mut has_rpy = false;
    for a in origin.attributes() {
        match a.name() {
            "xyz" => {
                xyz_end = Some(a.range().end);
                edits.push((a.range_value(), new_xyz.clone()));
            }
            "rpy" => {
                has_rpy = true;
                edits.push((a.range_value(), new_rpy.clone()));
            }
            _ => {}
        }
    }
    let xyz_end = xyz_end
        .ok_or_else(|| ModelError::Missing(format!("origin xyz of the joint of '{link}'")))?;
    if !has_rpy {
        edits.push((xyz_end..xyz_end, format!(" rpy=\"{new_rpy}\"")));
    }
    edits.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
    let mut out = text.to_string();
    for (r, v) in edits {
        out.replace_range(r, &v);
    }
    Ok(out)
}

/// Calibrate the URDF text to `targets` and return the new text with the calibration.
pub fn calibrate_urdf_text(
    text: &str,
    targets: &Targets,
    geometry: CableGeometry,
) -> Result<(String, Calibration), ModelError> {
    let model = CraneModel::from_urdf_str(text)?;
    let cal = calibrate(&model, targets, geometry)?;
    let mut out = rotate_strut_in_text(text, Pulley::D, cal.phi_d)?;
    out = rotate_strut_in_text(&out, Pulley::I, cal.phi_i)?;
    out = rotate_strut_in_text(&out, Pulley::H, cal.phi_h)?;
    Ok((out, cal))
}
