//! Per-tick logging: the time series (buffered and sent as columns), the 3D scene at the scene
//! rate, and the configuration bars; with the static styles of the series and bars.

use super::{Recorder, FLUSH_WALL, SCALAR_BATCH};
use crate::paths::{
    BARS_BELIEVED, BARS_FILTER, BARS_PLANT, BAR_BELIEVED_A, BAR_BELIEVED_B, BAR_FILTER_A,
    BAR_FILTER_B, BAR_PLANT_A, BAR_PLANT_B, CABLES, HOOKED, LINKS, LOADS, PAYLOAD, PLACED,
    PLOT_ANGLES, PLOT_CONFIGS, PLOT_ERRORS, PLOT_ESTIMATE, PLOT_LOADS, PLOT_MOTORS, PLOT_TENSIONS,
    PULLEYS, SLING, TARGET, TRAIL,
};
use crate::visuals::{f3, q4};
use crate::{paths, RecordError, SIM_TIME};
use lsms_control::geometry::forward_kinematics;
use lsms_control::trajectory::JOINT_NAMES;
use lsms_control::{CableBConfig, CranePoints, Vec3};
use lsms_control::{Point, Pulley};
use lsms_sim::runner::{Plant, Scene, Tick};
use rerun::{
    Arrows3D, Color, Ellipsoids3D, LineStrips3D, Points3D, Quaternion, RecordingStream, Scalars,
    SeriesLines, StateChange, StateConfiguration, TimeColumn, Transform3D,
};
use std::time::Instant;

/// Simulated seconds between two points of the end effector's trail.
const TRAIL_PERIOD: f64 = 0.25;

/// Most points the trail keeps (the last 30 s).
const TRAIL_MAX: usize = 120;

/// Colours of the joints' actual series (and of the motor commands).
const JOINT_COLOURS: [u32; 3] = [0x1f77b4ff, 0xd62728ff, 0x2ca02cff];

/// Colours of the joints' desired series (and of the motor speeds).
const DESIRED_COLOURS: [u32; 3] = [0x9ecae1ff, 0xff9896ff, 0x98df8aff];

/// Series per tick of the estimate plot: per joint θ̂ − θ, θ_sensed − θ, +2σ, −2σ.
const ESTIMATE_WIDTH: usize = 12;

/// Scalars buffered until the next columnar send.
#[derive(Default)]
pub(super) struct Buffers {
    t: Vec<f64>,
    angles: Vec<f64>,
    errors: Vec<f64>,
    motors: Vec<f64>,
    estimate: Vec<f64>,
    tension_t: Vec<f64>,
    tensions: Vec<f64>,
    config_t: Vec<f64>,
    configs: Vec<f64>,
    loads_t: Vec<f64>,
    loads: Vec<f64>,
}

/// Series per tick of the loads plot: base force, base moment, shoulder and elbow bending
/// moments, hook load.
const LOADS_WIDTH: usize = 5;

/// Length (m) of the arrows of the base's force per newton and of its moment per newton metre.
const LOAD_ARROW_M_PER_N: f32 = 0.01;

impl Buffers {
    /// Buffers with room for `n` ticks of the every-tick series.
    pub(super) fn with_capacity(n: usize) -> Self {
        Buffers {
            t: Vec::with_capacity(n),
            angles: Vec::with_capacity(6 * n),
            errors: Vec::with_capacity(3 * n),
            motors: Vec::with_capacity(6 * n),
            estimate: Vec::with_capacity(ESTIMATE_WIDTH * n),
            tension_t: Vec::with_capacity(n),
            tensions: Vec::with_capacity(2 * n),
            config_t: Vec::new(),
            configs: Vec::new(),
            loads_t: Vec::new(),
            loads: Vec::new(),
        }
    }
}

/// 3D frames buffered until the next columnar send.
#[derive(Default)]
pub(super) struct Frames {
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
    /// The hooked payload and the sling per frame (0 or 1 of each).
    hooked: Vec<[f32; 3]>,
    sling: Vec<Vec<[f32; 3]>>,
    hooked_counts: Vec<usize>,
    /// The base's force and moment arrows per frame (0 or 2).
    arrows: Vec<[f32; 3]>,
    arrow_origins: Vec<[f32; 3]>,
    arrow_counts: Vec<usize>,
}

