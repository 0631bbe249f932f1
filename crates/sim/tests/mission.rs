//! Missions (`lsms_sim::mission`): every example in examples/missions/ flies to its end on both
//! profiles and sets each payload down near its target, with the crane's estimate of the payload
//! close to the true mass; bad missions are refused naming the line, key or leg.
use lsms_model::CraneModel;
use lsms_sim::mission::{fly, Mission, MissionError, MissionReport};
use lsms_sim::profile::ProfileKind;
use lsms_sim::runner::LoopOptions;
use lsms_sim::spec::LawKind;
use std::sync::Arc;

const G: f64 = 1.62;

fn example(name: &str) -> String {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/missions/");
    std::fs::read_to_string(format!("{path}{name}")).unwrap()
}

fn plan_of(text: &str) -> Result<lsms_sim::mission::Plan, MissionError> {
    let crane = CraneModel::builtin();
    Mission::from_toml(text)?.plan(&crane, G, LoopOptions::default().control_hz)
}

fn fly_text(text: &str, profile: ProfileKind) -> MissionReport {
    let crane = Arc::new(CraneModel::builtin());
    let plan = plan_of(text).unwrap();
    let (spec, branch) = plan.spec(&crane, profile, 1, true, LawKind::Paper).unwrap();
    fly(&plan, &spec, branch, &mut (), false).unwrap().report
}

/// Each example: flown to its end, every payload released within `mm` of its target on the
/// hardware profile (1 mm on the ideal one), and estimated within 2 % at the end of its carry.
fn check_example(name: &str, places: usize, branch: Option<&str>, mm: f64) {
    for profile in [ProfileKind::Hardware, ProfileKind::Ideal] {
        let r = fly_text(&example(name), profile);
        assert!(r.completed, "{name} {profile:?}: {:?}", r.error);
        assert_eq!(r.places.len(), places, "{name}");
        if let Some(b) = branch {
            assert_eq!(r.branch, b, "{name}");
        }
        let bound = if profile == ProfileKind::Ideal {
            1.0
        } else {
            mm
        };
        for p in &r.places {
            let e = p.placement_error_mm.expect("released");
            assert!(e <= bound, "{name} {profile:?} leg {}: {e} mm", p.leg);
            // Within what Theorems 1–2 allow K there through the Jacobian (hardware profile).
            if profile == ProfileKind::Hardware {
                assert!(
                    e <= p.theorem_bound_mm,
                    "{name} leg {}: {e} mm > {} mm",
                    p.leg,
                    p.theorem_bound_mm
                );
            }
            let m = p.payload_estimate_kg.expect("estimated");
            assert!(
                (m - p.payload_kg).abs() <= 0.02 * p.payload_kg,
                "{name} {profile:?} leg {}: estimate {m} kg of {} kg",
                p.leg,
                p.payload_kg
            );
        }
        // The estimate follows the payload in the air, tick by tick. It is a static balance of
        // the sensed tensions and angles, so the links' accelerations enter it in motion: within
        // 6 % on every example (the lightest payloads, 8 kg, stray most; docs/missions.md).
        let tracking = r
            .legs
            .iter()
            .filter_map(|l| l.payload_estimate_error_max_pct)
            .fold(0.0f64, f64::max);
        eprintln!(
            "{name} {profile:?}: in-air estimate error per leg {:?}",
            r.legs
                .iter()
                .filter_map(|l| Some((
                    l.kind.as_str(),
                    (l.payload_estimate_error_max_pct? * 100.0).round() / 100.0
                )))
                .collect::<Vec<_>>()
        );
        assert!(
            tracking <= 6.0,
            "{name} {profile:?}: the estimate strayed {tracking} %"
        );
        // The loaded legs pull harder than the empty ones: the payload is on the cables.
        let carry = r.legs.iter().find(|l| l.kind == "carry").unwrap();
        assert!(carry.hook_load_max_n > 0.9 * r.places[0].payload_kg * G);
        for l in &r.legs {
            assert!(l.omega_s_margin_min_deg > 0.0, "{name}: leg {l:?} left Ω_s");
        }
        eprintln!(
            "{name} {profile:?}: branch {}, K max {:.2} mm, bounds {:?} mm, placements {:?} mm, estimates {:?} kg (in the air within {tracking:.2} %), base moment {:.2} N m, {:.2} s wall",
            r.branch,
            r.k_error_max_mm,
            r.places.iter().map(|p| p.theorem_bound_mm).collect::<Vec<_>>(),
            r.places.iter().map(|p| p.placement_error_mm.unwrap()).collect::<Vec<_>>(),
            r.places.iter().map(|p| p.payload_estimate_kg.unwrap()).collect::<Vec<_>>(),
            r.base_moment_max_n_m,
            r.wall_s
        );
    }
}

