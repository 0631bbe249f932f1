//! Sinks ([`Session`]) and the per-run [`Recorder`] that logs a closed-loop run to Rerun.

use crate::visuals::{f3, q4, shapes, ShapeKind, CARRIERS};
use lsms_control::geometry::forward_kinematics;
use lsms_control::trajectory::JOINT_NAMES;
use lsms_control::{CableBConfig, CranePoints, Vec3};
use lsms_twin::runner::{Observer, Plant, Run, Scene, Tick};
use lsms_twin::urdf::POINTS;
use lsms_twin::CraneModel;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, Horizontal, Spatial3DView, StateTimelineView, Tabs,
    TextDocumentView, TextLogView, TimeSeriesView, Vertical,
};
use rerun::sink::{FileSink, GrpcSink, LogSink, SinkFlushError};
use rerun::{
    Boxes3D, Color, Cylinders3D, Ellipsoids3D, FillMode, LineStrips3D, Points3D, Quaternion,
    RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines, StateChange, StateConfiguration,
    TextDocument, TextLog, TimeColumn, Transform3D, TransformAxes3D, ViewCoordinates,
};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Name of the timeline every temporal row is logged on (seconds of simulated time).
pub const SIM_TIME: &str = "sim_time";

/// A cable whose tension falls below this (N) is reported slack in the event log.
pub const SLACK_TENSION_N: f64 = 1.0;

/// Most control ticks buffered before scalars and 3D frames are sent as columnar chunks.
const SCALAR_BATCH: usize = 4000;

/// Wall time after which buffered rows are sent anyway, so that a live viewer keeps up.
const FLUSH_WALL: Duration = Duration::from_millis(100);

/// Simulated seconds between two points of the end effector's trail.
const TRAIL_PERIOD: f64 = 0.25;

/// Most points the trail keeps (the last 30 s).
const TRAIL_MAX: usize = 120;

/// The entity paths a [`Recorder`] logs, besides the URDF's visuals under `world/<link>/visual/…`.
pub const ENTITY_PATHS: [&str; 21] = [
    "model",
    "world",
    "world/kingpost",
    "world/arm",
    "world/forearm",
    "world/cables",
    "world/pulleys",
    "world/points",
    "world/payload",
    "world/target",
    "world/trail",
    "plots/angles",
    "plots/errors",
    "plots/motors",
    "plots/tensions",
    "plots/configs",
    "bars/believed/cable_a",
    "bars/believed/cable_b",
    "bars/plant/cable_a",
    "bars/plant/cable_b",
    "events",
];

/// An error while opening, writing or reading a recording.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordError(pub String);

impl fmt::Display for RecordError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RecordError {}

macro_rules! record_error_from {
    ($($t:ty),*) => {$(
        impl From<$t> for RecordError {
            fn from(e: $t) -> Self {
                RecordError(e.to_string())
            }
        }
    )*};
}
record_error_from!(
    rerun::RecordingStreamError,
    rerun::SerializationError,
    rerun::sink::FileSinkError,
    std::io::Error
);

/// Where a run is recorded: any of an `.rrd` file, a spawned viewer, a running viewer.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordOptions {
    /// Write the recording to this `.rrd` file.
    pub rrd: Option<PathBuf>,
    /// Start a Rerun viewer (if one is installed) and stream to it.
    pub spawn: bool,
    /// Stream to a running viewer at this address (`host:port` or a `rerun+http://…/proxy` URL).
    pub connect: Option<String>,
    /// Rate of the 3D scene (Hz, at most 60); scalars are logged at every control tick.
    pub scene_hz: f64,
}

impl Default for RecordOptions {
    fn default() -> Self {
        RecordOptions {
            rrd: None,
            spawn: false,
            connect: None,
            scene_hz: 30.0,
        }
    }
}

impl RecordOptions {
    /// Whether any sink is asked for.
    pub fn is_on(&self) -> bool {
        self.rrd.is_some() || self.spawn || self.connect.is_some()
    }
}

/// A file sink shared by the recordings of one session (one `.rrd` holds several recordings).
struct SharedFile(Arc<FileSink>);

impl LogSink for SharedFile {
    fn send(&self, msg: rerun::log::LogMsg) {
        self.0.send(msg);
    }
    fn flush_blocking(&self, timeout: Duration) -> Result<(), SinkFlushError> {
        LogSink::flush_blocking(&*self.0, timeout)
    }
    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}

/// The open sinks of one command: every run of it becomes one recording in them.
pub struct Session {
    file: Option<Arc<FileSink>>,
    path: Option<PathBuf>,
    grpc: Option<String>,
    scene_hz: f64,
}