/// Radians to degrees.
pub(super) fn deg(x: f64) -> f64 {
    x.to_degrees()
}

/// Cable B's configuration as the number plotted (0 = a, 1 = b, 2 = c).
fn b_index(c: CableBConfig) -> f64 {
    match c {
        CableBConfig::A => 0.0,
        CableBConfig::B => 1.0,
        CableBConfig::C => 2.0,
    }
}

/// Cable B's configuration in the plant, from its pulley contacts (`?` when impossible).
pub(super) fn plant_b(contact: &[bool; 3]) -> String {
    CableBConfig::from_contacts(contact[1], contact[2])
        .map(|b| b.letter().to_string())
        .unwrap_or_else(|| "?".into())
}

/// Cable A's configuration in the plant, from its pulley contact.
pub(super) fn plant_a(contact: &[bool; 3]) -> String {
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

/// Position in {G} of the named point `p` in the scene's link poses.
fn point_in_g(sc: &Scene, points: &CranePoints, p: Point) -> Vec3 {
    let v = sc.link_poses[p.frame().index()] * nalgebra::Point3::from(points[p]);
    v.coords
}

/// Log the names, colours and widths of the plotted series.
pub(super) fn log_plot_styles(rec: &RecordingStream) -> Result<(), RecordError> {
    let names = |pre: &str| JOINT_NAMES.map(|j| format!("{pre}{j}"));
    let [a0, a1, a2] = names("θ ");
    let [d0, d1, d2] = names("θ_d ");
    let actual_then_desired = || JOINT_COLOURS.iter().chain(DESIRED_COLOURS.iter()).copied();
    rec.log_static(
        PLOT_ANGLES,
        &SeriesLines::new()
            .with_names([a0, a1, a2, d0, d1, d2])
            .with_colors(actual_then_desired())
            .with_widths([2.0f32, 2.0, 2.0, 1.5, 1.5, 1.5]),
    )?;
    rec.log_static(
        PLOT_ERRORS,
        &SeriesLines::new()
            .with_names(names("e "))
            .with_colors(JOINT_COLOURS),
    )?;
    rec.log_static(
        PLOT_MOTORS,
        &SeriesLines::new()
            .with_names(["ω_c waist", "ω_c A", "ω_c B", "ω waist", "ω A", "ω B"])
            .with_colors(actual_then_desired()),
    )?;
    let est_names = JOINT_NAMES.into_iter().flat_map(|j| {
        [
            format!("θ̂ − θ {j}"),
            format!("θ_sensed − θ {j}"),
            format!("+2σ {j}"),
            format!("−2σ {j}"),
        ]
    });
    let est_colours = JOINT_COLOURS
        .iter()
        .zip(DESIRED_COLOURS)
        .flat_map(|(c, d)| {
            // θ̂ in the joint's colour, the raw readings and the band in its light colour.
            [*c, d, d, d]
        });
    rec.log_static(
        PLOT_ESTIMATE,
        &SeriesLines::new()
            .with_names(est_names)
            .with_colors(est_colours)
            .with_widths([2.0f32, 1.0, 1.0, 1.0].repeat(3)),
    )?;
    rec.log_static(
        PLOT_TENSIONS,
        &SeriesLines::new()
            .with_names(["T_A", "T_B"])
            .with_colors([0xd62728ffu32, 0x2ca02cff]),
    )?;
    rec.log_static(
        PLOT_LOADS,
        &SeriesLines::new()
            .with_names([
                "base |F| N",
                "base |M| N m",
                "shoulder bending N m",
                "elbow bending N m",
                "hook load N",
            ])
            .with_colors([
                0xf03c3cffu32,
                0x3c78f0ff,
                0x9467bdff,
                0x8c564bff,
                0xe6a028ff,
            ]),
    )?;
    rec.log_static(
        PLOT_CONFIGS,
        &SeriesLines::new()
            .with_names(["cable A", "cable B"])
            .with_colors([0xd62728ffu32, 0x2ca02cff])
            .with_interpolation_mode(rerun::components::InterpolationMode::StepAfter),
    )?;
    Ok(())
}

/// Log the states (a, b, c, ?) of the configuration bars, with their labels and colours.
pub(super) fn log_bar_styles(rec: &RecordingStream) -> Result<(), RecordError> {
    for path in BARS_BELIEVED.iter().chain(&BARS_FILTER).chain(&BARS_PLANT) {
        rec.log_static(
            *path,
            &StateConfiguration::new()
                .with_values(["a", "b", "c", "?"])
                .with_labels(["(a)", "(b)", "(c)", "?"])
                .with_colors([0x4c9be8ffu32, 0xf2a93bff, 0x6cc26cff, 0x999999ff]),
        )?;
    }
    Ok(())
}

/// Send the buffered series at `path`: times `t`, `width` scalars per row in `v` (both drained).
fn send_series(
    rec: &RecordingStream,
    path: &str,
    t: &mut Vec<f64>,
    v: &mut Vec<f64>,
    width: usize,
) -> Result<(), RecordError> {
    let m = t.len();
    if m == 0 {
        return Ok(());
    }
    let time = TimeColumn::new_duration_secs(SIM_TIME, t.drain(..));
    let cols = Scalars::new(v.drain(..)).columns(std::iter::repeat_n(width, m))?;
    rec.send_columns(path, [time], cols)?;
    Ok(())
}

impl Recorder {
    /// Log one control tick: bars and events on change, scalars, the 3D scene when due; send the
    /// buffers when full or when a live viewer has waited long enough.
    pub(super) fn try_tick(&mut self, tick: &Tick, plant: &dyn Plant) -> Result<(), RecordError> {
        self.log_bars(tick)?;
        self.log_events(tick)?;
        self.push(tick);
        let loads = plant.structure_loads();
        if let Some(l) = &loads {
            let b = &mut self.buf;
            b.loads_t.push(tick.t);
            b.loads.extend([
                l.joint[0].force.norm(),
                l.joint[0].moment.norm(),
                l.bending_moment(1),
                l.bending_moment(2),
                plant.hooked().map_or(0.0, |h| h.sling_tension),
            ]);
        }
        if tick.t >= self.next_scene {
            self.next_scene = if self.next_scene.is_finite() {
                (self.next_scene + self.scene_period).max(tick.t)
            } else {
                tick.t + self.scene_period
            };
            let sc = plant.scene();
            self.push_scene(tick, &sc)?;
            let f = &mut self.frames;
            if let Some(l) = &loads {
                // Base, shoulder, elbow: each joint's force and moment from its origin.
                for (o, w) in l.origin.iter().zip(&l.joint) {
                    let o = f3(o);
                    f.arrow_origins.extend([o, o]);
                    f.arrows.extend([
                        f3(&(w.force * LOAD_ARROW_M_PER_N as f64)),
                        f3(&(w.moment * LOAD_ARROW_M_PER_N as f64)),
                    ]);
                }
                f.arrow_counts.push(2 * l.joint.len());
            } else {
                f.arrow_counts.push(0);
            }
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

    /// Log the state `v` of the bar at `path` from simulated time `t` (s) on.
    fn state(&mut self, t: f64, path: &str, v: String) -> Result<(), RecordError> {
        self.rec.set_duration_secs(SIM_TIME, t.max(0.0));
        self.rec.log(path, &StateChange::new().with_state([v]))?;
        Ok(())
    }

    /// Log the configuration bars at the first tick and whenever a configuration changes.
    fn log_bars(&mut self, tick: &Tick) -> Result<(), RecordError> {
        let t = tick.t;
        let (a, b) = (plant_a(&tick.contact), plant_b(&tick.contact));
        match self.prev {
            None => {
                self.state(t, BAR_BELIEVED_A, tick.config_a.letter().to_string())?;
                self.state(t, BAR_BELIEVED_B, tick.config_b.letter().to_string())?;
                self.state(t, BAR_PLANT_A, a)?;
                self.state(t, BAR_PLANT_B, b)?;
            }
            Some(p) => {
                if p.config_a != tick.config_a {
                    self.state(t, BAR_BELIEVED_A, tick.config_a.letter().to_string())?;
                }
                if p.config_b != tick.config_b {
                    self.state(t, BAR_BELIEVED_B, tick.config_b.letter().to_string())?;
                }
                if plant_a(&p.contact) != a {
                    self.state(t, BAR_PLANT_A, a)?;
                }
                if plant_b(&p.contact) != b {
                    self.state(t, BAR_PLANT_B, b)?;
                }
            }
        }
        // The estimator's belief, when the loop has one: at its first tick and at every change.
        if let Some((fa, fb)) = tick.filter_config {
            let before = self.prev.and_then(|p| p.filter_config);
            if before.is_none_or(|(pa, _)| pa != fa) {
                self.state(t, BAR_FILTER_A, fa.letter().to_string())?;
            }
            if before.is_none_or(|(_, pb)| pb != fb) {
                self.state(t, BAR_FILTER_B, fb.letter().to_string())?;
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
        for j in 0..3 {
            let two_sigma = deg(2.0 * tick.theta_hat_std[j]);
            b.estimate.extend([
                deg(tick.theta_hat[j] - tick.theta[j]),
                deg(tick.theta_sensed[j] - tick.theta[j]),
                two_sigma,
                -two_sigma,
            ]);
        }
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

    /// Buffer the configurations of a tick (cable A: 0 = a, 1 = b; cable B: see [`b_index`]).
    fn push_config(b: &mut Buffers, tick: &Tick) {
        b.config_t.push(tick.t);
        b.configs.push(match tick.config_a.letter() {
            'a' => 0.0,
            _ => 1.0,
        });
        b.configs.push(b_index(tick.config_b));
    }

    /// End the configurations' step signals at the last tick (unless it already has a row).
    pub(super) fn close_configs(&mut self) {
        if let Some(last) = self.prev {
            if self.buf.config_t.last() != Some(&last.t) {
                Self::push_config(&mut self.buf, &last);
            }
        }
    }

    /// Send the buffered scalars as columns.
    pub(super) fn flush_scalars(&mut self) -> Result<(), RecordError> {
        let n = self.buf.t.len();
        let rec = &self.rec;
        let b = &mut self.buf;
        let mut t = b.t.clone();
        send_series(rec, PLOT_ANGLES, &mut t, &mut b.angles, 6)?;
        let mut t = b.t.clone();
        send_series(rec, PLOT_ERRORS, &mut t, &mut b.errors, 3)?;
        let mut t = b.t.clone();
        send_series(rec, PLOT_ESTIMATE, &mut t, &mut b.estimate, ESTIMATE_WIDTH)?;
        send_series(rec, PLOT_MOTORS, &mut b.t, &mut b.motors, 6)?;
        send_series(rec, PLOT_TENSIONS, &mut b.tension_t, &mut b.tensions, 2)?;
        send_series(rec, PLOT_CONFIGS, &mut b.config_t, &mut b.configs, 2)?;
        send_series(rec, PLOT_LOADS, &mut b.loads_t, &mut b.loads, LOADS_WIDTH)?;
        self.summary.ticks += n;
        Ok(())
    }

    /// Buffer one 3D frame (sent as columns with the scalars) and extend the trail when due.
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
        for (p, on) in Pulley::ALL.into_iter().zip(sc.pulley_contact) {
            if on {
                f.pulleys.push(f3(&point_in_g(sc, &self.points, p.point())));
                f.pulley_labels.push(format!("{p} carries"));
                n += 1;
            }
        }
        f.pulley_counts.push(n);
        for p in Point::ALL {
            f.named.push(f3(&point_in_g(sc, &self.points, p)));
        }
        f.payload.push(f3(&sc.k));
        f.target
            .push(f3(&forward_kinematics(&self.points, &tick.theta_d).k));
        let hooked = sc.hooked.as_ref().map(f3);
        if let Some(h) = hooked {
            f.hooked.push(h);
            f.sling.push(vec![f3(&sc.k), h]);
        }
        f.hooked_counts.push(usize::from(hooked.is_some()));
        // A payload that left the hook since the last frame was set down where it was last seen.
        if let (None, Some(at)) = (hooked, self.last_hooked) {
            self.placed.push(at);
            self.rec.set_duration_secs(SIM_TIME, tick.t.max(0.0));
            self.rec.log(
                PLACED,
                &Ellipsoids3D::update_fields().with_centers(self.placed.clone()),
            )?;
        }
        self.last_hooked = hooked;
        self.extend_trail(tick.t, sc)?;
        self.summary.scene_frames += 1;
        Ok(())
    }

    /// Every [`TRAIL_PERIOD`], add the payload's position to the trail and log the trail.
    fn extend_trail(&mut self, t: f64, sc: &Scene) -> Result<(), RecordError> {
        if t < self.next_trail {
            return Ok(());
        }
        self.next_trail = t + TRAIL_PERIOD;
        if self.trail.len() >= TRAIL_MAX {
            self.trail.drain(..TRAIL_MAX / 4);
        }
        self.trail.push(f3(&sc.k));
        if self.trail.len() >= 2 {
            self.rec.set_duration_secs(SIM_TIME, t.max(0.0));
            self.rec
                .log(TRAIL, &LineStrips3D::new([self.trail.clone()]))?;
        }
        Ok(())
    }

    /// Send the buffered 3D frames as columns.
    pub(super) fn flush_scene(&mut self) -> Result<(), RecordError> {
        let n = self.frames.t.len();
        if n == 0 {
            return Ok(());
        }
        let f = std::mem::take(&mut self.frames);
        let time = TimeColumn::new_duration_secs(SIM_TIME, f.t);
        let rec = &self.rec;
        let [t0, t1, t2] = f.translation;
        let [r0, r1, r2] = f.rotation;
        for (link, (tr, rot)) in LINKS[1..].iter().zip([(t0, r0), (t1, r1), (t2, r2)]) {
            rec.send_columns(
                *link,
                [time.clone()],
                Transform3D::update_fields()
                    .with_many_translation(tr)
                    .with_many_quaternion(rot)
                    .columns_of_unit_batches()?,
            )?;
        }
        rec.send_columns(
            CABLES,
            [time.clone()],
            LineStrips3D::update_fields()
                .with_strips(f.strips)
                .with_colors(f.strip_colours)
                .with_labels(f.strip_labels)
                .columns(std::iter::repeat_n(2, n))?,
        )?;
        rec.send_columns(
            PULLEYS,
            [time.clone()],
            Points3D::update_fields()
                .with_positions(f.pulleys)
                .with_labels(f.pulley_labels)
                .columns(f.pulley_counts)?,
        )?;
        rec.send_columns(
            paths::POINTS,
            [time.clone()],
            Points3D::update_fields()
                .with_positions(f.named)
                .columns(std::iter::repeat_n(Point::ALL.len(), n))?,
        )?;
        rec.send_columns(
            PAYLOAD,
            [time.clone()],
            Ellipsoids3D::update_fields()
                .with_centers(f.payload)
                .columns_of_unit_batches()?,
        )?;
        rec.send_columns(
            HOOKED,
            [time.clone()],
            Ellipsoids3D::update_fields()
                .with_centers(f.hooked)
                .columns(f.hooked_counts.iter().copied())?,
        )?;
        rec.send_columns(
            SLING,
            [time.clone()],
            LineStrips3D::update_fields()
                .with_strips(f.sling)
                .columns(f.hooked_counts.iter().copied())?,
        )?;
        rec.send_columns(
            LOADS,
            [time.clone()],
            Arrows3D::update_fields()
                .with_vectors(f.arrows)
                .with_origins(f.arrow_origins)
                .columns(f.arrow_counts.iter().copied())?,
        )?;
        rec.send_columns(
            TARGET,
            [time],
            Points3D::update_fields()
                .with_positions(f.target)
                .columns_of_unit_batches()?,
        )?;
        Ok(())
    }
}
