//! One run's draw: every dispersed value of run k, a function of (seed, k) only, and the crane it
//! describes (the nominal URDF crane with its points moved, pulley radii and cable material changed).

use crate::dispersion::{Dispersions, Distribution};
use lsms_control::cables::{cable_a_in, cable_b_in};
use lsms_control::{AnalyticModel, Cable, Point, Pulley, SafeEnvelope, Vec3};
use lsms_model::CraneModel;
use lsms_twin::rng::Rng;

/// The crane points a study moves: A, B (in {0}, relative to C), D, E, F (in {1}), H, I, J (in {2}).
/// C and G are joint origins; K is where the payload hangs.
pub const MOVED_POINTS: [Point; 8] = [
    Point::A,
    Point::B,
    Point::D,
    Point::E,
    Point::F,
    Point::H,
    Point::I,
    Point::J,
];

/// Every value drawn for one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Draw {
    /// The run's id k.
    pub run: u64,
    /// Seed of the twin (sensor noise and the phases of the motor speed error δ(t)).
    pub twin_seed: u64,
    /// In-plane shift of each of [`MOVED_POINTS`] (m): (x, z) for A and B, (x, y) for the others.
    pub shift_m: [[f64; 2]; 8],
    /// Radius of each pulley D, F, H, I (m).
    pub pulley_radius_m: [f64; 4],
    /// EA of cables A and B (N).
    pub ea_n: [f64; 2],
    /// Damping of cables A and B (N s).
    pub damping_ns: [f64; 2],
    /// Payload at K (kg).
    pub payload_kg: f64,
    /// Motor lag τ (s).
    pub motor_lag_s: f64,
    /// Speed-error amplitude δ̄ of the waist motor and the spools A, B (rad/s).
    pub delta_bar: [f64; 3],
    /// Initial offset of each joint from θ_d(t0) (deg).
    pub initial_offset_deg: [f64; 3],
    /// Factor on the joint encoders' declared noise σ.
    pub encoder_noise_scale: f64,
    /// Latency added to the joint encoders' declared latency (s).
    pub encoder_latency_s: f64,
    /// Factor on the joint encoders' declared sample rate.
    pub encoder_rate_scale: f64,
    /// Factor on the motor encoders' declared quantum.
    pub motor_encoder_quantum_scale: f64,
    /// Noise σ added to the load cells' declared noise (N).
    pub load_cell_noise_n: f64,
}

/// The generator of run k of a study seeded `seed`: independent of every other run, of the number of
/// jobs and of the shard the run falls in.
pub fn run_rng(seed: u64, k: u64) -> Rng {
    Rng::stream(seed ^ 0x6c73_6d73_6d63_0001, k)
}

/// Draw run k: the values of `d` in a fixed order from [`run_rng`]; a value outside its parameter's
/// physical range (an unbounded normal's tail) is an error naming it.
pub fn draw(
    d: &Dispersions,
    crane: &CraneModel,
    speed_error_bound: [f64; 3],
    seed: u64,
    k: u64,
) -> Result<Draw, String> {
    let mut rng = run_rng(seed, k);
    let twin_seed = rng.next_u64();
    let mut shift_m = [[0.0; 2]; 8];
    for (k, p) in MOVED_POINTS.iter().enumerate() {
        let frac = take(&mut rng, &d.point_shift, "points.shift")?;
        let dir = std::f64::consts::TAU * rng.uniform();
        let dist = carrier_offset(crane, *p).norm();
        shift_m[k] = [frac * dist * dir.cos(), frac * dist * dir.sin()];
    }
    let radii = crane.pulley_radii();
    let mut pulley_radius_m = [0.0; 4];
    for p in Pulley::ALL {
        let r = radii[p]
            + take(
                &mut rng,
                &d.pulley_radius_offset_m,
                "pulleys.radius_offset_m",
            )?;
        if r <= 0.0 {
            return Err(format!(
                "pulleys.radius_offset_m: pulley {p} would have radius {r:.6} m"
            ));
        }
        pulley_radius_m[p.index()] = r;
    }
    let mut ea_n = [0.0; 2];
    let mut damping_ns = [0.0; 2];
    for c in Cable::ALL {
        let spec = &crane.cables[c.index()];
        ea_n[c.index()] = spec.ea * take(&mut rng, &d.cable_ea_scale, "cables.ea_scale")?;
        damping_ns[c.index()] =
            spec.damping * take(&mut rng, &d.cable_damping_scale, "cables.damping_scale")?;
    }
    let payload_kg = take(&mut rng, &d.payload_kg, "payload.kg")?;
    let motor_lag_s = take(&mut rng, &d.motor_lag_s, "motors.lag_s")?;
    let mut delta_bar = [0.0; 3];
    for (i, b) in delta_bar.iter_mut().enumerate() {
        *b = speed_error_bound[i]
            * take(
                &mut rng,
                &d.speed_error_fraction,
                "motors.speed_error_fraction",
            )?;
    }
    let mut initial_offset_deg = [0.0; 3];
    for o in initial_offset_deg.iter_mut() {
        *o = take(&mut rng, &d.initial_offset_deg, "initial.offset_deg")?;
    }
    // Last, so that the draws before them do not depend on whether the sensors are dispersed.
    let encoder_noise_scale = take(&mut rng, &d.encoder_noise_scale, "encoders.noise_scale")?;
    let encoder_latency_s = take(&mut rng, &d.encoder_latency_s, "encoders.latency_s")?;
    let encoder_rate_scale = take(&mut rng, &d.encoder_rate_scale, "encoders.rate_scale")?;
    let motor_encoder_quantum_scale = take(
        &mut rng,
        &d.motor_encoder_quantum_scale,
        "motor_encoders.quantum_scale",
    )?;
    let load_cell_noise_n = take(&mut rng, &d.load_cell_noise_n, "load_cells.noise_n")?;
    Ok(Draw {
        run: k,
        twin_seed,
        shift_m,
        pulley_radius_m,
        ea_n,
        damping_ns,
        payload_kg,
        motor_lag_s,
        delta_bar,
        initial_offset_deg,
        encoder_noise_scale,
        encoder_latency_s,
        encoder_rate_scale,
        motor_encoder_quantum_scale,
        load_cell_noise_n,
    })
}