fn on_path(exe: &str) -> bool {
    std::env::var_os("PATH").is_some_and(|p| {
        std::env::split_paths(&p).any(|d| {
            let f = d.join(exe);
            f.is_file()
        })
    })
}

fn proxy_url(addr: &str) -> String {
    if addr.contains("://") {
        addr.to_string()
    } else {
        format!("rerun+http://{addr}/proxy")
    }
}

impl Session {
    /// Open the sinks of `opts`; `None` when nothing is to be recorded. A `--spawn` without an
    /// installed viewer prints one line on stderr and records to the other sinks only.
    pub fn open(opts: &RecordOptions) -> Result<Option<Session>, RecordError> {
        if !opts.is_on() {
            return Ok(None);
        }
        if !(opts.scene_hz.is_finite() && opts.scene_hz > 0.0 && opts.scene_hz <= 60.0) {
            return Err(RecordError(format!(
                "scene rate {} Hz must be in (0, 60]",
                opts.scene_hz
            )));
        }
        let mut grpc = opts.connect.as_deref().map(proxy_url);
        if let Some(url) = &grpc {
            url.parse::<rerun::external::re_uri::ProxyUri>()
                .map_err(|e| RecordError(format!("--connect {url}: {e}")))?;
        }
        let file = match &opts.rrd {
            Some(p) => {
                if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir)
                        .map_err(|e| RecordError(format!("{}: {e}", dir.display())))?;
                }
                Some(Arc::new(
                    FileSink::new(p.clone())
                        .map_err(|e| RecordError(format!("{}: {e}", p.display())))?,
                ))
            }
            None => None,
        };
        if opts.spawn {
            if on_path("rerun") {
                let spawned = rerun::spawn(&rerun::SpawnOptions::default())
                    .map_err(|e| RecordError(format!("--spawn: {e}")))?;
                if grpc.is_none() {
                    grpc = Some(format!("rerun+http://127.0.0.1:{}/proxy", spawned.port));
                }
            } else {
                eprintln!(
                    "--spawn: no Rerun viewer (`rerun`) on PATH; install one with `cargo install rerun-cli --locked` or `pip install rerun-sdk`; not spawning"
                );
            }
        }
        if file.is_none() && grpc.is_none() {
            return Ok(None);
        }
        Ok(Some(Session {
            file,
            path: opts.rrd.clone(),
            grpc,
            scene_hz: opts.scene_hz,
        }))
    }

    /// The `.rrd` path of this session, if it writes one.
    pub fn rrd_path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// A recorder for one run called `name` of `model` (the plant's URDF model), as a new recording.
    pub fn recorder(&self, name: &str, model: &CraneModel) -> Result<Recorder, RecordError> {
        let mut sinks: Vec<Box<dyn LogSink>> = Vec::new();
        if let Some(f) = &self.file {
            sinks.push(Box::new(SharedFile(f.clone())));
        }
        if let Some(url) = &self.grpc {
            let uri: rerun::external::re_uri::ProxyUri = url
                .parse()
                .map_err(|e| RecordError(format!("--connect {url}: {e}")))?;
            sinks.push(Box::new(GrpcSink::new(uri)));
        }
        let rec = RecordingStreamBuilder::new("lsms")
            .recording_name(name)
            .enabled(true)
            .set_sinks(sinks)?;
        Recorder::new(rec, model, self.scene_hz)
    }

    /// Log a refused trajectory (or any error before a run starts) as its own short recording.
    pub fn refused(&self, name: &str, model: &CraneModel, why: &str) -> Result<(), RecordError> {
        let mut r = self.recorder(name, model)?;
        r.event(
            0.0,
            TextLog::new(format!("refused trajectory: {why}")).with_level("ERROR"),
        )?;
        r.finish(None).map(|_| ())
    }

    /// Flush everything and write the file's footer (recorders must have finished).
    pub fn close(self) -> Result<(), RecordError> {
        if let Some(f) = self.file {
            LogSink::flush_blocking(&*f, Duration::from_secs(60))
                .map_err(|e| RecordError(format!("flushing the .rrd: {e}")))?;
            drop(f);
        }
        Ok(())
    }
}

