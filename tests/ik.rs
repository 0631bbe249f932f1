//! The end effector's inverse kinematics on the built-in LSMS-L35: both closed-form solutions
//! reach the target to 10⁻⁹ m over Ω_s, the pose a target came from is one of them and inside Ω_s,
//! and `lsms ik --json` keeps its keys for scripts.
mod common;
use common::lsms;
use lsms_control::ik::{end_effector, inverse_kinematics, manipulability};
use lsms_model::CraneModel;

#[test]
fn fk_of_ik_is_the_identity_over_the_safe_envelope() {
    let crane = CraneModel::builtin();
    let (p, env) = (&crane.geometry.points, &crane.envelope);
    let mut worst = 0.0f64;
    let n = 12;
    for i0 in 0..=n {
        for i1 in 0..=n {
            for i2 in 0..=n {
                let f = |i: usize, k: usize| {
                    env.theta_min[i] + (env.theta_max[i] - env.theta_min[i]) * k as f64 / n as f64
                };
                // The waist inside (−π, π): ±π are one angle.
                let theta = [f(0, i0).clamp(-3.1, 3.1), f(1, i1), f(2, i2)];
                let target = end_effector(p, &theta);
                let sols = inverse_kinematics(p, env, target).unwrap();
                for s in &sols {
                    worst = worst.max(s.residual_m);
                }
                let back = sols
                    .iter()
                    .find(|s| (0..3).all(|j| (s.theta[j] - theta[j]).abs() < 1e-7));
                let back = back.unwrap_or_else(|| panic!("{theta:?} not among {sols:?}"));
                assert!(back.feasible(), "{theta:?}: {back:?}");
            }
        }
    }
    assert!(worst <= 1e-9, "largest FK∘IK residual {worst} m");
    // K's singular pose: the forearm in line with the arm (the elbow at θ2s, where the two
    // solutions meet); it lies inside the L35's Ω_s, and K's Jacobian is regular away from it.
    let straight = p.g.y.atan2(p.g.x) - p.k.y.atan2(p.k.x);
    assert!(
        env.theta_min[2] < straight && straight < env.theta_max[2],
        "{straight}"
    );
    let at = |t2: f64| manipulability(p, &[0.4, -0.1, t2]);
    assert!(at(straight) < 1e-9, "{}", at(straight));
    assert!(at(straight + 0.3) > 0.05 && at(straight - 0.3) > 0.05);
    let target = end_effector(p, &[0.4, -0.1, straight]);
    let [a, b] = inverse_kinematics(p, env, target).unwrap();
    assert!(
        (0..3).all(|j| (a.theta[j] - b.theta[j]).abs() < 1e-6),
        "{a:?} {b:?}"
    );
}

/// Uniform draws in [0, 1) from a seeded xoshiro256++ (53 bits of one `next_u64`).
struct Uniform(rand_xoshiro::Xoshiro256PlusPlus);

