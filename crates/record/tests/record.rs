//! Rerun recordings read back in Rust, and the PNG figures.
use lsms_control::{CableBConfig, Controller, Gains};
use lsms_model::CraneModel;
use lsms_record::figures::{png, read_png, FIGURE_SIZE};
use lsms_record::inspect::{read_rrd, RecordingContents};
use lsms_record::{RecordOptions, Session, ENTITY_PATHS};
use lsms_sim::reference::SuiteTest;
use lsms_sim::runner::{
    fly, AnalyticPlant, LoopOptions, Observation, Plant, PlantError, Run, Scene, Tick,
};
use lsms_twin::TwinError;
use std::collections::BTreeSet;
use std::path::PathBuf;

fn crane() -> CraneModel {
    CraneModel::from_file(lsms_model::default_urdf_path()).unwrap()
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lsms-record-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An analytic plant whose step fails after `left` steps.
struct FailingPlant {
    inner: AnalyticPlant,
    left: usize,
}

impl Plant for FailingPlant {
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), PlantError> {
        if self.left == 0 {
            // Any plant error will do; this one carries a text the tests can find.
            return Err(PlantError::Twin(TwinError::Model(
                "injected failure".into(),
            )));
        }
        self.left -= 1;
        self.inner.step(omega_c)
    }
    fn observe(&self) -> Observation {
        self.inner.observe()
    }
    fn scene(&self) -> Scene {
        self.inner.scene()
    }
}

/// Fly the all-joints test compressed by `scale`, recording into `rrd`; `fail_after` plant steps.
fn record(rrd: &std::path::Path, scale: f64, fail_after: Option<usize>, finish: bool) -> Run {
    let c = crane();
    let m = c.analytic();
    let mut ctl = Controller::new(m, Gains::PAPER);
    let traj = SuiteTest::All
        .trajectory(scale, &c.envelope, &c.limits)
        .unwrap();
    let inner = AnalyticPlant::new(m, c.geometry.points, traj.sample(0.0).theta, 1.0 / 2000.0);
    let mut plant = FailingPlant {
        inner,
        left: fail_after.unwrap_or(usize::MAX),
    };
    let opts = RecordOptions {
        rrd: Some(rrd.to_path_buf()),
        ..RecordOptions::default()
    };
    let session = Session::open(&opts).unwrap().expect("a session for --rrd");
    let mut rec = session.recorder("all", &c).unwrap();
    let run = fly(
        &mut plant,
        &mut ctl,
        &traj,
        &LoopOptions::default(),
        &mut rec,
    );
    if finish {
        let s = rec.finish(Some(&run)).unwrap();
        assert_eq!(s.ticks, run.ticks.len());
        session.close().unwrap();
    } else {
        // As if the program unwound: the recorder and session are only dropped.
        drop(rec);
        drop(session);
    }
    run
}

#[test]
fn a_short_recording_reads_back_with_its_entities_and_one_scalar_row_per_tick() {
    let d = scratch("short");
    let rrd = d.join("all.rrd");
    let run = record(&rrd, 0.02, None, true);
    assert!(run.error.is_none());
    let recs = read_rrd(&rrd).unwrap();
    assert_eq!(recs.len(), 1, "one recording");
    let r = &recs[0];
    for p in ENTITY_PATHS {
        assert!(
            r.entities.contains_key(p),
            "missing entity {p}: {:?}",
            r.entities.keys()
        );
    }
    for p in [
        "world/kingpost/visual/boxes",
        "world/arm/visual/cylinders",
        "world/forearm/visual/spheres",
    ] {
        assert!(r.entities[p].static_rows > 0, "{p} is static");
    }
    let n = run.ticks.len();
    for p in ["plots/angles", "plots/errors", "plots/motors"] {
        assert_eq!(r.entities[p].rows, n, "{p}: one row per control tick");
    }
    // The analytic plant reports no tensions: no tension rows. Configurations are step signals:
    // a row at the first tick, at each change, and at the last tick.
    assert_eq!(r.entities["plots/tensions"].rows, 0);
    let changes = run
        .ticks
        .windows(2)
        .filter(|w| w[0].config_a != w[1].config_a || w[0].config_b != w[1].config_b)
        .count();
    assert!(changes >= 6);
    assert_eq!(r.entities["plots/configs"].rows, changes + 2);
    let angles = &r.entities["plots/angles"];
    for (k, tick) in run.ticks.iter().enumerate() {
        assert!((angles.times[k] - tick.t).abs() < 1e-6, "time of row {k}");
        let row = &angles.scalars[k];
        assert_eq!(row.len(), 6);
        for j in 0..3 {
            assert!((row[j] - tick.theta[j].to_degrees()).abs() < 1e-9);
            assert!((row[3 + j] - tick.theta_d[j].to_degrees()).abs() < 1e-9);
        }
    }
    // 3D at no more than 60 Hz.
    let dur = run.ticks.last().unwrap().t - run.ticks[0].t;
    let frames = r.entities["world/arm"].rows;
    assert!(
        frames >= 2 && frames as f64 <= dur * 60.0 + 1.0,
        "{frames} frames in {dur} s"
    );
    // The all-joints test switches configurations: the event log says so.
    let ev = &r.entities["events"].texts;
    assert!(
        ev.iter().any(|t| t.contains("switch believed: cable B")),
        "{ev:?}"
    );
    assert!(ev.last().unwrap().contains("run finished"), "{ev:?}");
}