/// The layout a recording opens with: the 3D scene and the event log on the left; angles, errors,
/// motor commands, tensions and the configuration bars on the right (Figs. 5–8 a–c).
pub fn blueprint() -> Blueprint {
    let left = Vertical::new([
        Spatial3DView::new("LSMS-L35 ({G}: north-east-down)")
            .with_origin("world")
            .into(),
        Tabs::new([
            TextLogView::new("events").with_origin("events").into(),
            TextDocumentView::new("model").with_origin("model").into(),
        ])
        .into(),
    ])
    .with_row_shares([3.0, 1.0]);
    let right = Vertical::new([
        TimeSeriesView::new("(a) joint angles θ, θ_d [deg]")
            .with_origin("plots/angles")
            .into(),
        TimeSeriesView::new("(b) errors e = θ − θ_d [deg]")
            .with_origin("plots/errors")
            .into(),
        TimeSeriesView::new("(c) motor commands ω_c, speeds ω [rad/s]")
            .with_origin("plots/motors")
            .into(),
        Tabs::new([
            TimeSeriesView::new("cable tensions [N]")
                .with_origin("plots/tensions")
                .into(),
            TimeSeriesView::new("configurations (0=a 1=b 2=c)")
                .with_origin("plots/configs")
                .into(),
        ])
        .into(),
        StateTimelineView::new("spreader configurations (believed / plant)")
            .with_origin("bars")
            .into(),
    ])
    .with_row_shares([1.0, 1.0, 1.0, 0.8, 0.6]);
    use rerun::blueprint::components::{PanelState, PlayState};
    use rerun::blueprint::{BlueprintPanel, SelectionPanel, TimePanel};
    Blueprint::new(Horizontal::new([left.into(), right.into()]).with_column_shares([1.0, 1.1]))
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::from_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::from_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_timeline(SIM_TIME)
                .with_play_state(PlayState::Following),
        )
}

/// What a finished [`Recorder`] wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecorderSummary {
    /// Control ticks logged as scalar rows.
    pub ticks: usize,
    /// 3D scene frames logged.
    pub scene_frames: usize,
    /// Text log entries.
    pub events: usize,
}

#[derive(Default)]
struct Buffers {
    t: Vec<f64>,
    angles: Vec<f64>,
    errors: Vec<f64>,
    motors: Vec<f64>,
    tension_t: Vec<f64>,
    tensions: Vec<f64>,
    config_t: Vec<f64>,
    configs: Vec<f64>,
}

impl Buffers {
    fn with_capacity(n: usize) -> Self {
        Buffers {
            t: Vec::with_capacity(n),
            angles: Vec::with_capacity(6 * n),
            errors: Vec::with_capacity(3 * n),
            motors: Vec::with_capacity(6 * n),
            tension_t: Vec::with_capacity(n),
            tensions: Vec::with_capacity(2 * n),
            config_t: Vec::new(),
            configs: Vec::new(),
        }
    }
}

/// 3D frames buffered until the next columnar send.
#[derive(Default)]
struct Frames {
    t: Vec<f64>,
    translation: [Vec<[f32; 3]>; 3],
    rotation: [Vec<Quaternion>; 3],
    strips: Vec<Vec<[f32; 3]>>,
    strip_colours: Vec<Color>,
    strip_labels: Vec<String>,
    pulleys: Vec<[f32; 3]>,
    pulley_labels: Vec<String>,
    pulley_counts: Vec<usize>,
    named: Vec<[f32; 3]>,
    payload: Vec<[f32; 3]>,
    target: Vec<[f32; 3]>,
}

/// Records one run: an [`Observer`] that logs every control tick's scalars, the 3D scene at the
/// scene rate, and events; flushes on [`Recorder::finish`] or when dropped.
pub struct Recorder {
    rec: RecordingStream,
    points: CranePoints,
    scene_period: f64,
    next_scene: f64,
    next_trail: f64,
    trail: Vec<[f32; 3]>,
    buf: Buffers,
    frames: Frames,
    last_flush: Instant,
    prev: Option<Tick>,
    slack: [bool; 2],
    tension_ref: f64,
    summary: RecorderSummary,
    error: Option<RecordError>,
    closed: bool,
}

fn deg(x: f64) -> f64 {
    x.to_degrees()
}

fn b_index(c: CableBConfig) -> f64 {
    match c {
        CableBConfig::A => 0.0,
        CableBConfig::B => 1.0,
        CableBConfig::C => 2.0,
    }
}

fn plant_b(contact: &[bool; 3]) -> String {
    CableBConfig::from_contacts(contact[1], contact[2])
        .map(|b| b.letter().to_string())
        .unwrap_or_else(|| "?".into())
}

fn plant_a(contact: &[bool; 3]) -> String {
    if contact[0] { "b" } else { "a" }.to_string()
}

/// Colour of a cable at tension `t` against the scale `t_ref`: blue (slack) to yellow to red.
fn tension_colour(t: f64, t_ref: f64) -> Color {
    if !t.is_finite() {
        return Color::from_rgb(220, 40, 40);
    }
    let s = (t / t_ref).clamp(0.0, 1.0) as f32;
    let lerp = |a: [f32; 3], b: [f32; 3], u: f32| {
        [
            a[0] + (b[0] - a[0]) * u,
            a[1] + (b[1] - a[1]) * u,
            a[2] + (b[2] - a[2]) * u,
        ]
    };
    let c = if s < 0.5 {
        lerp([40.0, 90.0, 255.0], [250.0, 220.0, 40.0], s * 2.0)
    } else {
        lerp([250.0, 220.0, 40.0], [230.0, 30.0, 30.0], (s - 0.5) * 2.0)
    };
    Color::from_rgb(c[0] as u8, c[1] as u8, c[2] as u8)
}

