//! The per-run [`Recorder`]: an [`Observer`] that logs a closed-loop run to Rerun.
//!
//! What it logs is split by concern: [`scene`] logs the static scene once, [`tick`] every control
//! tick (time series, the 3D scene at its rate, the configuration bars), [`events`] the event log.

mod events;
mod scene;
mod tick;

use crate::blueprint::blueprint;
use crate::RecordError;
use lsms_control::CranePoints;
use lsms_model::CraneModel;
use lsms_sim::runner::{Observer, Plant, Run, Tick};
use rerun::blueprint::BlueprintActivation;
use rerun::RecordingStream;
use std::time::{Duration, Instant};
use tick::{Buffers, Frames};

pub use events::SLACK_TENSION_N;

/// Most control ticks buffered before scalars and 3D frames are sent as columnar chunks.
const SCALAR_BATCH: usize = 4000;

/// Wall time after which buffered rows are sent anyway, so that a live viewer keeps up.
const FLUSH_WALL: Duration = Duration::from_millis(100);
/// Longest a recording's final flush may wait for its sinks (a viewer that stopped reading).
const FLUSH_TIMEOUT: Duration = Duration::from_secs(60);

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
    /// The hooked payload in the last 3D frame, and the payloads set down so far.
    last_hooked: Option<[f32; 3]>,
    placed: Vec<[f32; 3]>,
}

/// Log `rec` on the simulation timeline only (no wall-clock or log-tick timelines).
fn sim_time_only(rec: &RecordingStream) {
    rec.set_log_time_enabled(false);
    rec.set_log_tick_enabled(false);
}

/// Send the [`blueprint`] as the recording's active and default layout.
fn send_blueprint(rec: &RecordingStream) -> Result<(), RecordError> {
    blueprint().send(
        rec,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )?;
    Ok(())
}

/// Log everything static: the model, frames, visuals, plot and bar styles, 3D styles.
fn log_static(rec: &RecordingStream, model: &CraneModel) -> Result<(), RecordError> {
    scene::log_model(rec, model)?;
    scene::log_frames(rec)?;
    scene::log_visuals(rec, model)?;
    tick::log_plot_styles(rec)?;
    tick::log_bar_styles(rec)?;
    scene::log_scene_styles(rec)
}

impl Recorder {
    /// A recorder on an open stream; logs the static data (model, visuals, styles) and the blueprint.
    pub fn new(
        rec: RecordingStream,
        model: &CraneModel,
        scene_hz: f64,
    ) -> Result<Recorder, RecordError> {
        sim_time_only(&rec);
        send_blueprint(&rec)?;
        log_static(&rec, model)?;
        Ok(Recorder::idle(rec, model.geometry.points, scene_hz))
    }

    /// A recorder on `rec` that has logged no tick yet.
    fn idle(rec: RecordingStream, points: CranePoints, scene_hz: f64) -> Recorder {
        Recorder {
            rec,
            points,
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
            last_hooked: None,
            placed: Vec::new(),
        }
    }

    /// Log the pads of a mission's terrain (static slabs under `world/pads`).
    pub fn log_pads(&self, terrain: &lsms_twin::twin::hook::Terrain) -> Result<(), RecordError> {
        scene::log_pads(&self.rec, terrain)
    }

    /// The underlying stream (to log extra data).
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Send what is buffered, flush the stream; only once.
    fn close(&mut self) -> Result<(), RecordError> {
        if self.closed {
            return Ok(());
        }
        self.closed = true;
        self.close_configs();
        self.flush_scalars()?;
        self.flush_scene()?;
        self.rec
            .flush_with_timeout(FLUSH_TIMEOUT)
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
            self.log_run_end(run)?;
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
    fn event(&mut self, event: &lsms_sim::runner::LoopEvent, _plant: &dyn Plant) {
        if self.error.is_some() {
            return;
        }
        use lsms_sim::faults::Fault;
        let level = match event {
            lsms_sim::runner::LoopEvent::FaultInjected {
                fault: Fault::Pick { .. } | Fault::Release,
                ..
            } => "INFO",
            lsms_sim::runner::LoopEvent::FaultInjected { .. } => "WARN",
            lsms_sim::runner::LoopEvent::Detected { .. } => "ERROR",
            lsms_sim::runner::LoopEvent::MotorSaturated { .. } => "WARN",
        };
        let entry = rerun::TextLog::new(event.to_string()).with_level(level);
        if let Err(e) = Recorder::event(self, event.t(), entry) {
            self.error = Some(e);
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.close();
    }
}