#[test]
fn the_pick_and_place_example_sets_its_box_down_within_ten_millimetres() {
    check_example("pick_and_place.toml", 1, None, 10.0);
}

#[test]
fn the_surface_sample_needs_the_minus_branch_and_the_planner_finds_it() {
    check_example("surface_sample.toml", 1, Some("minus"), 10.0);
    // Forced onto the plus branch, the same mission is refused naming the branch's reason.
    let forced = example("surface_sample.toml").replace(
        "name = \"surface sample\"",
        "name = \"surface sample\"\nbranch = \"plus\"",
    );
    let crane = Arc::new(CraneModel::builtin());
    let err = plan_of(&forced)
        .unwrap()
        .spec(&crane, ProfileKind::Hardware, 0, true, LawKind::Paper)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("outside Ω_s") && err.contains("t = 0.000 s"),
        "{err}"
    );
}

#[test]
fn deck_to_surface_changes_branch_in_a_joint_move_and_a_line_is_refused() {
    check_example("deck_to_surface.toml", 1, Some("plus"), 10.0);
    // The same carry as a straight line needs the other branch on the way: refused, naming it.
    let line = example("deck_to_surface.toml").replace("path = \"joint\"", "path = \"line\"");
    let crane = Arc::new(CraneModel::builtin());
    let err = plan_of(&line)
        .unwrap()
        .spec(&crane, ProfileKind::Hardware, 0, true, LawKind::Paper)
        .unwrap_err()
        .to_string();
    assert!(err.contains("needs a branch change"), "{err}");
    let bad = example("deck_to_surface.toml").replace("path = \"joint\"", "path = \"arc\"");
    assert!(refused(&bad).contains("path = \"arc\""));
}

#[test]
fn the_survey_sets_its_instrument_down_on_five_pads() {
    check_example("survey.toml", 5, None, 10.0);
}

/// A small valid mission, edited by each bad-input case.
const BASE: &str = r#"
start = [2.97, 0.0, -0.7]

[[pad]]
name = "deck"
centre = [2.97, 0.0]
half_side = 0.15
surface_z = -0.45

[[leg]]
kind = "lower"

[[leg]]
kind = "pick"
kg = 20.0

[[leg]]
kind = "lift"
by = 0.2
"#;