const JOINT_COLOURS: [u32; 3] = [0x1f77b4ff, 0xd62728ff, 0x2ca02cff];
const DESIRED_COLOURS: [u32; 3] = [0x9ecae1ff, 0xff9896ff, 0x98df8aff];

fn model_markdown(model: &CraneModel) -> String {
    let mut s = format!(
        "# {}\n\nURDF robot `{}`{}.\n\n**Frames:** base = {{G}} (north-east-down), kingpost = {{0}}, arm = {{1}}, forearm = {{2}}.\n\n**Joints:** {}.\n\n**Points:** ",
        model.name,
        model.robot.name,
        model
            .source
            .as_ref()
            .map(|p| format!(" from `{}`", p.display()))
            .unwrap_or_default(),
        JOINT_NAMES.join(", ")
    );
    let pts: Vec<String> = POINTS
        .iter()
        .map(|p| format!("{p} ({})", lsms_twin::urdf::carrier_of(*p)))
        .collect();
    s.push_str(&pts.join(", "));
    s.push_str("\n\n**Cables:**\n");
    for c in &model.cables {
        let pulleys: Vec<String> = c.pulleys.iter().map(|p| p.point.to_string()).collect();
        s.push_str(&format!(
            "- {}: spool {} → pulleys {} → attached at {}\n",
            c.name,
            c.spool,
            pulleys.join(", "),
            c.attach
        ));
    }
    s
}

fn point_in_g(sc: &Scene, points: &CranePoints, p: char) -> Vec3 {
    let local = lsms_twin::urdf::point_of(points, p);
    let link = match lsms_twin::urdf::carrier_of(p) {
        "kingpost" => 0,
        "arm" => 1,
        _ => 2,
    };
    let v = sc.link_poses[link] * nalgebra::Point3::from(local);
    v.coords
}