/// One draw of `dist` for the parameter `key`, checked against its physical range.
fn take(rng: &mut Rng, dist: &Distribution, key: &str) -> Result<f64, String> {
    let v = dist
        .draw(rng)
        .ok_or_else(|| format!("{key}: the truncated normal rejected every draw"))?;
    Dispersions::in_range(key, v)
}

/// The point relative to its carrier's origin: A, B from C (their distance d_AC, d_BC), the others
/// from their frame's origin (C for {1}, G for {2}).
fn carrier_offset(crane: &CraneModel, p: Point) -> Vec3 {
    match p {
        Point::A | Point::B => crane.point(p) - crane.point(Point::C),
        _ => crane.point(p),
    }
}

/// The shift of a moved point as a vector in its carrier's frame.
fn shift_vector(p: Point, s: [f64; 2]) -> Vec3 {
    match p {
        Point::A | Point::B => Vec3::new(s[0], 0.0, s[1]),
        _ => Vec3::new(s[0], s[1], 0.0),
    }
}

/// The crane of a draw: `nominal` with its points moved (the URDF's fixed joints and the geometry),
/// its pulley cylinders resized, its cables' EA and damping set and its encoders' noise and latency
/// dispersed; checked to have its transitions (Eq. 4–12), else the reason.
pub fn dispersed_crane(nominal: &CraneModel, d: &Draw) -> Result<CraneModel, String> {
    let mut crane = nominal.clone();
    for (k, p) in MOVED_POINTS.iter().enumerate() {
        let delta = shift_vector(*p, d.shift_m[k]);
        let link = p.link_name();
        let carrier = p.frame().child_link();
        let joint = crane
            .robot
            .joints
            .iter_mut()
            .find(|j| j.child.link == link)
            .ok_or_else(|| format!("point {p}: no fixed joint carries '{link}'"))?;
        if joint.parent.link != carrier {
            return Err(format!(
                "point {p}: its joint hangs from '{}', not from its carrier '{carrier}'",
                joint.parent.link
            ));
        }
        for (x, dx) in joint.origin.xyz.0.iter_mut().zip(delta.iter()) {
            *x += dx;
        }
        crane.geometry.points[*p] += delta;
    }
    for p in Pulley::ALL {
        let r = d.pulley_radius_m[p.index()];
        let link = p.point().link_name();
        if let Some(l) = crane.robot.links.iter_mut().find(|l| l.name == link) {
            for c in l.collision.iter_mut() {
                if let urdf_rs::Geometry::Cylinder { radius, .. } = &mut c.geometry {
                    *radius = r;
                }
            }
        }
        for spec in crane.cables.iter_mut() {
            for ps in spec.pulleys.iter_mut().filter(|ps| ps.point == p) {
                ps.radius = r;
            }
        }
    }
    for c in Cable::ALL {
        crane.cables[c.index()].ea = d.ea_n[c.index()];
        crane.cables[c.index()].damping = d.damping_ns[c.index()];
    }
    // The encoders the hardware twin reads and the loop's timing follow (`<lsms><encoder>`).
    for e in crane.encoders.iter_mut() {
        e.noise *= d.encoder_noise_scale;
        e.latency_s += d.encoder_latency_s;
        e.rate_hz *= d.encoder_rate_scale;
    }
    // The motor encoders and load cells the loop reads (`<lsms><motor_encoder>`, `<load_cell>`).
    for e in crane.motor_encoders.iter_mut() {
        e.quantum *= d.motor_encoder_quantum_scale;
    }
    for c in crane.load_cells.iter_mut() {
        c.noise += d.load_cell_noise_n;
    }
    AnalyticModel::new(&crane.geometry)
        .map_err(|e| format!("impossible geometry: the dispersed crane has no transitions: {e}"))?;
    Ok(crane)
}

