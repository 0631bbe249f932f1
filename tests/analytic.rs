//! Checks of crates/control that need the twin's URDF loader (lsms_twin), on the built-in LSMS-L35
//! (assets/lsms.urdf). The Section II and III checks that need only lsms_control live beside it, in
//! crates/control/tests/, on a fixture that the first test here ties to the URDF.
use lsms_model::CraneModel;

#[path = "../crates/control/tests/common/mod.rs"]
mod fixture;

/// The fixture of crates/control/tests is the URDF's crane: points to 1e-12 m, actuation, Ω_s and
/// the arm and forearm masses and centres of mass exactly.
#[test]
fn urdf_geometry_equals_the_control_fixture() {
    use lsms_control::Point;
    let c = CraneModel::from_file(lsms_model::default_urdf_path()).expect("built-in model loads");
    let (urdf, fix) = (c.geometry.points, fixture::points());
    for p in Point::ALL {
        assert!(
            (urdf[p] - fix[p]).norm() <= 1e-12,
            "point {p}: URDF {} vs fixture {}",
            urdf[p],
            fix[p]
        );
    }
    assert_eq!(c.geometry.actuation, fixture::actuation());
    assert_eq!(c.envelope, fixture::envelope());
    for (link, fix) in [
        (&c.links[1], fixture::arm()),
        (&c.links[2], fixture::forearm()),
    ] {
        assert_eq!((link.mass, link.com), (fix.mass, fix.com));
    }
}

#[test]
fn calibrate_recovers_the_reference_spreaders() {
    use lsms_control::Pulley;
    use lsms_model::calibrate::{calibrate_urdf_text, rotate_strut_in_text};
    let path = lsms_model::default_urdf_path();
    let text = std::fs::read_to_string(&path).unwrap();
    let reference = CraneModel::from_urdf_str(&text).unwrap().geometry.points;
    let mut moved = rotate_strut_in_text(&text, Pulley::D, 4f64.to_radians()).unwrap();
    moved = rotate_strut_in_text(&moved, Pulley::I, -3f64.to_radians()).unwrap();
    moved = rotate_strut_in_text(&moved, Pulley::H, 2.5f64.to_radians()).unwrap();
    let before = CraneModel::from_urdf_str(&moved).unwrap();
    assert!((before.geometry.points.d - reference.d).norm() > 0.01);
    let targets = lsms_control::Transitions {
        theta1_star: (-26.07f64).to_radians(),
        theta2_star: 38.93f64.to_radians(),
        theta2_star2: (-31.26f64).to_radians(),
    };
    let (out, _) =
        calibrate_urdf_text(&moved, &targets, lsms_model::belief::CableGeometry::Point).unwrap();
    let back = CraneModel::from_urdf_str(&out).unwrap().geometry.points;
    for (a, b) in [
        (back.d, reference.d),
        (back.h, reference.h),
        (back.i, reference.i),
    ] {
        assert!((a - b).norm() < 1e-6, "{a} vs {b}");
    }
}

/// Calibration from measurements, round trip: turn the struts of the real crane, let contact emerge
/// in the twin (`validate`), and calibrate the nominal URDF's sheave model to the emerged
/// transitions: the struts come back to the real ones.
#[test]
fn calibrating_the_sheave_model_to_the_twins_transitions_recovers_the_struts() {
    use lsms_control::Pulley;
    use lsms_model::belief::CableGeometry;
    use lsms_model::calibrate::{calibrate_urdf_text, rotate_strut_in_text};
    use lsms_sim::validate::{run_validation, ValidateOptions};
    let text = std::fs::read_to_string(lsms_model::default_urdf_path()).unwrap();
    let turns = [(Pulley::D, 1.5f64), (Pulley::I, -1.0), (Pulley::H, 0.8)];
    let mut real = text.clone();
    for (p, deg) in turns {
        real = rotate_strut_in_text(&real, p, deg.to_radians()).unwrap();
    }
    let real_crane = CraneModel::from_urdf_str(&real).unwrap();
    let opts = ValidateOptions {
        rate_deg_s: 8.0,
        ..ValidateOptions::default()
    };
    let r = run_validation(&real_crane, &opts, &mut |_| {}).unwrap();
    let mean = |k: usize| {
        let s = &r.spreaders[k];
        (s.emerged_down_deg.unwrap() + s.emerged_up_deg.unwrap()) / 2.0
    };
    // Spreaders in the report's order D, I, H.
    let measured = lsms_control::Transitions {
        theta1_star: mean(0).to_radians(),
        theta2_star: mean(1).to_radians(),
        theta2_star2: mean(2).to_radians(),
    };
    let (_, cal) = calibrate_urdf_text(&text, &measured, CableGeometry::Sheave).unwrap();
    for (got, (p, want)) in [cal.phi_d, cal.phi_i, cal.phi_h].iter().zip(turns) {
        assert!(
            (got - want.to_radians()).abs() < 1e-6,
            "strut {p}: calibrated {got} rad, turned {} rad",
            want.to_radians()
        );
    }
    // The point model cannot: its transitions differ from the emerged ones by degrees, so the
    // struts it finds (if any) are far from the real ones.
    match calibrate_urdf_text(&text, &measured, CableGeometry::Point) {
        Ok((_, point)) => assert!((point.phi_d - turns[0].1.to_radians()).abs() > 1e-2),
        Err(e) => assert!(e.to_string().contains("closest it reaches"), "{e}"),
    }
}