impl Recorder {
    /// A recorder on an open stream; logs the static data (model, visuals, styles) and the blueprint.
    pub fn new(
        rec: RecordingStream,
        model: &CraneModel,
        scene_hz: f64,
    ) -> Result<Recorder, RecordError> {
        rec.set_log_time_enabled(false);
        rec.set_log_tick_enabled(false);
        blueprint().send(
            &rec,
            BlueprintActivation {
                make_active: true,
                make_default: true,
            },
        )?;
        rec.log_static("model", &TextDocument::from_markdown(model_markdown(model)))?;
        rec.log_static("world", &ViewCoordinates::FRD())?;
        rec.log_static("world", &TransformAxes3D::new(0.3))?;
        for l in &CARRIERS[1..] {
            rec.log_static(format!("world/{l}"), &TransformAxes3D::new(0.15))?;
        }
        let all = shapes(model);
        for (ci, carrier) in CARRIERS.iter().enumerate() {
            let mine: Vec<_> = all
                .iter()
                .filter(|(c, _)| *c == ci)
                .map(|(_, s)| s)
                .collect();
            let boxes: Vec<_> = mine
                .iter()
                .filter_map(|s| match s.kind {
                    ShapeKind::Box(size) => Some((s, size)),
                    _ => None,
                })
                .collect();
            if !boxes.is_empty() {
                rec.log_static(
                    format!("world/{carrier}/visual/boxes"),
                    &Boxes3D::from_centers_and_half_sizes(
                        boxes.iter().map(|(s, _)| f3(&s.pose.translation.vector)),
                        boxes.iter().map(|(_, z)| {
                            [z[0] as f32 / 2.0, z[1] as f32 / 2.0, z[2] as f32 / 2.0]
                        }),
                    )
                    .with_quaternions(
                        boxes
                            .iter()
                            .map(|(s, _)| Quaternion::from_xyzw(q4(&s.pose.rotation))),
                    )
                    .with_colors(boxes.iter().map(|(s, _)| {
                        Color::from_unmultiplied_rgba(s.rgba[0], s.rgba[1], s.rgba[2], s.rgba[3])
                    }))
                    .with_fill_mode(FillMode::Solid),
                )?;
            }
            let cyl: Vec<_> = mine
                .iter()
                .filter_map(|s| match s.kind {
                    ShapeKind::Cylinder { radius, length } => Some((s, radius, length)),
                    _ => None,
                })
                .collect();
            if !cyl.is_empty() {
                rec.log_static(
                    format!("world/{carrier}/visual/cylinders"),
                    &Cylinders3D::from_lengths_and_radii(
                        cyl.iter().map(|c| c.2 as f32),
                        cyl.iter().map(|c| c.1 as f32),
                    )
                    .with_centers(cyl.iter().map(|c| f3(&c.0.pose.translation.vector)))
                    .with_quaternions(
                        cyl.iter()
                            .map(|c| Quaternion::from_xyzw(q4(&c.0.pose.rotation))),
                    )
                    .with_colors(cyl.iter().map(|c| {
                        Color::from_unmultiplied_rgba(
                            c.0.rgba[0],
                            c.0.rgba[1],
                            c.0.rgba[2],
                            c.0.rgba[3],
                        )
                    }))
                    .with_fill_mode(FillMode::Solid),
                )?;
            }
            let sph: Vec<_> = mine
                .iter()
                .filter_map(|s| match s.kind {
                    ShapeKind::Sphere(r) => Some((s, r)),
                    _ => None,
                })
                .collect();
            if !sph.is_empty() {
                rec.log_static(
                    format!("world/{carrier}/visual/spheres"),
                    &Ellipsoids3D::from_centers_and_radii(
                        sph.iter().map(|s| f3(&s.0.pose.translation.vector)),
                        sph.iter().map(|s| s.1 as f32),
                    )
                    .with_colors(sph.iter().map(|s| {
                        Color::from_unmultiplied_rgba(
                            s.0.rgba[0],
                            s.0.rgba[1],
                            s.0.rgba[2],
                            s.0.rgba[3],
                        )
                    }))
                    .with_fill_mode(FillMode::Solid),
                )?;
            }
        }
        let names = |pre: &str| JOINT_NAMES.map(|j| format!("{pre}{j}"));
        let [a0, a1, a2] = names("θ ");
        let [d0, d1, d2] = names("θ_d ");
        rec.log_static(
            "plots/angles",
            &SeriesLines::new()
                .with_names([a0, a1, a2, d0, d1, d2])
                .with_colors(JOINT_COLOURS.iter().chain(DESIRED_COLOURS.iter()).copied())
                .with_widths([2.0f32, 2.0, 2.0, 1.5, 1.5, 1.5]),
        )?;
        rec.log_static(
            "plots/errors",
            &SeriesLines::new()
                .with_names(names("e "))
                .with_colors(JOINT_COLOURS),
        )?;
        rec.log_static(
            "plots/motors",
            &SeriesLines::new()
                .with_names(["ω_c waist", "ω_c A", "ω_c B", "ω waist", "ω A", "ω B"])
                .with_colors(JOINT_COLOURS.iter().chain(DESIRED_COLOURS.iter()).copied()),
        )?;
        rec.log_static(
            "plots/tensions",
            &SeriesLines::new()
                .with_names(["T_A", "T_B"])
                .with_colors([0xd62728ffu32, 0x2ca02cff]),
        )?;
        rec.log_static(
            "plots/configs",
            &SeriesLines::new()
                .with_names(["cable A", "cable B"])
                .with_colors([0xd62728ffu32, 0x2ca02cff])
                .with_interpolation_mode(rerun::components::InterpolationMode::StepAfter),
        )?;
        for who in ["believed", "plant"] {
            for cable in ["cable_a", "cable_b"] {
                rec.log_static(
                    format!("bars/{who}/{cable}"),
                    &StateConfiguration::new()
                        .with_values(["a", "b", "c", "?"])
                        .with_labels(["(a)", "(b)", "(c)", "?"])
                        .with_colors([0x4c9be8ffu32, 0xf2a93bff, 0x6cc26cff, 0x999999ff]),
                )?;
            }
        }
        rec.log_static(
            "world/cables",
            &LineStrips3D::update_fields().with_radii([0.006f32]),
        )?;
        rec.log_static(
            "world/pulleys",
            &Points3D::update_fields()
                .with_radii([0.035f32])
                .with_colors([Color::from_rgb(40, 220, 90)])
                .with_show_labels(false),
        )?;
        rec.log_static(
            "world/points",
            &Points3D::update_fields()
                .with_radii([0.012f32])
                .with_colors([Color::from_rgb(30, 200, 60)])
                .with_labels(POINTS.iter().map(|p| p.to_string())),
        )?;
        rec.log_static(
            "world/payload",
            &Ellipsoids3D::update_fields()
                .with_half_sizes([[0.06f32, 0.06, 0.06]])
                .with_colors([Color::from_rgb(230, 160, 40)])
                .with_fill_mode(FillMode::Solid),
        )?;
        rec.log_static(
            "world/target",
            &Points3D::update_fields()
                .with_radii([0.03f32])
                .with_colors([Color::from_rgb(220, 40, 220)])
                .with_labels(["K_d"]),
        )?;
        rec.log_static(
            "world/trail",
            &LineStrips3D::update_fields()
                .with_colors([Color::from_rgb(255, 140, 0)])
                .with_radii([0.004f32]),
        )?;
        Ok(Recorder {
            rec,
            points: model.geometry.points,
            scene_period: 1.0 / scene_hz,
            next_scene: f64::NEG_INFINITY,
            next_trail: f64::NEG_INFINITY,
            trail: Vec::new(),
            buf: Buffers::with_capacity(SCALAR_BATCH),
            frames: Frames::default(),
            last_flush: Instant::now(),
            prev: None,
            slack: [false; 2],
            tension_ref: 100.0,
            summary: RecorderSummary {
                ticks: 0,
                scene_frames: 0,
                events: 0,
            },
            error: None,
            closed: false,
        })
    }

