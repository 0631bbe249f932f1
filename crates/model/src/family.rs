//! Members of the LSMS family from one URDF: the paper's cranes "scale up dimensions and actuators
//! linearly" (Section I). [`scale_urdf_text`] multiplies every length of a crane by s — link frames,
//! the crane points A…K, centres of mass, visual and collision shapes (so the pulley radii) and the
//! spool radii, the actuator dimension that turns motor speed into cable speed — every inertia
//! tensor by s², and the cables' EA and damping by s, so that each cable, s times as long, keeps its
//! spring rate EA/ℓ0 and damper c/ℓ0. The link masses, the payload, the cables' mass per length, the
//! gear ratios, the motors and the joint limits stay as they are.
//!
//! Angles do not change with the lengths: the transition angles of Table IV, Ω_s and the joint
//! limits are those of the original crane. Cable lengths and their gradients ∂ℓ/∂θ grow by s; so does
//! i r, so the motor speeds a trajectory needs, ω = −(∂ℓ/∂θ · θ̇_d)/(i r) (Eq. 13, 24, 27), stay those
//! of the original crane (`lsms_sim::feasibility`). In joint space the mass matrix and the cables'
//! stiffness and damping, k (∂ℓ/∂θ)², all grow by s², so the cable mode of the joints keeps its
//! frequency and damping ratio. Scaling the lengths alone, with the same spools, asks s times the
//! motor speed of every cable; scaling the spools but not the cables leaves the cable mode 1/√s as
//! fast and 1/√s as damped (docs/model.md).

use crate::urdf::ModelError;
use std::ops::Range;

/// The largest scale factor accepted: far beyond the family's range (the LSMS-1000 is about 3× the
/// L35 in reach), and a bound on the numbers written.
pub const MAX_SCALE: f64 = 100.0;

/// Rewrite URDF `text` as the family member `s` times its size (see the module docs): only the
/// values of length attributes and of the cables' EA and damping (×s) and of inertia attributes (×s²)
/// change; every other byte of the text is kept. `s` must be finite and in [1/[`MAX_SCALE`], [`MAX_SCALE`]].
pub fn scale_urdf_text(text: &str, s: f64) -> Result<String, ModelError> {
    if !(s.is_finite() && (1.0 / MAX_SCALE..=MAX_SCALE).contains(&s)) {
        return Err(ModelError::Invalid {
            element: "scale factor".into(),
            message: format!("{s} is outside [{}, {MAX_SCALE}]", 1.0 / MAX_SCALE),
        });
    }
    let doc = roxmltree::Document::parse(text).map_err(|e| ModelError::Urdf(e.to_string()))?;
    let mut edits: Vec<(Range<usize>, String)> = Vec::new();
    for node in doc.descendants().filter(|n| n.is_element()) {
        let (names, power): (&[&str], i32) = match node.tag_name().name() {
            "origin" => (&["xyz"], 1),
            "cylinder" => (&["radius", "length"], 1),
            "sphere" => (&["radius"], 1),
            "box" => (&["size"], 1),
            "inertia" => (&["ixx", "ixy", "ixz", "iyy", "iyz", "izz"], 2),
            "cable"
                if node
                    .parent_element()
                    .is_some_and(|p| p.has_tag_name("lsms")) =>
            {
                (&["spool_radius", "ea", "damping"], 1)
            }
            "end_effector"
                if node
                    .parent_element()
                    .is_some_and(|p| p.has_tag_name("lsms")) =>
            {
                (&["below_k"], 1)
            }
            _ => continue,
        };
        let factor = s.powi(power);
        for a in node.attributes().filter(|a| names.contains(&a.name())) {
            let scaled = scale_numbers(a.value(), factor).ok_or_else(|| ModelError::Invalid {
                element: format!("<{}>", node.tag_name().name()),
                message: format!(
                    "attribute {}='{}' is not a list of numbers",
                    a.name(),
                    a.value()
                ),
            })?;
            edits.push((a.range_value(), scaled));
        }
    }
    // Splice, last range first so that the earlier ones stay valid.
    edits.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
    let mut out = text.to_string();
    for (r, v) in edits {
        out.replace_range(r, &v);
    }
    Ok(out)
}

/// Every whitespace-separated number of `value` times `factor`, or `None` if a token is not a finite
/// number.
fn scale_numbers(value: &str, factor: f64) -> Option<String> {
    let mut out = Vec::new();
    for token in value.split_whitespace() {
        let x: f64 = token.parse().ok().filter(|x: &f64| x.is_finite())?;
        out.push(format!("{}", x * factor));
    }
    Some(out.join(" "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::urdf::CraneModel;
    use lsms_control::transitions::Transitions;
    use lsms_control::Point;

    fn l35() -> String {
        std::fs::read_to_string(crate::default_urdf_path()).unwrap()
    }

    /// The scaled crane keeps the transition angles (Table IV) and Ω_s; its points, spool radii,
    /// cable EA and damping grow by s and its inertias by s²; masses, gear ratios and motors stay.
    #[test]
    fn a_scaled_crane_keeps_its_angles_and_grows_its_lengths() {
        let base = CraneModel::from_urdf_str(&l35()).unwrap();
        for s in [0.5, 3.0, 28.0] {
            let big = CraneModel::from_urdf_str(&scale_urdf_text(&l35(), s).unwrap()).unwrap();
            let t0 = Transitions::from_points(&base.geometry.points).unwrap();
            let t1 = Transitions::from_points(&big.geometry.points).unwrap();
            for (a, b) in [
                (t0.theta1_star, t1.theta1_star),
                (t0.theta2_star, t1.theta2_star),
                (t0.theta2_star2, t1.theta2_star2),
            ] {
                assert!((a - b).abs() < 1e-9, "s = {s}: {a} vs {b}");
            }
            for p in Point::ALL {
                let (a, b) = (base.point(p), big.point(p));
                assert!((a * s - b).norm() < 1e-9 * s, "s = {s}, {p:?}: {a} vs {b}");
            }
            assert_eq!(base.envelope, big.envelope);
            for c in 0..2 {
                let (a, b) = (&base.cables[c], &big.cables[c]);
                assert!((a.spool_radius * s - b.spool_radius).abs() < 1e-12 * s);
                assert!((a.ea * s - b.ea).abs() < 1e-12 * a.ea * s);
                assert!((a.damping * s - b.damping).abs() < 1e-12 * a.damping * s);
                assert_eq!(a.gear_ratio, b.gear_ratio);
                assert_eq!(a.mass_per_length, b.mass_per_length);
                assert_eq!(a.motor_max_speed, b.motor_max_speed);
            }
            for (a, b) in base.links.iter().zip(big.links.iter()) {
                assert_eq!(a.mass, b.mass);
                for k in 0..6 {
                    let want = a.inertia[k] * s * s;
                    assert!((want - b.inertia[k]).abs() <= 1e-12 * want.abs().max(1e-9));
                }
                assert!((a.com * s - b.com).norm() < 1e-12 * s);
            }
        }
    }

    /// Bad factors and attributes are refused with the value named.
    #[test]
    fn bad_factors_and_attributes_are_refused() {
        for s in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-3, 1e3] {
            let e = scale_urdf_text(&l35(), s).unwrap_err().to_string();
            assert!(e.contains("scale factor"), "{e}");
        }
        let bad = l35().replacen("spool_radius=\"0.025\"", "spool_radius=\"0.025 x\"", 1);
        let e = scale_urdf_text(&bad, 2.0).unwrap_err().to_string();
        assert!(e.contains("spool_radius") && e.contains("0.025 x"), "{e}");
    }
}