#[test]
fn a_run_that_stops_on_an_error_leaves_a_complete_file() {
    let d = scratch("error");
    for finish in [true, false] {
        let rrd = d.join(format!("stopped-{finish}.rrd"));
        let run = record(&rrd, 0.05, Some(1000), finish);
        let err = run.error.as_ref().unwrap().to_string();
        assert!(err.contains("injected failure"), "{err}");
        // 5 plant steps per control tick: 200 ticks flown, plus the one whose step failed.
        assert_eq!(run.ticks.len(), 201);
        // A session dropped without close (the command failed) keeps its recording in
        // `<stem>.failed.rrd` and leaves the target alone.
        let kept = if finish {
            rrd.clone()
        } else {
            assert!(!rrd.exists());
            lsms_record::failed_path(&rrd)
        };
        let recs = read_rrd(&kept).unwrap();
        let r = &recs[0];
        assert_eq!(
            r.entities["plots/angles"].rows,
            run.ticks.len(),
            "finish = {finish}"
        );
        let configs = &r.entities["plots/configs"];
        assert!((configs.times.last().unwrap() - run.ticks.last().unwrap().t).abs() < 1e-6);
        let last_t = run.ticks.last().unwrap().t;
        assert!((r.entities["plots/angles"].times.last().unwrap() - last_t).abs() < 1e-6);
        if finish {
            let ev = &r.entities["events"].texts;
            assert!(ev.last().unwrap().contains("run stopped"), "{ev:?}");
        }
    }
}

#[test]
fn a_figure_renders_to_a_png_of_its_size_that_is_not_blank() {
    let c = crane();
    let m = c.analytic();
    let mut ctl = Controller::new(m, Gains::PAPER);
    let traj = SuiteTest::Elbow
        .trajectory(0.05, &c.envelope, &c.limits)
        .unwrap();
    let mut plant = AnalyticPlant::new(m, c.geometry.points, traj.sample(0.0).theta, 1.0 / 2000.0);
    let run = fly(
        &mut plant,
        &mut ctl,
        &traj,
        &LoopOptions::default(),
        &mut (),
    );
    let d = scratch("png");
    let path = d.join("fig7.png");
    let bytes = png(
        "Fig. 7: Elbow only",
        &run.ticks,
        [false, true, true],
        FIGURE_SIZE,
    )
    .unwrap();
    lsms_model::files::write_whole(&path, &bytes).unwrap();
    let (w, h, px) = read_png(&path).unwrap();
    assert_eq!((w, h), FIGURE_SIZE);
    let n = (w * h) as usize;
    let white = px.chunks(3).filter(|p| p.iter().all(|&v| v >= 250)).count();
    let coloured = px
        .chunks(3)
        .filter(|p| {
            let (mx, mn) = (*p.iter().max().unwrap(), *p.iter().min().unwrap());
            mx - mn > 60
        })
        .count();
    assert!(white < n * 97 / 100, "mostly blank: {white} of {n} white");
    assert!(
        coloured > n / 200,
        "no curves or bars: {coloured} coloured pixels"
    );
    // Text was drawn (dark anti-aliased glyph pixels in the title strip).
    let dark_top = px[..(w * 40 * 3) as usize]
        .chunks(3)
        .filter(|p| p.iter().all(|&v| v < 80))
        .count();
    assert!(dark_top > 100, "title text: {dark_top} dark pixels");
}