fn refused(text: &str) -> String {
    match plan_of(text) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_missions_are_refused_in_one_line_naming_what_is_wrong() {
    assert!(plan_of(BASE).is_ok());
    let cases: Vec<(String, &[&str])> = vec![
        (BASE.replace("half_side = 0.15", "half_side = 0.15\ncolour = 3"), &["line", "colour"]),
        (BASE.replace("kind = \"lift\"", "kind = \"hover\""), &["line", "hover"]),
        (BASE.replace("kg = 20.0", "kg = nan"), &["leg 2", "line 13", "kg = NaN", "finite"]),
        (BASE.replace("by = 0.2", "by = inf"), &["leg 3", "line 17", "by = inf"]),
        (BASE.replace("start = [2.97, 0.0, -0.7]", "start = [2.97, nan, -0.7]"), &["line 2", "start"]),
        (BASE.replace("kg = 20.0", "kg = 36.0"), &["leg 2", "pick", "line 13", "36 kg", "rated load of 35 kg"]),
        (BASE.replace("kind = \"pick\"\nkg = 20.0", "kind = \"place\""), &["leg 2", "place", "before a pick"]),
        (BASE.replace("kind = \"lower\"", "kind = \"lift\"\nby = 0.1"), &["leg 2", "pick", "above pad \"deck\""]),
        (BASE.replace("centre = [2.97, 0.0]", "centre = [0.0, 2.97]"), &["leg 1", "lower", "no pad under K"]),
        (format!("{BASE}\n[[leg]]\nkind = \"dwell\"\ns = 1e9\n"), &["the mission lasts", "more than a run may"]),
        (BASE.replace("kind = \"lift\"\nby = 0.2", "kind = \"carry\"\nto = [2.97, 0.0, -0.3]\n\n[[leg]]\nkind = \"lower\"\nto = [2.97, 0.0, -0.5]"), &["leg 4", "lower", "already at or below"]),
        (BASE.replace("start = [2.97, 0.0, -0.7]", "start = [2.97, 0.0, -0.7]\nspeed_m_s = -1"), &["line 3", "speed_m_s"]),
        (BASE.replace("start = [2.97, 0.0, -0.7]", "start = [2.97, 0.0, -0.7]\nbranch = \"left\""), &["line 3", "branch", "plus"]),
        (BASE.replace("[[leg]]\nkind = \"lower\"\n\n", ""), &["leg 1", "pick", "above pad"]),
    ];
    for (text, want) in &cases {
        let e = refused(text);
        assert_eq!(e.lines().count(), 1, "{e}");
        for w in *want {
            assert!(e.contains(w), "{e:?} lacks {w:?}");
        }
    }
    // The rating is a weight: 20 kg is within the L35's 35 kg on the Moon, not on Mars (15.28 kg).
    let crane = CraneModel::builtin();
    let e = Mission::from_toml(BASE)
        .unwrap()
        .plan(&crane, 3.711, LoopOptions::default().control_hz)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("35 kg at 1.62 m/s²") && e.contains("15.28 kg"),
        "{e}"
    );
    // A target out of reach is refused when the path is solved, naming its time and point.
    let far = BASE.replace("by = 0.2", "by = 2.0");
    let crane = Arc::new(CraneModel::builtin());
    let e = plan_of(&far)
        .unwrap()
        .spec(&crane, ProfileKind::Hardware, 0, true, LawKind::Paper)
        .unwrap_err()
        .to_string();
    assert!(e.contains("K's path") && e.contains("K at ("), "{e}");
}

#[test]
fn a_spilling_payload_is_tracked_by_the_cranes_estimate_within_five_percent() {
    // 20 kg of regolith losing 40 g/s in the air: about a quarter of it is gone by the place.
    let text = example("pick_and_place.toml").replace("kg = 20.0", "kg = 20.0\nspill_kg_s = 0.04");
    let r = fly_text(&text, ProfileKind::Hardware);
    assert!(r.completed, "{:?} {:?}", r.error, r.held);
    let mut checked = 0;
    for l in r
        .legs
        .iter()
        .filter(|l| matches!(l.kind.as_str(), "lift" | "carry" | "dwell"))
    {
        let (Some(m), Some(e)) = (l.payload_kg, l.payload_estimate_kg) else {
            continue;
        };
        assert!(
            (e - m).abs() <= 0.05 * m,
            "leg at {} s: estimate {e} kg of {m} kg",
            l.t0_s
        );
        checked += 1;
    }
    assert!(checked >= 5, "{checked} loaded legs");
    // In motion too: on every tick of the carries, once the payload has hung free for 2 s, the
    // estimate is within 5 % of what is left on the hook.
    let mut worst: f64 = 0.0;
    for l in r.legs.iter().filter(|l| l.kind == "carry") {
        let e = l
            .payload_estimate_error_max_pct
            .expect("the payload hangs free on a carry");
        worst = worst.max(e);
    }
    assert!(
        worst <= 5.0,
        "the estimate strayed {worst} % from the spilling mass in a carry"
    );
    let p = &r.places[0];
    assert!(
        p.payload_kg < 0.8 * p.declared_kg,
        "{} of {} kg left",
        p.payload_kg,
        p.declared_kg
    );
    assert!(p.placement_error_mm.unwrap() <= 10.0);
    eprintln!(
        "spill: {:.2} of {} kg set down; in the carries the estimate within {worst:.2} % of the mass on every tick; estimates at the loaded legs' ends: {:?}",
        p.payload_kg,
        p.declared_kg,
        r.legs
            .iter()
            .filter_map(|l| Some((l.payload_kg?, l.payload_estimate_kg?)))
            .collect::<Vec<_>>()
    );
}

