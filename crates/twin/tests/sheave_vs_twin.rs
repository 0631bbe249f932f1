//! The sheave model (crates/control) against the twin's wrap cables over the pulley shapes: over
//! random pulley radii (0–40 mm) and random poses of Ω_s, the same lengths (1 µm) and the same
//! spreader contacts. Contact in the twin is decided by its path solver and the pulley geometry
//! alone; the sheave model decides it in closed form: two independent computations.

use lsms_control::sheave::PulleyRadii;
use lsms_model::{default_urdf_path, CraneModel};
use lsms_twin::rng::Rng;
use lsms_twin::twin_cable_lengths_at;

#[test]
fn twin_and_sheave_model_agree_on_lengths_and_contacts_for_random_radii_and_poses() {
    let crane = CraneModel::from_file(default_urdf_path()).unwrap();
    let env = crane.envelope;
    let seed = 0x5EED_0014u64;
    let mut rng = Rng::new(seed);
    let (mut worst, mut poses) = (0.0f64, 0usize);
    for _ in 0..12 {
        let r = 0.04 * rng.uniform();
        let sheave = crane.sheave(Some(PulleyRadii::uniform(r))).unwrap();
        for _ in 0..25 {
            let u = [rng.uniform(), rng.uniform()];
            let t1 = env.theta_min[1] + u[0] * (env.theta_max[1] - env.theta_min[1]);
            let t2 = env.theta_min[2] + u[1] * (env.theta_max[2] - env.theta_min[2]);
            let twin = twin_cable_lengths_at(&crane, [0.0, t1, t2], Some(r)).unwrap();
            let c = sheave.cables(t1, t2);
            let at = format!(
                "seed {seed:#x}, r = {r} m, theta = ({:.4}, {:.4}) deg",
                t1.to_degrees(),
                t2.to_degrees()
            );
            let d = (twin.length[0] - c.a.length)
                .abs()
                .max((twin.length[1] - c.b.length).abs());
            assert!(d < 1e-6, "{at}: lengths differ by {d} m");
            assert_eq!(
                twin.contact,
                [
                    c.a.config.contact_d(),
                    c.b.config.contact_h(),
                    c.b.config.contact_i()
                ],
                "{at}"
            );
            worst = worst.max(d);
            poses += 1;
        }
    }
    println!("{poses} poses: largest length difference {worst:.3e} m");
}
