//! Section II checks on the built-in LSMS-L35 (assets/lsms.urdf).
use lsms_twin::CraneModel;

fn model() -> CraneModel {
    CraneModel::from_file(lsms_twin::default_urdf_path()).expect("built-in model loads")
}

#[test]
fn table_iv_transitions() {
    let m = model().analytic();
    let deg = |x: f64| x.to_degrees();
    eprintln!(
        "{:.4} {:.4} {:.4}",
        deg(m.tr.theta1_star),
        deg(m.tr.theta2_star),
        deg(m.tr.theta2_star2)
    );
    assert!((deg(m.tr.theta1_star) - -26.07).abs() < 0.01);
    assert!((deg(m.tr.theta2_star) - 38.93).abs() < 0.01);
    assert!((deg(m.tr.theta2_star2) - -31.26).abs() < 0.01);
}