#[test]
fn a_payload_heavier_than_the_rating_is_caught_by_the_estimate_and_the_crane_held() {
    // Declared 30 kg (within the 35 kg rating), really 45 kg.
    let text = example("pick_and_place.toml").replace("kg = 20.0", "kg = 30.0\nactual_kg = 45.0");
    let r = fly_text(&text, ProfileKind::Hardware);
    assert!(!r.completed);
    let held = r.held.as_deref().unwrap();
    assert!(
        held.contains("overload") && held.contains("rated 35 kg"),
        "{held}"
    );
    // Held during the lift, before the carry began: the payload was never carried.
    let lift = r.legs.iter().find(|l| l.kind == "lift").unwrap();
    let t: f64 = held[4..held.find(" s:").unwrap()].trim().parse().unwrap();
    assert!(
        t >= lift.t0_s && t <= lift.t0_s + lift.duration_s,
        "held at {t} s"
    );
    assert!(r.places[0].placement_error_mm.is_none());
    // The same payload declared honestly is refused before the flight.
    let honest = example("pick_and_place.toml").replace("kg = 20.0", "kg = 45.0");
    assert!(refused(&honest).contains("rated load of 35 kg"));
    // A declared 30 kg that is 30 kg flies.
    let fine = example("pick_and_place.toml").replace("kg = 20.0", "kg = 30.0");
    assert!(fly_text(&fine, ProfileKind::Hardware).completed);
}