    /// The underlying stream (to log extra data).
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Log a text entry on the `events` log at simulated time `t` (s).
    pub fn event(&mut self, t: f64, entry: TextLog) -> Result<(), RecordError> {
        self.rec.set_duration_secs(SIM_TIME, t.max(0.0));
        self.rec.log("events", &entry)?;
        self.summary.events += 1;
        Ok(())
    }

    fn info(&mut self, t: f64, text: String, level: &str) -> Result<(), RecordError> {
        self.event(t, TextLog::new(text).with_level(level))
    }

    fn state(&mut self, t: f64, path: &str, v: String) -> Result<(), RecordError> {
        self.rec.set_duration_secs(SIM_TIME, t.max(0.0));
        self.rec.log(path, &StateChange::new().with_state([v]))?;
        Ok(())
    }

    fn events(&mut self, tick: &Tick) -> Result<(), RecordError> {
        let t = tick.t;
        let th = [deg(tick.theta[1]), deg(tick.theta[2])];
        match self.prev {
            None => {
                self.state(
                    t,
                    "bars/believed/cable_a",
                    tick.config_a.letter().to_string(),
                )?;
                self.state(
                    t,
                    "bars/believed/cable_b",
                    tick.config_b.letter().to_string(),
                )?;
                self.state(t, "bars/plant/cable_a", plant_a(&tick.contact))?;
                self.state(t, "bars/plant/cable_b", plant_b(&tick.contact))?;
                self.info(
                    t,
                    format!(
                        "start: controller believes cable A ({}), cable B ({}); plant A ({}), B ({})",
                        tick.config_a.letter(),
                        tick.config_b.letter(),
                        plant_a(&tick.contact),
                        plant_b(&tick.contact)
                    ),
                    "INFO",
                )?;
            }
            Some(p) => {
                if p.config_a != tick.config_a {
                    self.state(
                        t,
                        "bars/believed/cable_a",
                        tick.config_a.letter().to_string(),
                    )?;
                    self.info(
                        t,
                        format!(
                            "switch believed: cable A ({}) -> ({}) at θ1 = {:.3}°",
                            p.config_a.letter(),
                            tick.config_a.letter(),
                            th[0]
                        ),
                        "INFO",
                    )?;
                }
                if p.config_b != tick.config_b {
                    self.state(
                        t,
                        "bars/believed/cable_b",
                        tick.config_b.letter().to_string(),
                    )?;
                    self.info(
                        t,
                        format!(
                            "switch believed: cable B ({}) -> ({}) at θ2 = {:.3}°",
                            p.config_b.letter(),
                            tick.config_b.letter(),
                            th[1]
                        ),
                        "INFO",
                    )?;
                }
                const PULLEYS: [(char, char); 3] = [('A', 'D'), ('B', 'H'), ('B', 'I')];
                for (k, (cable, pulley)) in PULLEYS.iter().enumerate() {
                    if p.contact[k] != tick.contact[k] {
                        let what = if tick.contact[k] { "gained" } else { "lost" };
                        self.info(
                            t,
                            format!(
                                "plant: cable {cable} {what} contact with pulley {pulley} (θ1 = {:.3}°, θ2 = {:.3}°)",
                                th[0], th[1]
                            ),
                            "DEBUG",
                        )?;
                    }
                }
                if plant_a(&p.contact) != plant_a(&tick.contact) {
                    self.state(t, "bars/plant/cable_a", plant_a(&tick.contact))?;
                }
                if plant_b(&p.contact) != plant_b(&tick.contact) {
                    self.state(t, "bars/plant/cable_b", plant_b(&tick.contact))?;
                }
            }
        }
        for c in 0..2 {
            let tn = tick.tension[c];
            if !tn.is_finite() {
                continue;
            }
            let name = ['A', 'B'][c];
            if !self.slack[c] && tn < SLACK_TENSION_N {
                self.slack[c] = true;
                self.info(t, format!("cable {name} slack: T = {tn:.2} N"), "WARN")?;
            } else if self.slack[c] && tn >= 2.0 * SLACK_TENSION_N {
                self.slack[c] = false;
                self.info(t, format!("cable {name} taut again: T = {tn:.2} N"), "INFO")?;
            }
        }
        Ok(())
    }