/// |sin ν| below which a sample does not enter [`realized_epsilon`]: Assumption 4 holds ν away from 0
/// and π, and where the real sin ν passes through zero (ν_B of this crane, near θ1 = 2°) the ratio
/// of Eq. (28) is not defined.
pub const MIN_SIN_NU: f64 = 0.05;

/// Samples per joint of Ω_s for [`realized_epsilon`].
const EPSILON_GRID: usize = 181;

/// The tolerance ε of Assumption 4 (Eq. 28) that the nominal model `nominal` has against the real
/// crane `real`: the largest |d_o/d − 1| over (A, C), (B, C), (F, G) and |sin ν_o/sin ν − 1| over Ω_s
/// for Z ∈ {A, B, F}, both evaluated in the real crane's configuration at each θ (samples with
/// |sin ν| < [`MIN_SIN_NU`] left out).
pub fn realized_epsilon(nominal: &AnalyticModel, real: &AnalyticModel, env: &SafeEnvelope) -> f64 {
    let (so, s) = (&nominal.s, &real.s);
    let mut eps = [so.d_ac / s.d_ac, so.d_bc / s.d_bc, so.d_fg / s.d_fg]
        .iter()
        .map(|r| (r - 1.0).abs())
        .fold(0.0, f64::max);
    let n = EPSILON_GRID;
    let at = |j: usize, i: usize| {
        env.theta_min[j] + (env.theta_max[j] - env.theta_min[j]) * i as f64 / (n - 1) as f64
    };
    let mut ratio = |o: f64, r: f64| {
        if r.abs() >= MIN_SIN_NU {
            eps = eps.max((o / r - 1.0).abs());
        }
    };
    for i in 0..n {
        let t1 = at(1, i);
        let real_a = real.cables(t1, 0.0).a;
        let nom_a = cable_a_in(so, t1, real_a.config);
        ratio(nom_a.sin_nu_a, real_a.sin_nu_a);
        let t2 = at(2, i);
        for theta1 in [t1, 0.0] {
            let real_b = real.cables(theta1, t2).b;
            let nom_b = cable_b_in(so, theta1, t2, real_b.config);
            ratio(nom_b.sin_nu_b.abs(), real_b.sin_nu_b.abs());
            ratio(nom_b.sin_nu_f, real_b.sin_nu_f);
        }
    }
    eps
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crane() -> CraneModel {
        CraneModel::from_file(lsms_model::default_urdf_path()).unwrap()
    }

    #[test]
    fn a_draw_depends_on_seed_and_run_only() {
        let c = crane();
        let d = Dispersions::default();
        let b = [0.3, 3.0, 3.0];
        let x = draw(&d, &c, b, 42, 7).unwrap();
        assert_eq!(x, draw(&d, &c, b, 42, 7).unwrap());
        assert_ne!(x, draw(&d, &c, b, 42, 8).unwrap());
        assert_ne!(x, draw(&d, &c, b, 43, 7).unwrap());
    }

    #[test]
    fn dispersed_sensors_reach_the_crane_and_leave_the_other_draws_alone() {
        let c = crane();
        let d = Dispersions {
            encoder_noise_scale: Distribution::Uniform([0.5, 4.0]),
            encoder_latency_s: Distribution::Uniform([0.0, 0.02]),
            encoder_rate_scale: Distribution::Uniform([0.125, 1.0]),
            motor_encoder_quantum_scale: Distribution::Uniform([1.0, 64.0]),
            load_cell_noise_n: Distribution::Uniform([0.0, 5.0]),
            ..Dispersions::default()
        };
        let b = [0.3, 3.0, 3.0];
        let mut scales = Vec::new();
        for k in 0..50 {
            let plain = draw(&Dispersions::default(), &c, b, 3, k).unwrap();
            let x = draw(&d, &c, b, 3, k).unwrap();
            // Drawn last: every other value is the one the default dispersions draw.
            assert_eq!(
                Draw {
                    encoder_noise_scale: 1.0,
                    encoder_latency_s: 0.0,
                    encoder_rate_scale: 1.0,
                    motor_encoder_quantum_scale: 1.0,
                    load_cell_noise_n: 0.0,
                    ..x
                },
                plain
            );
            assert_eq!(
                (plain.encoder_noise_scale, plain.encoder_latency_s),
                (1.0, 0.0)
            );
            assert!((0.5..=4.0).contains(&x.encoder_noise_scale));
            assert!((0.0..=0.02).contains(&x.encoder_latency_s));
            let real = dispersed_crane(&c, &x).unwrap();
            for (e, e0) in real.encoders.iter().zip(&c.encoders) {
                assert!((e.noise - e0.noise * x.encoder_noise_scale).abs() <= 1e-18);
                assert!((e.latency_s - e0.latency_s - x.encoder_latency_s).abs() <= 1e-15);
                assert_eq!(e.quantum, e0.quantum);
                assert!((e.rate_hz - e0.rate_hz * x.encoder_rate_scale).abs() <= 1e-12);
                assert!((0.125..=1.0).contains(&x.encoder_rate_scale));
            }
            assert!((1.0..=64.0).contains(&x.motor_encoder_quantum_scale));
            for (e, e0) in real.motor_encoders.iter().zip(&c.motor_encoders) {
                assert_eq!(e.quantum, e0.quantum * x.motor_encoder_quantum_scale);
                assert_eq!((e.noise, e.rate_hz), (e0.noise, e0.rate_hz));
            }
            for (l, l0) in real.load_cells.iter().zip(&c.load_cells) {
                assert_eq!(l.noise, l0.noise + x.load_cell_noise_n);
                assert!((0.0..=5.0).contains(&x.load_cell_noise_n));
            }
            scales.push(x.encoder_noise_scale);
        }
        // Drawn, not fixed.
        assert!(scales.iter().any(|&s| s > 2.5) && scales.iter().any(|&s| s < 1.5));
    }

    #[test]
    fn shifts_stay_within_the_drawn_fraction_of_each_distance() {
        let c = crane();
        let d = Dispersions::default();
        for k in 0..200 {
            let x = draw(&d, &c, [0.3, 3.0, 3.0], 1, k).unwrap();
            for (i, p) in MOVED_POINTS.iter().enumerate() {
                let dist = carrier_offset(&c, *p).norm();
                let s = x.shift_m[i][0].hypot(x.shift_m[i][1]);
                assert!(s <= 0.005 * dist + 1e-15, "{p}: {s} of {dist}");
            }
        }
    }

    #[test]
    fn the_dispersed_crane_moves_the_urdf_and_the_geometry_together() {
        let c = crane();
        let x = draw(&Dispersions::default(), &c, [0.3, 3.0, 3.0], 5, 3).unwrap();
        let real = dispersed_crane(&c, &x).unwrap();
        // The URDF text of the dispersed crane, parsed again, gives the same points and radii.
        for (i, p) in MOVED_POINTS.iter().enumerate() {
            let moved = real.point(*p) - c.point(*p);
            assert!((moved - shift_vector(*p, x.shift_m[i])).norm() < 1e-15);
            let j = real
                .robot
                .joints
                .iter()
                .find(|j| j.child.link == p.link_name())
                .unwrap();
            let o = j.origin.xyz.0;
            assert!(
                (Vec3::new(o[0], o[1], o[2]) - real.point(*p)).norm() < 1e-12,
                "{p}"
            );
        }
        let r = real.pulley_radii();
        for p in Pulley::ALL {
            assert_eq!(r[p], x.pulley_radius_m[p.index()]);
        }
        // A crane whose pulley D sits on the shoulder joint C has no transition θ1*: refused.
        // Pulley D moved beyond E along the arm: A, D, E become colinear, but D never lies between
        // A and E, so cable A has no transition θ1* (Eq. 4): the draw is refused with the reason.
        let mut beyond = x;
        beyond.shift_m[2] = [-2.0 - c.point(Point::D).x, -c.point(Point::D).y];
        let e = dispersed_crane(&c, &beyond).unwrap_err();
        assert!(
            e.contains("impossible geometry") && e.contains("theta1*"),
            "{e}"
        );
        // Its ε against the nominal is of the order of the drawn shifts, and 0 against itself.
        let eps = realized_epsilon(&c.analytic(), &real.analytic(), &c.envelope);
        assert!(eps > 0.0 && eps < 0.05, "ε = {eps}");
        assert_eq!(
            realized_epsilon(&c.analytic(), &c.analytic(), &c.envelope),
            0.0
        );
    }
}