/// The built-in crane with its end effector declared as a hook `below_k` m below K.
fn hooked_crane(below_k: f64) -> CraneModel {
    let text = lsms_model::BUILTIN_URDF.replace(
        r#"<end_effector point="K"/>"#,
        &format!(r#"<end_effector point="hook" below_k="{below_k}"/>"#),
    );
    assert_ne!(
        text,
        lsms_model::BUILTIN_URDF,
        "the built-in crane declares its end effector"
    );
    CraneModel::from_urdf_str(&text).unwrap()
}

#[test]
fn a_crane_with_a_hook_below_k_places_the_hook_where_the_mission_says() {
    let d = 0.5;
    let crane = hooked_crane(d);
    assert_eq!(
        crane.end_effector,
        lsms_model::EndEffector::Hook { below_k_m: d }
    );
    let text = example("pick_and_place.toml");
    let mission = Mission::from_toml(&text).unwrap();
    let hz = LoopOptions::default().control_hz;
    let on_k = mission.plan(&CraneModel::builtin(), G, hz).unwrap();
    let on_hook = mission.plan(&crane, G, hz).unwrap();
    // The same mission for the hook: K flies through the same points d higher (z is down). The
    // lowers onto a pad end where the payload touches it, which the K crane's short sling puts
    // K_SLING_M nearer: so those legs (and the clock after them) differ by that.
    let sling_k = lsms_model::urdf::K_SLING_M;
    assert_eq!(on_k.waypoints.len(), on_hook.waypoints.len());
    for (a, b) in on_k.waypoints.iter().zip(&on_hook.waypoints) {
        let dz = a.p.z - b.p.z;
        assert!((a.p.xy() - b.p.xy()).norm() < 1e-12);
        // The start and the free moves: the hook's drop; a lower onto a pad: the drop less the K
        // crane's own sling (both hang their payload on the pad).
        assert!(
            (dz - d).abs() < 1e-9 || (dz - (d - sling_k)).abs() < 1e-9,
            "K {dz} m higher at t = {}",
            a.t
        );
    }
    let crane = Arc::new(crane);
    let (spec, branch) = on_hook
        .spec(&crane, ProfileKind::Hardware, 1, true, LawKind::Paper)
        .unwrap();
    let run = fly(&on_hook, &spec, branch, &mut (), false).unwrap();
    let r = run.report;
    assert!(r.completed, "{:?}", r.error);
    let place = &r.places[0];
    let e = place.placement_error_mm.unwrap();
    assert!(e <= 10.0 && e <= place.theorem_bound_mm, "{e} mm");
    // Set down on the drop zone's surface (z = −0.35 m).
    let at = place.released_at_m.unwrap();
    assert!((at[2] - (-0.35)).abs() < 2e-3, "released at z = {}", at[2]);
    let carry = r.legs.iter().find(|l| l.kind == "carry").unwrap();
    assert!(carry.hook_load_max_n > 0.9 * 20.0 * G);
    let m = place.payload_estimate_kg.unwrap();
    assert!((m - 20.0).abs() <= 0.02 * 20.0, "estimate {m} kg");
    eprintln!(
        "hook {d} m below K: placement {e:.2} mm (bound {:.2} mm), K max {:.2} mm, estimate {m:.2} kg, base moment {:.1} N m",
        place.theorem_bound_mm, r.k_error_max_mm, r.base_moment_max_n_m
    );
}

#[test]
fn a_bad_end_effector_is_refused_naming_it() {
    for (decl, needle) in [
        (r#"<end_effector point="hook"/>"#, "below_k"),
        (r#"<end_effector point="hook" below_k="0.001"/>"#, "below_k"),
        (r#"<end_effector point="hook" below_k="NaN"/>"#, "below_k"),
        (r#"<end_effector point="hook" below_k="500"/>"#, "below_k"),
        (r#"<end_effector point="K" below_k="0.3"/>"#, "below_k"),
        (r#"<end_effector point="J"/>"#, "'J' is not an end effector"),
        (
            r#"<end_effector point="hook" below_k="0.3" drop="1"/>"#,
            "drop",
        ),
        (
            r#"<end_effector point="K"/><end_effector point="K"/>"#,
            "twice",
        ),
    ] {
        let text = lsms_model::BUILTIN_URDF.replace(r#"<end_effector point="K"/>"#, decl);
        let e = CraneModel::from_urdf_str(&text).unwrap_err().to_string();
        assert!(e.contains(needle) && !e.contains('\n'), "{decl}: {e}");
    }
    // The family scales the hook's drop with every other length.
    let text = lsms_model::BUILTIN_URDF.replace(
        r#"<end_effector point="K"/>"#,
        r#"<end_effector point="hook" below_k="0.4"/>"#,
    );
    let big = lsms_model::family::scale_urdf_text(&text, 3.0).unwrap();
    let big = CraneModel::from_urdf_str(&big).unwrap();
    assert!((big.end_effector.below_k_m() - 1.2).abs() < 1e-12);
}

#[test]
fn a_mission_flies_under_each_law_and_its_report_names_it() {
    let text = example("pick_and_place.toml");
    let crane = Arc::new(CraneModel::builtin());
    let plan = plan_of(&text).unwrap();
    for law in LawKind::ALL {
        let (spec, branch) = plan
            .spec(&crane, ProfileKind::Hardware, 1, true, law)
            .unwrap();
        let r = fly(&plan, &spec, branch, &mut (), false).unwrap().report;
        assert!(r.completed, "{law:?}: {:?} {:?}", r.error, r.held);
        assert!(r.law.starts_with(law.key()), "{} for {law:?}", r.law);
        let e = r.places[0].placement_error_mm.unwrap();
        assert!(e <= 10.0, "{law:?}: {e} mm");
        eprintln!(
            "{}: K max {:.2} mm, mean over legs {:.2} mm, placement {e:.2} mm, base moment {:.2} N m",
            r.law,
            r.k_error_max_mm,
            r.legs.iter().map(|l| l.k_error_mean_mm).sum::<f64>() / r.legs.len() as f64,
            r.base_moment_max_n_m
        );
    }
}