    /// Buffer the scalars of a tick. Tensions only when the plant reports them; configurations
    /// (step signals) at the first tick, at every change, and at the last tick.
    fn push(&mut self, tick: &Tick) {
        let b = &mut self.buf;
        b.t.push(tick.t);
        b.angles.extend(tick.theta.iter().map(|x| deg(*x)));
        b.angles.extend(tick.theta_d.iter().map(|x| deg(*x)));
        b.errors.extend(tick.e.iter().map(|x| deg(*x)));
        b.motors.extend_from_slice(&tick.omega_c);
        b.motors.extend_from_slice(&tick.omega);
        if tick.tension.iter().any(|x| x.is_finite()) {
            b.tension_t.push(tick.t);
            b.tensions.extend_from_slice(&tick.tension);
        }
        let changed = self
            .prev
            .is_none_or(|p| p.config_a != tick.config_a || p.config_b != tick.config_b);
        if changed {
            Self::push_config(b, tick);
        }
    }

    fn push_config(b: &mut Buffers, tick: &Tick) {
        b.config_t.push(tick.t);
        b.configs.push(match tick.config_a.letter() {
            'a' => 0.0,
            _ => 1.0,
        });
        b.configs.push(b_index(tick.config_b));
    }

    fn flush_scalars(&mut self) -> Result<(), RecordError> {
        let n = self.buf.t.len();
        let rec = &self.rec;
        let send = |path: &str,
                    t: &mut Vec<f64>,
                    v: &mut Vec<f64>,
                    width: usize|
         -> Result<(), RecordError> {
            let m = t.len();
            if m == 0 {
                return Ok(());
            }
            let time = TimeColumn::new_duration_secs(SIM_TIME, t.drain(..));
            let cols = Scalars::new(v.drain(..)).columns(std::iter::repeat_n(width, m))?;
            rec.send_columns(path, [time], cols)?;
            Ok(())
        };
        let b = &mut self.buf;
        let mut t = b.t.clone();
        send("plots/angles", &mut t, &mut b.angles, 6)?;
        let mut t = b.t.clone();
        send("plots/errors", &mut t, &mut b.errors, 3)?;
        send("plots/motors", &mut b.t, &mut b.motors, 6)?;
        send("plots/tensions", &mut b.tension_t, &mut b.tensions, 2)?;
        send("plots/configs", &mut b.config_t, &mut b.configs, 2)?;
        self.summary.ticks += n;
        Ok(())
    }

    /// Buffer one 3D frame (sent as columns with the scalars).
    fn push_scene(&mut self, tick: &Tick, sc: &Scene) -> Result<(), RecordError> {
        let f = &mut self.frames;
        f.t.push(tick.t);
        for i in 0..3 {
            let p = &sc.link_poses[i];
            f.translation[i].push(f3(&p.translation.vector));
            f.rotation[i].push(Quaternion::from_xyzw(q4(&p.rotation)));
        }
        for c in 0..2 {
            if sc.tension[c].is_finite() {
                self.tension_ref = self.tension_ref.max(sc.tension[c]);
            }
        }
        for c in 0..2 {
            let name = ['A', 'B'][c];
            f.strips
                .push(sc.path[c][..sc.n_path[c]].iter().map(f3).collect());
            f.strip_colours
                .push(tension_colour(sc.tension[c], self.tension_ref));
            f.strip_labels.push(if sc.tension[c].is_finite() {
                format!("{name} {:.0} N", sc.tension[c])
            } else {
                format!("cable {name}")
            });
        }
        let mut n = 0;
        for (p, on) in ['D', 'F', 'H', 'I'].into_iter().zip(sc.pulley_contact) {
            if on {
                f.pulleys.push(f3(&point_in_g(sc, &self.points, p)));
                f.pulley_labels.push(format!("{p} carries"));
                n += 1;
            }
        }
        f.pulley_counts.push(n);
        for p in POINTS {
            f.named.push(f3(&point_in_g(sc, &self.points, p)));
        }
        f.payload.push(f3(&sc.k));
        f.target
            .push(f3(&forward_kinematics(&self.points, &tick.theta_d).k));
        if tick.t >= self.next_trail {
            self.next_trail = tick.t + TRAIL_PERIOD;
            if self.trail.len() >= TRAIL_MAX {
                self.trail.drain(..TRAIL_MAX / 4);
            }
            self.trail.push(f3(&sc.k));
            if self.trail.len() >= 2 {
                self.rec.set_duration_secs(SIM_TIME, tick.t.max(0.0));
                self.rec
                    .log("world/trail", &LineStrips3D::new([self.trail.clone()]))?;
            }
        }
        self.summary.scene_frames += 1;
        Ok(())
    }