/// An analytic plant that reports tensions: cable A goes slack between steps 400 and 800.
struct TensionPlant {
    inner: AnalyticPlant,
    steps: usize,
}

impl Plant for TensionPlant {
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
    fn step(&mut self, omega_c: &[f64; 3]) -> Result<(), PlantError> {
        self.steps += 1;
        self.inner.step(omega_c)
    }
    fn observe(&self) -> Observation {
        let mut o = self.inner.observe();
        let slack = (400..800).contains(&self.steps);
        o.tension = [if slack { 0.0 } else { 300.0 }, 150.0];
        o
    }
    fn scene(&self) -> Scene {
        let mut s = self.inner.scene();
        s.tension = self.observe().tension;
        s
    }
}

#[test]
fn tensions_are_logged_every_tick_and_slack_cables_are_events() {
    let c = crane();
    let m = c.analytic();
    let mut ctl = Controller::new(m, Gains::PAPER);
    let traj = SuiteTest::Waist
        .trajectory(0.02, &c.envelope, &c.limits)
        .unwrap();
    let inner = AnalyticPlant::new(m, c.geometry.points, traj.sample(0.0).theta, 1.0 / 2000.0);
    let mut plant = TensionPlant { inner, steps: 0 };
    let d = scratch("slack");
    let rrd = d.join("slack.rrd");
    let opts = RecordOptions {
        rrd: Some(rrd.clone()),
        ..RecordOptions::default()
    };
    let session = Session::open(&opts).unwrap().unwrap();
    let mut rec = session.recorder("waist", &c).unwrap();
    let run = fly(
        &mut plant,
        &mut ctl,
        &traj,
        &LoopOptions::default(),
        &mut rec,
    );
    rec.finish(Some(&run)).unwrap();
    session.close().unwrap();
    let r = &read_rrd(&rrd).unwrap()[0];
    let t = &r.entities["plots/tensions"];
    assert_eq!(t.rows, run.ticks.len());
    assert_eq!(t.scalars[0], vec![300.0, 150.0]);
    let ev = &r.entities["events"].texts;
    let slack = ev
        .iter()
        .position(|e| e.contains("cable A slack"))
        .expect("slack event");
    let taut = ev
        .iter()
        .position(|e| e.contains("cable A taut again"))
        .expect("taut event");
    assert!(slack < taut, "{ev:?}");
    assert!(!ev.iter().any(|e| e.contains("cable B slack")));
}

/// How often `f` of a tick changes from one tick to the next.
fn changes<T: PartialEq>(ticks: &[Tick], f: impl Fn(&Tick) -> T) -> usize {
    ticks.windows(2).filter(|w| f(&w[0]) != f(&w[1])).count()
}

/// The paths of a recording that are neither in [`ENTITY_PATHS`] nor Rerun's own properties.
fn visual_paths(r: &RecordingContents) -> BTreeSet<&str> {
    r.entities
        .keys()
        .map(String::as_str)
        .filter(|p| !ENTITY_PATHS.contains(p) && *p != "__properties")
        .collect()
}

