//! The event log: the configurations at the start, believed switches, pulley contacts gained and
//! lost, slack cables, and how the run ended.

use super::tick::{deg, plant_a, plant_b};
use super::Recorder;
use crate::paths::EVENTS;
use crate::{RecordError, SIM_TIME};
use lsms_sim::runner::{Run, Tick};
use rerun::TextLog;

/// A cable whose tension falls below this (N) is reported slack in the event log.
pub const SLACK_TENSION_N: f64 = 1.0;

/// The pulley of each plant contact (cable, pulley point), in the order of `Tick::contact`.
const PULLEYS: [(char, char); 3] = [('A', 'D'), ('B', 'H'), ('B', 'I')];

impl Recorder {
    /// Log a text entry on the `events` log at simulated time `t` (s).
    pub fn event(&mut self, t: f64, entry: TextLog) -> Result<(), RecordError> {
        self.rec.set_duration_secs(SIM_TIME, t.max(0.0));
        self.rec.log(EVENTS, &entry)?;
        self.summary.events += 1;
        Ok(())
    }

    /// Log `text` at `level` (`INFO`, `WARN`, …) at simulated time `t` (s).
    fn info(&mut self, t: f64, text: String, level: &str) -> Result<(), RecordError> {
        self.event(t, TextLog::new(text).with_level(level))
    }

    /// Log the events of a tick: the configurations at the first tick, then what changed.
    pub(super) fn log_events(&mut self, tick: &Tick) -> Result<(), RecordError> {
        match self.prev {
            None => self.log_start(tick)?,
            Some(p) => {
                self.log_switches(&p, tick)?;
                self.log_contacts(&p, tick)?;
            }
        }
        self.log_slack(tick)
    }

    /// Log the configurations the controller believes and the plant's, at the first tick.
    fn log_start(&mut self, tick: &Tick) -> Result<(), RecordError> {
        self.info(
            tick.t,
            format!(
                "start: controller believes cable A ({}), cable B ({}); plant A ({}), B ({})",
                tick.config_a.letter(),
                tick.config_b.letter(),
                plant_a(&tick.contact),
                plant_b(&tick.contact)
            ),
            "INFO",
        )
    }

    /// Log the switches of the believed configurations since the tick before, `p`.
    fn log_switches(&mut self, p: &Tick, tick: &Tick) -> Result<(), RecordError> {
        let th = [deg(tick.theta[1]), deg(tick.theta[2])];
        if p.config_a != tick.config_a {
            self.info(
                tick.t,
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
            self.info(
                tick.t,
                format!(
                    "switch believed: cable B ({}) -> ({}) at θ2 = {:.3}°",
                    p.config_b.letter(),
                    tick.config_b.letter(),
                    th[1]
                ),
                "INFO",
            )?;
        }
        Ok(())
    }

    /// Log the plant's pulley contacts gained or lost since the tick before, `p`.
    fn log_contacts(&mut self, p: &Tick, tick: &Tick) -> Result<(), RecordError> {
        let th = [deg(tick.theta[1]), deg(tick.theta[2])];
        for (k, (cable, pulley)) in PULLEYS.iter().enumerate() {
            if p.contact[k] != tick.contact[k] {
                let what = if tick.contact[k] { "gained" } else { "lost" };
                self.info(
                    tick.t,
                    format!(
                        "plant: cable {cable} {what} contact with pulley {pulley} (θ1 = {:.3}°, θ2 = {:.3}°)",
                        th[0], th[1]
                    ),
                    "DEBUG",
                )?;
            }
        }
        Ok(())
    }

    /// Log a cable going slack (below [`SLACK_TENSION_N`]) or taut again (at twice that).
    fn log_slack(&mut self, tick: &Tick) -> Result<(), RecordError> {
        for c in 0..2 {
            let tn = tick.tension[c];
            if !tn.is_finite() {
                continue;
            }
            let name = ['A', 'B'][c];
            if !self.slack[c] && tn < SLACK_TENSION_N {
                self.slack[c] = true;
                self.info(tick.t, format!("cable {name} slack: T = {tn:.2} N"), "WARN")?;
            } else if self.slack[c] && tn >= 2.0 * SLACK_TENSION_N {
                self.slack[c] = false;
                self.info(
                    tick.t,
                    format!("cable {name} taut again: T = {tn:.2} N"),
                    "INFO",
                )?;
            }
        }
        Ok(())
    }

    /// Log how the run ended: the error that stopped it, or the time it finished.
    pub(super) fn log_run_end(&mut self, run: &Run) -> Result<(), RecordError> {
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
        for s in lsms_sim::report::spike_heights(&run.ticks) {
            self.info(
                s.t,
                format!(
                    "elbow spike at the believed {} switch of cable B: {:.4}° above the median |e2| of the 5 s around it",
                    s.change, s.height_deg
                ),
                "INFO",
            )?;
        }
        Ok(())
    }
}