impl Uniform {
    fn new(seed: u64) -> Self {
        use rand_xoshiro::rand_core::SeedableRng;
        Uniform(rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed))
    }
    fn in_range(&mut self, lo: f64, hi: f64) -> f64 {
        use rand_xoshiro::rand_core::RngCore;
        lo + (hi - lo) * ((self.0.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

#[test]
fn ik_round_trips_at_random_points_on_both_branches() {
    let crane = CraneModel::builtin();
    let (p, env) = (&crane.geometry.points, &crane.envelope);
    let mut rng = Uniform::new(20261221);
    // Random poses inside Ω_s: the pose is one of the two solutions, on either branch, and the
    // other solution reaches the same point.
    let (mut worst, mut on) = (0.0f64, [0usize; 2]);
    for _ in 0..20_000 {
        let theta: [f64; 3] = std::array::from_fn(|j| {
            rng.in_range(env.theta_min[j].max(-3.1), env.theta_max[j].min(3.1))
        });
        let target = end_effector(p, &theta);
        let sols = inverse_kinematics(p, env, target).unwrap();
        for s in &sols {
            worst = worst.max(s.residual_m);
            let reached = end_effector(p, &s.theta);
            assert!((reached - target).norm() <= 1e-9, "{theta:?}: {s:?}");
        }
        let back = sols
            .iter()
            .find(|s| (0..3).all(|j| (s.theta[j] - theta[j]).abs() < 1e-7))
            .unwrap_or_else(|| panic!("{theta:?} not among {sols:?}"));
        assert!(back.feasible(), "{theta:?}: {back:?}");
        on[back.branch as usize] += 1;
    }
    assert!(worst <= 1e-9, "largest FK∘IK residual {worst} m");
    // Both branches hold a fair share of Ω_s (the elbow's range spans the straight pose).
    assert!(on[0] > 2_000 && on[1] > 2_000, "poses per branch {on:?}");
    // Random targets in {G} over the crane's reach: wherever IK has a real solution, both
    // solutions (feasible or not) reach the target to 10⁻⁹ m; feasibility is what Ω_s says.
    let (mut solved, mut feasible) = (0usize, [0usize; 2]);
    for _ in 0..20_000 {
        let target = lsms_control::Vec3::new(
            rng.in_range(-3.5, 3.5),
            rng.in_range(-3.5, 3.5),
            rng.in_range(-2.0, 4.0),
        );
        let Ok(sols) = inverse_kinematics(p, env, target) else {
            continue;
        };
        solved += 1;
        for s in &sols {
            assert!(s.residual_m <= 1e-9, "{target:?}: {s:?}");
            assert!((end_effector(p, &s.theta) - target).norm() <= 1e-9);
            // (A pose within rounding of Ω_s's boundary may fall either way.)
            let margin = env.margin(&s.theta);
            if margin.abs() > 1e-9 {
                assert_eq!(s.feasible(), margin > 0.0, "{target:?}: {s:?}");
            }
            if s.feasible() {
                feasible[s.branch as usize] += 1;
            }
        }
    }
    assert!(
        solved > 2_000 && feasible[0] > 500 && feasible[1] > 500,
        "{solved} solved, feasible per branch {feasible:?}"
    );
    eprintln!("random poses per branch {on:?}, worst residual {worst:.1e} m; random targets: {solved} solved, feasible per branch {feasible:?}");
}

#[test]
fn ik_json_lists_both_solutions_with_their_feasibility() {
    let crane = CraneModel::builtin();
    let k = end_effector(&crane.geometry.points, &[0.3, -0.2, 0.4]);
    let (x, y, z) = (k.x.to_string(), k.y.to_string(), k.z.to_string());
    let (code, out, err) = lsms(&["ik", &x, &y, &z, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["target"].as_array().unwrap().len(), 3);
    let sols = v["solutions"].as_array().unwrap();
    assert_eq!(sols.len(), 2);
    let mut found = false;
    for s in sols {
        let th: Vec<f64> = s["theta_deg"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a.as_f64().unwrap())
            .collect();
        assert!(s["residual_m"].as_f64().unwrap() < 1e-9);
        let feasible = s["feasible"].as_bool().unwrap();
        assert_eq!(feasible, s["reason"].is_null(), "{s}");
        let want = [0.3f64, -0.2, 0.4].map(f64::to_degrees);
        if (0..3).all(|j| (th[j] - want[j]).abs() < 1e-6) {
            found = feasible;
        }
    }
    assert!(found, "the pose the target came from, feasible: {out}");
    // Out of reach: one line, exit 2.
    common::assert_bad(&["ik", "30", "0", "0"], "reaches");
    common::assert_bad(&["ik", "NaN", "0", "0"], "finite");
}

#[test]
fn a_hook_below_k_is_the_end_effector_ik_and_the_workspace_place() {
    let d = std::env::temp_dir().join(format!("lsms-ik-hook-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let urdf = d.join("hooked.urdf");
    let drop = 0.75;
    std::fs::write(
        &urdf,
        lsms_model::BUILTIN_URDF.replace(
            r#"<end_effector point="K"/>"#,
            &format!(r#"<end_effector point="hook" below_k="{drop}"/>"#),
        ),
    )
    .unwrap();
    let urdf = urdf.to_str().unwrap();
    let crane = CraneModel::builtin();
    let theta = [0.3, -0.2, 0.4];
    let k = end_effector(&crane.geometry.points, &theta);
    // The hook hangs `drop` below K (z is down): the pose that puts K at k puts the hook there.
    let hook = k + lsms_control::Vec3::new(0.0, 0.0, drop);
    let (x, y, z) = (hook.x.to_string(), hook.y.to_string(), hook.z.to_string());
    let (code, out, err) = lsms(&["ik", &x, &y, &z, "--urdf", urdf, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["end_effector"], format!("hook {drop} m below K"));
    let (kx, ky, kz) = (k.x.to_string(), k.y.to_string(), k.z.to_string());
    let (_, on_k, _) = lsms(&["ik", &kx, &ky, &kz, "--json"]);
    let on_k: serde_json::Value = serde_json::from_str(&on_k).unwrap();
    assert_eq!(on_k["end_effector"], "K");
    assert_eq!(v["solutions"], on_k["solutions"], "{out}");
    // The workspace: K's, lowered by the drop.
    let ws = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec!["workspace", "--n", "7", "--json"];
        args.extend_from_slice(extra);
        let (code, out, err) = lsms(&args);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str(&out).unwrap()
    };
    let (a, b) = (ws(&[]), ws(&["--urdf", urdf]));
    for i in 0..2 {
        let (ha, hb) = (
            a["height_range_m"][i].as_f64().unwrap(),
            b["height_range_m"][i].as_f64().unwrap(),
        );
        assert!((ha - hb - drop).abs() < 1e-12, "{ha} vs {hb}");
        assert_eq!(a["reach_range_m"][i], b["reach_range_m"][i]);
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn workspace_gives_the_grid_its_extent_and_a_figure() {
    let d = std::env::temp_dir().join(format!("lsms-ik-ws-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let png = d.join("ws.png");
    let (code, out, err) = lsms(&[
        "workspace",
        "--n",
        "9",
        "--json",
        "--png",
        png.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 81);
    // The arm stretches out straight inside Ω_s: the largest reach is |G| + |K| in the plane
    // (sampled on a 9-point grid, so to within the grid's spacing).
    let crane = CraneModel::builtin();
    let p = &crane.geometry.points;
    let full = p.g.x.hypot(p.g.y) + p.k.x.hypot(p.k.y);
    let max = v["reach_range_m"][1].as_f64().unwrap();
    assert!(max <= full + 1e-9 && max > full - 0.05, "{max} vs {full}");
    for q in pts {
        let th = q["theta_deg"].as_array().unwrap();
        let t2 = th[1].as_f64().unwrap().to_radians();
        let want = lsms_sim::report::branch_key(lsms_control::ik::branch_of(p, t2));
        assert_eq!(q["branch"], want);
    }
    let (w, h, _) = lsms_record::figures::read_png(&png).unwrap();
    assert_eq!((w, h), lsms_record::study_figures::WORKSPACE_SIZE);
    common::assert_bad(&["workspace", "--n", "1"], "--n");
    std::fs::remove_dir_all(&d).unwrap();
}

/// A task-space trajectory file (`t,x_m,y_m,z_m`): K flies straight lines through the inverse
/// kinematics; on the ideal analytic plant K follows them to within a tenth of a millimetre, and a
/// point out of reach is refused naming the file, the time and the point.
#[test]
fn a_task_space_file_flies_straight_lines_of_k() {
    let crane = CraneModel::builtin();
    let p = &crane.geometry.points;
    let a = end_effector(p, &[0.0, -0.2, -0.4]);
    let b = end_effector(p, &[0.3, 0.1, -0.3]);
    let d = std::env::temp_dir().join(format!("lsms-ik-task-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("move.csv");
    std::fs::write(
        &file,
        format!(
            "t,x_m,y_m,z_m\n0,{},{},{}\n30,{},{},{}\n35,{},{},{}\n",
            a.x, a.y, a.z, b.x, b.y, b.z, b.x, b.y, b.z
        ),
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let (code, out, err) = lsms(&[
        "run",
        "--plant",
        "analytic",
        "--profile",
        "ideal",
        "--trajectory",
        f,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ee = v["end_effector_error_mm"].as_array().unwrap();
    let (max, mean) = (ee[0].as_f64().unwrap(), ee[1].as_f64().unwrap());
    assert!(
        max < 0.1 && mean <= max,
        "K error max {max} mm, mean {mean} mm"
    );
    // Out of reach half way: refused before the run, naming the time and the point.
    std::fs::write(
        &file,
        format!("t,x_m,y_m,z_m\n0,{},{},{}\n10,9,0,-1\n", a.x, a.y, a.z),
    )
    .unwrap();
    let (code, _, err) = lsms(&["run", "--plant", "analytic", "--trajectory", f]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("move.csv") && err.contains("at t = "), "{err}");
    std::fs::remove_dir_all(&d).unwrap();
}