/// What the recorder writes follows from the run alone: the same entities in every recording, and
/// per entity as many rows as the run's ticks, changes, scene rate and trail period imply (a check
/// that the recorder's layout stays what it was; measured on an all-joints run before its split
/// into modules: 1441 ticks, 109 scene frames, 13 trail rows, 18 events).
#[test]
fn every_entity_has_the_rows_that_its_run_implies() {
    let c = crane();
    let m = c.analytic();
    let mut ctl = Controller::new(m, Gains::PAPER);
    let traj = SuiteTest::All
        .trajectory(0.02, &c.envelope, &c.limits)
        .unwrap();
    let mut plant = AnalyticPlant::new(m, c.geometry.points, traj.sample(0.0).theta, 1.0 / 2000.0);
    let d = scratch("rows");
    let rrd = d.join("rows.rrd");
    let opts = RecordOptions {
        rrd: Some(rrd.clone()),
        ..RecordOptions::default()
    };
    let session = Session::open(&opts).unwrap().unwrap();
    let mut rec = session.recorder("all", &c).unwrap();
    let run = fly(
        &mut plant,
        &mut ctl,
        &traj,
        &LoopOptions::default(),
        &mut rec,
    );
    assert!(run.error.is_none());
    let summary = rec.finish(Some(&run)).unwrap();
    session.refused("refused", &c, "a test").unwrap();
    session.close().unwrap();

    let recs = read_rrd(&rrd).unwrap();
    assert_eq!(recs.len(), 2, "the run and the refusal");
    let is_refusal = |r: &&RecordingContents| {
        r.entities["events"]
            .texts
            .iter()
            .any(|t| t.contains("refused trajectory"))
    };
    let refusal = recs.iter().find(is_refusal).expect("the refusal");
    let r = recs.iter().find(|r| !is_refusal(r)).expect("the run");

    // The same entities in both: ENTITY_PATHS, Rerun's properties, and the URDF's visuals.
    let visuals = visual_paths(r);
    assert_eq!(visual_paths(refusal), visuals);
    assert!(r.entities.contains_key("__properties"));
    assert_eq!(refusal.entities.len(), r.entities.len());
    for p in &visuals {
        let mut parts = p.split('/');
        let (world, link, visual, kind) = (parts.next(), parts.next(), parts.next(), parts.next());
        assert_eq!(
            (world, visual, parts.next()),
            (Some("world"), Some("visual"), None),
            "{p}"
        );
        assert!(
            matches!(link, Some("base" | "kingpost" | "arm" | "forearm")),
            "{p}"
        );
        assert!(
            matches!(kind, Some("boxes" | "cylinders" | "spheres")),
            "{p}"
        );
        for rc in [r, refusal] {
            let e = &rc.entities[*p];
            assert_eq!((e.rows, e.static_rows), (0, 1), "{p} is one static row");
        }
    }

    // Static rows: the model document, one style per entity, and {G}'s axes and orientation.
    for rc in [r, refusal] {
        for p in ENTITY_PATHS {
            let want = match p {
                "world" => 2,
                "events" => 0,
                _ => 1,
            };
            assert_eq!(rc.entities[p].static_rows, want, "static rows of {p}");
        }
    }

    // The refusal holds one event and nothing else on the timeline.
    for p in ENTITY_PATHS {
        let want = usize::from(p == "events");
        assert_eq!(refusal.entities[p].rows, want, "refusal: rows of {p}");
    }

    // Per control tick (400 Hz): angles, errors, motor commands.
    let ticks = &run.ticks;
    let n = ticks.len();
    assert_eq!(summary.ticks, n);
    for p in ["plots/angles", "plots/errors", "plots/motors"] {
        assert_eq!(r.entities[p].rows, n, "{p}");
    }
    // No tensions from the analytic plant; configurations at the first tick, at every change, and
    // at the last tick (unless it is a change).
    assert_eq!(r.entities["plots/tensions"].rows, 0);
    let configs = changes(ticks, |t| (t.config_a, t.config_b));
    let last_changed = n >= 2 && {
        let (a, b) = (&ticks[n - 2], &ticks[n - 1]);
        (a.config_a, a.config_b) != (b.config_a, b.config_b)
    };
    assert_eq!(
        r.entities["plots/configs"].rows,
        1 + configs + usize::from(!last_changed)
    );

    // Bars: the first tick and every change of what they show.
    let plant_b = |t: &Tick| CableBConfig::from_contacts(t.contact[1], t.contact[2]);
    let bars = [
        ("bars/believed/cable_a", changes(ticks, |t| t.config_a)),
        ("bars/believed/cable_b", changes(ticks, |t| t.config_b)),
        ("bars/plant/cable_a", changes(ticks, |t| t.contact[0])),
        ("bars/plant/cable_b", changes(ticks, plant_b)),
    ];
    for (p, k) in bars {
        assert_eq!(r.entities[p].rows, 1 + k, "{p}");
    }

    // Events: the start, each believed switch, each pulley contact gained or lost, the end, and
    // the elbow spike at each believed b↔c switch (the analytic plant has no tensions, so no slack).
    let switches = bars[0].1 + bars[1].1;
    let contacts: usize = (0..3).map(|k| changes(ticks, |t| t.contact[k])).sum();
    let spikes = lsms_sim::report::spike_heights(ticks).len();
    assert!(spikes > 0, "the run crosses b↔c");
    let events = 1 + switches + contacts + 1 + spikes;
    assert_eq!(r.entities["events"].rows, events);
    assert_eq!(summary.events, events);

    // 3D frames at the scene rate: one at the first tick and one per scene period after it.
    let hz = RecordOptions::default().scene_hz;
    let dur = ticks[n - 1].t - ticks[0].t;
    let frames = summary.scene_frames;
    let expected = dur * hz + 1.0;
    assert!(
        (frames as f64 - expected).abs() <= 1.0,
        "{frames} frames in {dur} s at {hz} Hz"
    );
    for p in [
        "world/kingpost",
        "world/arm",
        "world/forearm",
        "world/cables",
        "world/pulleys",
        "world/points",
        "world/payload",
        "world/target",
    ] {
        assert_eq!(r.entities[p].rows, frames, "{p}: one row per scene frame");
    }
    // The trail: a point every 0.25 s (at the first scene frame after), logged from its second
    // point on.
    let trail = r.entities["world/trail"].rows;
    let (fast, slow) = (0.25, 0.25 + 1.0 / hz);
    assert!(
        (dur / slow).floor() as usize <= trail && trail <= (dur / fast).ceil() as usize,
        "{trail} trail rows in {dur} s"
    );
}