    fn flush_scene(&mut self) -> Result<(), RecordError> {
        let n = self.frames.t.len();
        if n == 0 {
            return Ok(());
        }
        let f = std::mem::take(&mut self.frames);
        let time = TimeColumn::new_duration_secs(SIM_TIME, f.t);
        let rec = &self.rec;
        let [t0, t1, t2] = f.translation;
        let [r0, r1, r2] = f.rotation;
        for (link, (tr, rot)) in CARRIERS[1..].iter().zip([(t0, r0), (t1, r1), (t2, r2)]) {
            rec.send_columns(
                format!("world/{link}"),
                [time.clone()],
                Transform3D::update_fields()
                    .with_many_translation(tr)
                    .with_many_quaternion(rot)
                    .columns_of_unit_batches()?,
            )?;
        }
        rec.send_columns(
            "world/cables",
            [time.clone()],
            LineStrips3D::update_fields()
                .with_strips(f.strips)
                .with_colors(f.strip_colours)
                .with_labels(f.strip_labels)
                .columns(std::iter::repeat_n(2, n))?,
        )?;
        rec.send_columns(
            "world/pulleys",
            [time.clone()],
            Points3D::update_fields()
                .with_positions(f.pulleys)
                .with_labels(f.pulley_labels)
                .columns(f.pulley_counts)?,
        )?;
        rec.send_columns(
            "world/points",
            [time.clone()],
            Points3D::update_fields()
                .with_positions(f.named)
                .columns(std::iter::repeat_n(POINTS.len(), n))?,
        )?;
        rec.send_columns(
            "world/payload",
            [time.clone()],
            Ellipsoids3D::update_fields()
                .with_centers(f.payload)
                .columns_of_unit_batches()?,
        )?;
        rec.send_columns(
            "world/target",
            [time],
            Points3D::update_fields()
                .with_positions(f.target)
                .columns_of_unit_batches()?,
        )?;
        Ok(())
    }

    fn try_tick(&mut self, tick: &Tick, plant: &dyn Plant) -> Result<(), RecordError> {
        self.events(tick)?;
        self.push(tick);
        if tick.t >= self.next_scene {
            self.next_scene = if self.next_scene.is_finite() {
                (self.next_scene + self.scene_period).max(tick.t)
            } else {
                tick.t + self.scene_period
            };
            let sc = plant.scene();
            self.push_scene(tick, &sc)?;
        }
        self.prev = Some(*tick);
        let n = self.buf.t.len();
        if n >= SCALAR_BATCH || (n & 63 == 0 && self.last_flush.elapsed() >= FLUSH_WALL) {
            self.flush_scalars()?;
            self.flush_scene()?;
            self.last_flush = Instant::now();
        }
        Ok(())
    }

    fn close(&mut self) -> Result<(), RecordError> {
        if self.closed {
            return Ok(());
        }
        self.closed = true;
        if let Some(last) = self.prev {
            if self.buf.config_t.last() != Some(&last.t) {
                Self::push_config(&mut self.buf, &last);
            }
        }
        self.flush_scalars()?;
        self.flush_scene()?;
        self.rec
            .flush_blocking()
            .map_err(|e| RecordError(format!("flushing the recording: {e}")))?;
        Ok(())
    }

    /// Finish the recording: log the run's stopping error (if any), flush, and say what was written.
    /// The first logging error of the run, if there was one, is returned here.
    pub fn finish(mut self, run: Option<&Run>) -> Result<RecorderSummary, RecordError> {
        if let Some(e) = self.error.take() {
            let _ = self.close();
            return Err(e);
        }
        if let Some(run) = run {
            if let Some(err) = &run.error {
                let t = run.ticks.last().map_or(0.0, |t| t.t);
                self.info(t, format!("run stopped: {err}"), "ERROR")?;
            } else if let Some(last) = run.ticks.last() {
                self.info(
                    last.t,
                    format!("run finished at t = {:.3} s", last.t),
                    "INFO",
                )?;
            }
        }
        self.close()?;
        Ok(self.summary)
    }
}

impl Observer for Recorder {
    fn tick(&mut self, tick: &Tick, plant: &dyn Plant) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = self.try_tick(tick, plant) {
            self.error = Some(e);
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.close();
    }
}