/// With a state estimator in the loop, the filter's own belief of the spreader configuration is a
/// third pair of bars beside the law's and the plant's: a row at the first tick and one at each
/// change.
#[test]
fn a_filtered_run_records_the_filters_configuration_bars() {
    use lsms_sim::estimation::{EstimationSpec, EstimatorKind};
    use lsms_sim::spec::{ReferenceSpec, RunSpec};
    let d = scratch("filter");
    let rrd = d.join("filter.rrd");
    let c = std::sync::Arc::new(crane());
    let spec = RunSpec::builder(
        std::sync::Arc::clone(&c),
        ReferenceSpec::Test {
            test: SuiteTest::Elbow,
            time_scale: 1.0,
        },
    )
    .estimation(EstimationSpec {
        kind: EstimatorKind::Hybrid,
        ..EstimationSpec::default()
    })
    .build()
    .unwrap();
    let opts = RecordOptions {
        rrd: Some(rrd.clone()),
        ..RecordOptions::default()
    };
    let session = Session::open(&opts).unwrap().expect("a session for --rrd");
    let mut rec = session.recorder("elbow", &c).unwrap();
    let mut law = spec.law();
    let flight = spec.fly(&mut *law, &mut rec).unwrap();
    rec.finish(Some(&flight.run)).unwrap();
    session.close().unwrap();
    let ticks = &flight.run.ticks;
    let configs: Vec<_> = ticks
        .iter()
        .map(|t| t.filter_config.expect("a filtered run"))
        .collect();
    let changes = |f: &dyn Fn(&(lsms_control::CableAConfig, CableBConfig)) -> u8| {
        1 + configs.windows(2).filter(|w| f(&w[0]) != f(&w[1])).count()
    };
    let (rows_a, rows_b) = (changes(&|c| c.0 as u8), changes(&|c| c.1 as u8));
    // The elbow test crosses b ↔ c both ways, and the filter follows.
    assert!(rows_b >= 3, "{rows_b} rows");
    let r = &read_rrd(&rrd).unwrap()[0];
    assert_eq!(r.entities["bars/filter/cable_a"].rows, rows_a);
    assert_eq!(r.entities["bars/filter/cable_b"].rows, rows_b);
    // Away from the switch surfaces (farther than the IMM's 5° band from θ1*, θ2*, θ2** at θ̂) the
    // filter believes what the law does at θ̂; inside the bands it may hedge.
    let tr = c.analytic().tr;
    let band = 5f64.to_radians();
    let far = |t: &&Tick| {
        (t.theta_hat[1] - tr.theta1_star).abs() > band
            && (t.theta_hat[2] - tr.theta2_star).abs() > band
            && (t.theta_hat[2] - tr.theta2_star2).abs() > band
    };
    let away: Vec<&Tick> = ticks.iter().filter(far).collect();
    let agrees = |t: &Tick| t.filter_config == Some((t.config_a, t.config_b));
    let same_away = away.iter().filter(|t| agrees(t)).count();
    let same = ticks.iter().filter(|t| agrees(t)).count();
    eprintln!(
        "hybrid on the elbow test: {rows_a} and {rows_b} rows of the filter's bars A and B; it agrees with the law's belief on {same} of {} ticks, and on {same_away} of the {} away from the switch bands",
        ticks.len(),
        away.len()
    );
    assert!(
        away.len() > ticks.len() / 4,
        "{} ticks away from the bands",
        away.len()
    );
    assert_eq!(same_away, away.len());
    std::fs::remove_dir_all(&d).unwrap();
}
