//! Missions: pick and place with the end effector (K, or the hook a crane declares below K:
//! `<lsms><end_effector>`; the file's points are the end effector's). A mission file (TOML) gives
//! its start, the pads payloads rest on, and a list of legs — move to, lower onto a pad, pick,
//! lift, carry, place, dwell. [`Mission::plan`] checks it and turns it into K's timed waypoints in {G} (straight lines
//! at the mission's speed and acceleration limits), the pick and release events and the terrain;
//! [`Plan::spec`] makes it a [`RunSpec`] like any other run (the task-space trajectory through
//! both-branch inverse kinematics, [`lsms_control::task`]), and [`fly`] flies it with the paper's
//! law, reporting per leg and per place ([`MissionReport`]).
//!
//! The payload is picked and set down through physics ([`lsms_twin::twin::hook`]): at a pick the
//! hook closes on the payload resting on its pad and the cables take its weight as K lifts; at a
//! place K lowers the payload onto a pad until the sling is slack ([`SET_DOWN_DEPTH_M`] below the
//! touch), and the hook opens.

use crate::faults::{Fault, ScheduledFault};
use crate::profile::ProfileKind;
use crate::report::EventSummary;
use crate::runner::{max_duration, Observer, Plant, Tick};
use crate::spec::{Flight, LawSpec, ReferenceSpec, RunOutputs, RunSpec, Scenario, SpecError};
use lsms_control::geometry::forward_kinematics;
use lsms_control::ik::Branch;
use lsms_control::payload::PayloadEstimator;
use lsms_control::task::{moves, TaskError, TaskWaypoint, TASK_DT};
use lsms_control::Vec3;
use lsms_model::tomlfile::{error_line, line_at};
use lsms_model::CraneModel;
use lsms_twin::twin::hook::{
    closing_gaps, Pad, Terrain, MAX_PADS, MIN_PAYLOAD_KG, SLING_STIFFNESS,
};
use lsms_twin::TwinError;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Schema of [`MissionReport`].
pub const MISSION_SCHEMA: &str = "lsms.mission/1";
/// How far (m) a place lowers K below the height at which the hanging payload touches the pad, so
/// that the pad takes its whole weight and the sling goes slack before the hook opens.
pub const SET_DOWN_DEPTH_M: f64 = 0.01;
/// How far (m) above the height at which a hanging payload touches its pad a place's lowering
/// slows to [`SET_DOWN_SPEED_M_S`].
pub const SET_DOWN_APPROACH_M: f64 = 0.005;
/// K's peak speed (m/s) over the last [`SET_DOWN_APPROACH_M`] + [`SET_DOWN_DEPTH_M`] of a place's
/// lowering: the pad takes the load gently, not in a snatch that sets the cables ringing.
pub const SET_DOWN_SPEED_M_S: f64 = 0.003;
/// How far (m) below its rest point an empty hook is lowered onto a payload's lifting point for a
/// pick: inside the hook's closing gaps ([`closing_gaps`], `HOOK_REACH_M`), clear of K's
/// tracking error.
pub const PICK_CLEARANCE_M: f64 = 0.005;
/// How long (s) a pick holds K still while the hook closes (the hook closes at the pick's start).
pub const PICK_DWELL_S: f64 = 1.0;
/// How long (s) a place holds K still on the pad before the hook opens (at the place's end).
pub const PLACE_DWELL_S: f64 = 1.0;
/// Shortest move (s): a leg of a few millimetres still takes this long.
pub const MIN_MOVE_S: f64 = 0.5;
/// K's speed limit (m/s) when the mission gives none.
pub const DEFAULT_SPEED_M_S: f64 = 0.05;
/// K's acceleration limit (m/s²) when the mission gives none.
pub const DEFAULT_ACCEL_M_S2: f64 = 0.05;
/// Most legs a mission may have.
pub const MAX_LEGS: usize = 1000;
/// Peak speed of the minimum-jerk move over its mean speed, 15/8.
const MIN_JERK_PEAK_SPEED: f64 = 1.875;
/// Peak acceleration of the minimum-jerk move over d/T², 10/√3.
const MIN_JERK_PEAK_ACCEL: f64 = 5.773_502_691_896_258;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MissionFile {
    name: Option<String>,
    start: toml::Spanned<[f64; 3]>,
    speed_m_s: Option<toml::Spanned<f64>>,
    accel_m_s2: Option<toml::Spanned<f64>>,
    branch: Option<toml::Spanned<String>>,
    #[serde(default)]
    pad: Vec<toml::Spanned<PadFile>>,
    leg: Vec<toml::Spanned<LegFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PadFile {
    name: String,
    centre: [f64; 2],
    half_side: f64,
    surface_z: f64,
}

#[derive(Deserialize, Clone)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
enum LegFile {
    Move {
        to: [f64; 3],
        path: Option<String>,
    },
    Lower {
        to: Option<[f64; 3]>,
    },
    Pick {
        kg: f64,
        actual_kg: Option<f64>,
        spill_kg_s: Option<f64>,
    },
    Lift {
        by: f64,
    },
    Carry {
        to: [f64; 3],
        path: Option<String>,
    },
    Place {},
    Dwell {
        s: f64,
    },
}

impl LegFile {
    /// The kind, as in the file.
    fn kind(&self) -> &'static str {
        match self {
            LegFile::Move { .. } => "move",
            LegFile::Lower { .. } => "lower",
            LegFile::Pick { .. } => "pick",
            LegFile::Lift { .. } => "lift",
            LegFile::Carry { .. } => "carry",
            LegFile::Place {} => "place",
            LegFile::Dwell { .. } => "dwell",
        }
    }
}

/// How a move or a carry takes K to its target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PathKind {
    /// A straight line in {G} (`path = "line"`, the default).
    Line,
    /// Every joint on one minimum-jerk law between the inverse kinematics of the two ends
    /// (`path = "joint"`): stays inside Ω_s, may change the branch, and a waist turn at a fixed arm
    /// pose moves K around the waist axis ([`lsms_control::task::moves`]).
    Joint,
}

/// One leg of a mission, as checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Leg {
    /// Move K to a point (m, in {G}) along the path.
    Move(Vec3, PathKind),
    /// Lower K straight down: to a point, or (`None`) onto the pad below it — to just above the
    /// lifting point of a payload resting there with the hook empty, to [`SET_DOWN_DEPTH_M`] below
    /// the touch with a payload on the hook.
    Lower(Option<Vec3>),
    /// Close the hook on a payload resting on the pad below K.
    Pick(PickSpec),
    /// Lift K straight up by this much (m).
    Lift(f64),
    /// Move K, with the payload on the hook, to a point (m, in {G}) along the path.
    Carry(Vec3, PathKind),
    /// Hold K on the pad and open the hook.
    Place,
    /// Hold K still for this long (s).
    Dwell(f64),
}

impl Leg {
    /// The leg's kind as in the file.
    pub fn kind(&self) -> &'static str {
        match self {
            Leg::Move(..) => "move",
            Leg::Lower(_) => "lower",
            Leg::Pick(_) => "pick",
            Leg::Lift(_) => "lift",
            Leg::Carry(..) => "carry",
            Leg::Place => "place",
            Leg::Dwell(_) => "dwell",
        }
    }
}

/// What a pick takes: the mass the mission declares (checked against the rated load), the mass
/// the payload really has (an unstructured payload, e.g. a scoop of regolith, can weigh more than
/// declared: the supervisor's overload guard catches it from the crane's own estimate), and the
/// rate at which it spills in the air.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PickSpec {
    /// Declared mass (kg).
    pub kg: f64,
    /// True mass (kg); the declared one unless the mission says otherwise (`actual_kg`).
    pub actual_kg: f64,
    /// Mass lost in the air (kg/s; `spill_kg_s`, 0 by default).
    pub spill_kg_s: f64,
}

/// A named pad of a mission.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedPad {
    /// Its name.
    pub name: String,
    /// The pad.
    pub pad: Pad,
}

/// A mission, as read and checked ([`Mission::from_toml`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    /// Its name.
    pub name: String,
    /// The end effector's start (m, in {G}; K, or the crane's hook below K): the crane starts at
    /// rest there.
    pub start: Vec3,
    /// K's speed limit (m/s).
    pub speed_m_s: f64,
    /// K's acceleration limit (m/s²).
    pub accel_m_s2: f64,
    /// The inverse kinematics' branch the mission flies on (`None`: the first that flies it all).
    pub branch: Option<Branch>,
    /// The pads.
    pub pads: Vec<NamedPad>,
    /// The legs, with the line each starts at in the file.
    pub legs: Vec<(Leg, usize)>,
}

/// Why a mission was refused: one line naming the line, key or leg and the value.
#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    /// The file is not a mission (TOML syntax, unknown keys or leg kinds, wrong types).
    #[error("{0}")]
    File(String),
    /// A value out of its range.
    #[error("line {line}: {key} = {value}: {why}")]
    Value {
        /// Its line.
        line: usize,
        /// Its key.
        key: &'static str,
        /// The value as given.
        value: String,
        /// What it must be.
        why: String,
    },
    /// A leg that cannot be flown where it comes.
    #[error("leg {index} ({kind}, line {line}): {why}")]
    Leg {
        /// 1-based index of the leg.
        index: usize,
        /// Its kind.
        kind: &'static str,
        /// Its line.
        line: usize,
        /// Why.
        why: String,
    },
    /// The mission is longer than a run may be.
    #[error("the mission lasts {duration_s:.1} s: more than a run may ({max_s:.0} s at {control_hz} Hz)")]
    TooLong {
        /// Its duration (s).
        duration_s: f64,
        /// The bound (s).
        max_s: f64,
        /// The control rate (Hz).
        control_hz: f64,
    },
    /// K's path has no inverse kinematics inside Ω_s on the mission's branch (or on either).
    #[error("K's path: {0}")]
    Path(#[from] TaskError),
    /// The run specification was refused.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The twin refused the run.
    #[error(transparent)]
    Twin(#[from] TwinError),
}

fn finite3(line: usize, key: &'static str, v: [f64; 3]) -> Result<Vec3, MissionError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vec3::from(v))
    } else {
        Err(MissionError::Value {
            line,
            key,
            value: format!("{v:?}"),
            why: "every coordinate must be a finite number (m)".into(),
        })
    }
}

fn positive(line: usize, key: &'static str, v: f64, unit: &str) -> Result<f64, MissionError> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(MissionError::Value {
            line,
            key,
            value: v.to_string(),
            why: format!("must be a finite number > 0 {unit}"),
        })
    }
}

impl Mission {
    /// Read and check a mission file's text: unknown keys and leg kinds, wrong types and
    /// non-finite or non-positive numbers are refused with one line naming the line and key.
    pub fn from_toml(text: &str) -> Result<Mission, MissionError> {
        let file: MissionFile =
            toml::from_str(text).map_err(|e| MissionError::File(error_line(text, &e)))?;
        let line = |span: std::ops::Range<usize>| line_at(text, span.start);
        let start = finite3(line(file.start.span()), "start", *file.start.get_ref())?;
        let limit = |v: &Option<toml::Spanned<f64>>, key, default| match v {
            Some(s) => positive(
                line(s.span()),
                key,
                *s.get_ref(),
                if key == "speed_m_s" { "m/s" } else { "m/s²" },
            ),
            None => Ok(default),
        };
        let speed_m_s = limit(&file.speed_m_s, "speed_m_s", DEFAULT_SPEED_M_S)?;
        let accel_m_s2 = limit(&file.accel_m_s2, "accel_m_s2", DEFAULT_ACCEL_M_S2)?;
        let branch = match &file.branch {
            None => None,
            Some(b) => match b.get_ref().as_str() {
                "plus" => Some(Branch::Plus),
                "minus" => Some(Branch::Minus),
                "auto" => None,
                other => {
                    return Err(MissionError::Value {
                        line: line(b.span()),
                        key: "branch",
                        value: format!("{other:?}"),
                        why: "must be \"plus\", \"minus\" or \"auto\"".into(),
                    })
                }
            },
        };
        if file.pad.len() > MAX_PADS {
            return Err(MissionError::Value {
                line: line(file.pad[MAX_PADS].span()),
                key: "pad",
                value: file.pad.len().to_string(),
                why: format!("a mission has at most {MAX_PADS} pads"),
            });
        }
        let mut pads = Vec::with_capacity(file.pad.len());
        for p in &file.pad {
            let l = line(p.span());
            let f = p.get_ref();
            let [x, y] = f.centre;
            let c = finite3(l, "pad.centre", [x, y, 0.0])?;
            let surface_z = finite3(l, "pad.surface_z", [f.surface_z, 0.0, 0.0])?.x;
            let half_side = positive(l, "pad.half_side", f.half_side, "m")?;
            if pads.iter().any(|q: &NamedPad| q.name == f.name) {
                return Err(MissionError::Value {
                    line: l,
                    key: "pad.name",
                    value: format!("{:?}", f.name),
                    why: "is the name of an earlier pad".into(),
                });
            }
            pads.push(NamedPad {
                name: f.name.clone(),
                pad: Pad {
                    centre: [c.x, c.y],
                    half_side,
                    surface_z,
                },
            });
        }
        if file.leg.is_empty() || file.leg.len() > MAX_LEGS {
            return Err(MissionError::Value {
                line: line(file.start.span()),
                key: "leg",
                value: file.leg.len().to_string(),
                why: format!("a mission has from 1 to {MAX_LEGS} legs"),
            });
        }
        let mut legs = Vec::with_capacity(file.leg.len());
        for (index, l) in file.leg.iter().enumerate() {
            let n = line(l.span());
            // A leg's values are named by the leg and the line it starts at.
            let as_leg = |e: MissionError| match e {
                MissionError::Value {
                    key, value, why, ..
                } => MissionError::Leg {
                    index: index + 1,
                    kind: l.get_ref().kind(),
                    line: n,
                    why: format!("{key} = {value}: {why}"),
                },
                e => e,
            };
            let path_of = |p: &Option<String>| match p {
                None => Ok(PathKind::Line),
                Some(v) => match v.as_str() {
                    "line" => Ok(PathKind::Line),
                    "joint" => Ok(PathKind::Joint),
                    other => Err(as_leg(MissionError::Value {
                        line: n,
                        key: "path",
                        value: format!("{other:?}"),
                        why: "must be \"line\" or \"joint\"".into(),
                    })),
                },
            };
            let leg = match l.get_ref().clone() {
                LegFile::Move { to, path } => {
                    Leg::Move(finite3(n, "to", to).map_err(as_leg)?, path_of(&path)?)
                }
                LegFile::Lower { to } => Leg::Lower(
                    to.map(|v| finite3(n, "to", v))
                        .transpose()
                        .map_err(as_leg)?,
                ),
                LegFile::Pick {
                    kg,
                    actual_kg,
                    spill_kg_s,
                } => {
                    let kg = positive(n, "kg", kg, "kg").map_err(as_leg)?;
                    let actual_kg = match actual_kg {
                        Some(a) => positive(n, "actual_kg", a, "kg").map_err(as_leg)?,
                        None => kg,
                    };
                    let spill_kg_s = match spill_kg_s {
                        Some(0.0) => 0.0,
                        Some(r) => positive(n, "spill_kg_s", r, "kg/s").map_err(as_leg)?,
                        None => 0.0,
                    };
                    Leg::Pick(PickSpec {
                        kg,
                        actual_kg,
                        spill_kg_s,
                    })
                }
                LegFile::Lift { by } => Leg::Lift(positive(n, "by", by, "m").map_err(as_leg)?),
                LegFile::Carry { to, path } => {
                    Leg::Carry(finite3(n, "to", to).map_err(as_leg)?, path_of(&path)?)
                }
                LegFile::Place {} => Leg::Place,
                LegFile::Dwell { s } => Leg::Dwell(positive(n, "s", s, "s").map_err(as_leg)?),
            };
            legs.push((leg, n));
        }
        Ok(Mission {
            name: file.name.unwrap_or_else(|| "mission".into()),
            start,
            speed_m_s,
            accel_m_s2,
            branch,
            pads,
            legs,
        })
    }

    /// The highest pad surface under (x, y) and its name.
    fn pad_under(&self, p: &Vec3) -> Option<(&NamedPad, f64)> {
        self.pads
            .iter()
            .filter(|n| n.pad.covers(p.x, p.y))
            .min_by(|a, b| a.pad.surface_z.total_cmp(&b.pad.surface_z))
            .map(|n| (n, n.pad.surface_z))
    }

    /// Check the legs in order on `crane` in gravity `gravity` (m/s²) and turn them into K's
    /// waypoints, the pick and release events and the terrain. Refused, naming the leg: a payload
    /// over the crane's rated load, a pick with the hook full or off a pad, a place before a pick
    /// or above no pad, a carry with nothing on the hook, a lower that goes up, a mission longer
    /// than a run at `control_hz` may be. (Reach, Ω_s and the branch are checked by
    /// [`Plan::spec`], which solves the inverse kinematics along the path.)
    pub fn plan(
        &self,
        crane: &CraneModel,
        gravity: f64,
        control_hz: f64,
    ) -> Result<Plan, MissionError> {
        let terrain =
            Terrain::new(&self.pads.iter().map(|p| p.pad).collect::<Vec<_>>()).map_err(|e| {
                MissionError::Value {
                    line: 1,
                    key: "pad",
                    value: String::new(),
                    why: e.to_string(),
                }
            })?;
        // The file's points are the end effector's (K, or the crane's hook below K): K's are
        // those less the hook's drop, and a hooked payload hangs the sling's length below K.
        let ee = crane.end_effector;
        let sling = ee.sling_m();
        let mut p = ee.k_for(self.start);
        let mut t = 0.0;
        let mut hook: Option<f64> = None;
        let mut waypoints = vec![TaskWaypoint { t, p }];
        // Per segment between waypoints: whether it is a joint move.
        let mut joint: Vec<bool> = Vec::new();
        let mut legs = Vec::with_capacity(self.legs.len());
        let mut faults = Vec::new();
        let mut places = Vec::new();
        let mut picked_at: Option<usize> = None;
        let max_s = max_duration(control_hz);
        for (i, (leg, line)) in self.legs.iter().enumerate() {
            let refuse = |why: String| MissionError::Leg {
                index: i + 1,
                kind: leg.kind(),
                line: *line,
                why,
            };
            let t0 = t;
            let mut target = p;
            // A loaded lower's point above the touch, from which it goes on at the set-down speed.
            let mut approach: Option<Vec3> = None;
            let mut hold = 0.0;
            let mut joint_move = false;
            match *leg {
                Leg::Move(to, path) => {
                    target = ee.k_for(to);
                    joint_move = path == PathKind::Joint;
                }
                Leg::Carry(to, path) => {
                    if hook.is_none() {
                        return Err(refuse(
                            "nothing on the hook to carry (pick first, or move)".into(),
                        ));
                    }
                    target = ee.k_for(to);
                    joint_move = path == PathKind::Joint;
                }
                Leg::Lower(to) => {
                    target = match to {
                        Some(to) => {
                            let to = ee.k_for(to);
                            if (to.x - p.x).hypot(to.y - p.y) > 1e-3 {
                                return Err(refuse(format!(
                                    "({:.4}, {:.4}, {:.4}) is not straight below K at ({:.4}, {:.4}, {:.4})",
                                    to.x, to.y, to.z, p.x, p.y, p.z
                                )));
                            }
                            to
                        }
                        None => {
                            let Some((_, surface)) = self.pad_under(&p) else {
                                return Err(refuse(format!(
                                    "no pad under K at ({:.4}, {:.4}) to lower onto",
                                    p.x, p.y
                                )));
                            };
                            let z = match hook {
                                None => surface - sling - PICK_CLEARANCE_M,
                                Some(kg) => {
                                    let touch = surface - sling - kg * gravity / SLING_STIFFNESS;
                                    // At the mission's speed to just above the touch, then slowly.
                                    let above = touch - SET_DOWN_APPROACH_M;
                                    if above > p.z {
                                        approach = Some(Vec3::new(p.x, p.y, above));
                                    }
                                    touch + SET_DOWN_DEPTH_M
                                }
                            };
                            Vec3::new(p.x, p.y, z)
                        }
                    };
                    if !(target.z > p.z) {
                        return Err(refuse(format!(
                            "K is at z = {:.4} m, already at or below {:.4} m (z is down in {{G}})",
                            p.z, target.z
                        )));
                    }
                }
                Leg::Lift(by) => target = p - Vec3::new(0.0, 0.0, by),
                Leg::Dwell(s) => hold = s,
                Leg::Pick(pick) => {
                    let kg = pick.kg;
                    if pick.actual_kg < MIN_PAYLOAD_KG {
                        return Err(refuse(format!(
                            "{} kg: the twin's payloads weigh at least {MIN_PAYLOAD_KG} kg",
                            pick.actual_kg
                        )));
                    }
                    if let Some(held) = hook {
                        return Err(refuse(format!(
                            "the hook already holds {held} kg (place it first)"
                        )));
                    }
                    match crane.rated_load {
                        None => {
                            return Err(refuse(
                                "the crane declares no rated load (<lsms><rated_load kg=…/>): it may not pick".into(),
                            ))
                        }
                        Some(rated) if kg > rated.capacity_kg(gravity) => {
                            let why = if gravity == rated.gravity_m_s2 {
                                format!("{kg} kg is over the crane's rated load of {} kg", rated.kg)
                            } else {
                                format!(
                                    "{kg} kg is over what the crane's rated load of {} kg at {} m/s² comes to at {gravity} m/s², {:.2} kg",
                                    rated.kg,
                                    rated.gravity_m_s2,
                                    rated.capacity_kg(gravity)
                                )
                            };
                            return Err(refuse(why));
                        }
                        Some(_) => {}
                    }
                    let Some((pad, surface)) = self.pad_under(&p) else {
                        return Err(refuse(format!(
                            "no pad under K at ({:.4}, {:.4}) to pick from",
                            p.x, p.y
                        )));
                    };
                    let gap = surface - p.z;
                    let gaps = closing_gaps(sling);
                    if !gaps.contains(&gap) {
                        return Err(refuse(format!(
                            "K is {gap:.4} m above pad {:?}: the hook closes from {:.4} to {:.4} m below K (lower first)",
                            pad.name,
                            gaps.start(),
                            gaps.end()
                        )));
                    }
                    faults.push(ScheduledFault {
                        fault: Fault::Pick {
                            kg: pick.actual_kg,
                            spill_kg_s: pick.spill_kg_s,
                        },
                        t,
                    });
                    hook = Some(kg);
                    picked_at = Some(i);
                    hold = PICK_DWELL_S;
                }
                Leg::Place => {
                    let Some(kg) = hook else {
                        return Err(refuse(
                            "nothing on the hook to place (a place before a pick)".into(),
                        ));
                    };
                    let Some((pad, surface)) = self.pad_under(&p) else {
                        return Err(refuse(format!(
                            "no pad under K at ({:.4}, {:.4}) to place on",
                            p.x, p.y
                        )));
                    };
                    let hang = surface - (p.z + sling + kg * gravity / SLING_STIFFNESS);
                    if hang > 0.0 {
                        return Err(refuse(format!(
                            "the payload would hang {hang:.4} m above pad {:?} (lower first)",
                            pad.name
                        )));
                    }
                    hold = PLACE_DWELL_S;
                    faults.push(ScheduledFault {
                        fault: Fault::Release,
                        t: t + hold,
                    });
                    places.push(PlannedPlace {
                        leg: i,
                        pick_leg: picked_at.take().unwrap_or(i),
                        pad: pad.name.clone(),
                        target: [p.x, p.y],
                        kg,
                    });
                    hook = None;
                }
            }
            // A rest-to-rest move's duration at peak speed `v` and acceleration `acc`, in whole
            // sampling steps (so that the legs' ends fall on the samples). A joint move's path is
            // taken as π/2 times its chord: the length of a half circle on it.
            let scale = if joint_move {
                std::f64::consts::FRAC_PI_2
            } else {
                1.0
            };
            let span = |a: Vec3, b: Vec3, v: f64, acc: f64| {
                let d = scale * (b - a).norm();
                let s = (MIN_JERK_PEAK_SPEED * d / v)
                    .max((MIN_JERK_PEAK_ACCEL * d / acc).sqrt())
                    .max(MIN_MOVE_S);
                (s / TASK_DT).ceil() * TASK_DT
            };
            if let Some(a) = approach {
                t += span(p, a, self.speed_m_s, self.accel_m_s2);
                waypoints.push(TaskWaypoint { t, p: a });
                joint.push(false);
                t += span(a, target, SET_DOWN_SPEED_M_S, self.accel_m_s2);
            } else if target != p {
                t += span(p, target, self.speed_m_s, self.accel_m_s2);
            }
            if hold > 0.0 {
                t += hold;
            }
            if !(t <= max_s) {
                return Err(MissionError::TooLong {
                    duration_s: t,
                    max_s,
                    control_hz,
                });
            }
            if t > t0 {
                waypoints.push(TaskWaypoint { t, p: target });
                joint.push(joint_move);
            }
            p = target;
            legs.push(PlannedLeg {
                leg: *leg,
                line: *line,
                t0,
                t1: t,
            });
        }
        Ok(Plan {
            name: self.name.clone(),
            branch: self.branch,
            waypoints,
            joint,
            legs,
            faults,
            places,
            terrain,
            gravity,
            control_hz,
        })
    }
}

/// A leg with its time span in the plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedLeg {
    /// The leg.
    pub leg: Leg,
    /// Its line in the file.
    pub line: usize,
    /// Its start (s).
    pub t0: f64,
    /// Its end (s).
    pub t1: f64,
}

/// A place in the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedPlace {
    /// Index of the place's leg.
    pub leg: usize,
    /// Index of the pick's leg.
    pub pick_leg: usize,
    /// The pad it sets the payload on.
    pub pad: String,
    /// Where the payload is to be set down: K's (x, y) at the place (m, in {G}).
    pub target: [f64; 2],
    /// The payload's mass (kg).
    pub kg: f64,
}

/// A mission checked and timed ([`Mission::plan`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The mission's name.
    pub name: String,
    /// Its branch (`None`: the first that flies it).
    pub branch: Option<Branch>,
    /// K's waypoints (rest-to-rest moves between them).
    pub waypoints: Vec<TaskWaypoint>,
    /// Per segment between two waypoints: whether it is a joint move ([`PathKind::Joint`]).
    pub joint: Vec<bool>,
    /// The legs with their times.
    pub legs: Vec<PlannedLeg>,
    /// The picks and releases.
    pub faults: Vec<ScheduledFault>,
    /// The places.
    pub places: Vec<PlannedPlace>,
    /// The pads.
    pub terrain: Terrain,
    /// Gravity (m/s²).
    pub gravity: f64,
    /// Control rate (Hz) the plan was bounded for.
    pub control_hz: f64,
}

impl Plan {
    /// The run of this plan on `crane` with `profile`, `seed` and the supervisor on if
    /// `supervise`: K's path through the inverse kinematics on the plan's branch (refused naming
    /// the time, point and reason where it leaves the reach or Ω_s, or needs a branch change), no
    /// fixed payload at K, the plan's pads, picks and releases.
    pub fn spec(
        &self,
        crane: &Arc<CraneModel>,
        profile: ProfileKind,
        seed: u64,
        supervise: bool,
        law: impl Into<LawSpec>,
    ) -> Result<(RunSpec, Branch), MissionError> {
        let (trajectory, branch) = moves(
            &crane.geometry.points,
            &crane.envelope,
            &self.waypoints,
            &self.joint,
            self.branch,
        )?;
        let scenario = Scenario::new(0.0, self.gravity, None)?.with_terrain(self.terrain);
        let spec = RunSpec::builder(
            Arc::clone(crane),
            ReferenceSpec::Trajectory {
                name: self.name.clone(),
                trajectory: Arc::new(trajectory),
            },
        )
        .profile(profile)
        .scenario(scenario)
        .faults(self.faults.clone())
        .outputs(RunOutputs {
            structure_loads: true,
            ..RunOutputs::default()
        })
        .seed(seed)
        .supervise(supervise)
        .overload_guard(supervise)
        .law(law)
        .build()?;
        Ok((spec, branch))
    }
}

/// Per leg, as flown.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LegReport {
    /// The leg's kind.
    pub kind: String,
    /// Its line in the file.
    pub line: usize,
    /// Its start (s).
    pub t0_s: f64,
    /// Its duration (s).
    pub duration_s: f64,
    /// K's largest distance from its desired position (mm).
    pub k_error_max_mm: f64,
    /// K's mean distance from its desired position (mm).
    pub k_error_mean_mm: f64,
    /// The smallest cable tension (N).
    pub tension_min_n: f64,
    /// The smallest margin of θ inside Ω_s (deg).
    pub omega_s_margin_min_deg: f64,
    /// The largest sling tension (N): the hook load; 0 with the hook empty.
    pub hook_load_max_n: f64,
    /// The true mass on the hook at the leg's end (kg), if any.
    pub payload_kg: Option<f64>,
    /// The crane's estimate of the payload at the leg's end (kg): from the tension readings and
    /// encoders only ([`lsms_control::payload`]); exact at rest, with the links' accelerations in
    /// it in motion.
    pub payload_estimate_kg: Option<f64>,
    /// The largest force at the kingpost's base (N), [`lsms_twin::twin::loads`].
    pub base_force_max_n: f64,
    /// The largest moment at the kingpost's base (N m): what the base must carry.
    pub base_moment_max_n_m: f64,
    /// The estimate's largest error (% of the true mass, which a spilling payload loses) over the
    /// leg's ticks on which the payload has hung free of its pad for [`ESTIMATE_SETTLE_S`] or more:
    /// how the estimate tracks it in motion; `None` if there are none.
    pub payload_estimate_error_max_pct: Option<f64>,
}

/// How long (s) after a payload leaves its pad the estimate's in-flight error counts: 4 time
/// constants of the estimator's filter (0.5 s) and the lift-off's swing.
pub const ESTIMATE_SETTLE_S: f64 = 2.0;

/// Per place, as flown.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaceReport {
    /// 1-based index of the place's leg.
    pub leg: usize,
    /// The pad.
    pub pad: String,
    /// The target (x, y) (m, in {G}).
    pub target_m: [f64; 2],
    /// Where the payload's lifting point was when the hook opened (m, in {G}); `None` if the run
    /// stopped before.
    pub released_at_m: Option<[f64; 3]>,
    /// Horizontal distance of the payload from the target at the release (mm).
    pub placement_error_mm: Option<f64>,
    /// The payload's true mass (kg) when it was set down (less than picked if it spilled).
    pub payload_kg: f64,
    /// The mass the mission declared at its pick (kg).
    pub declared_kg: f64,
    /// What the paper's bounds allow K at the place: the ultimate bounds of Theorem 1 (waist) and
    /// Theorem 2 (shoulder–elbow) for the profile's disturbances and the mission's largest
    /// ‖θ̇_d‖, ‖(b0, b12)‖, through the largest singular value of K's Jacobian at the place's pose
    /// (mm); 0 on the ideal profile.
    pub theorem_bound_mm: f64,
    /// The crane's estimate of it (kg) from its tension readings and encoders
    /// ([`lsms_control::payload`]) at the end of the leg before the place's lowering (the carry's
    /// end, at rest); `None` without a reading.
    pub payload_estimate_kg: Option<f64>,
}

/// The report of a mission (`lsms mission --json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MissionReport {
    /// [`MISSION_SCHEMA`].
    pub schema: String,
    /// The mission's name.
    pub mission: String,
    /// The profile.
    pub profile: String,
    /// The branch it starts on (`plus` or `minus`; a joint move may change it).
    pub branch: String,
    /// The control law and its parameters (`paper`, `l1 (…)`, `integral (…)`).
    pub law: String,
    /// Simulated duration (s).
    pub duration_s: f64,
    /// Whether the run flew to its end.
    pub completed: bool,
    /// Why it stopped early, if it did.
    pub error: Option<String>,
    /// Why the supervisor held the crane, if it did (the mission then stops where it was held).
    pub held: Option<String>,
    /// The picks, releases and the supervisor's detections, in time order.
    pub events: Vec<EventSummary>,
    /// Per leg.
    pub legs: Vec<LegReport>,
    /// Per place.
    pub places: Vec<PlaceReport>,
    /// K's largest error over the mission (mm).
    pub k_error_max_mm: f64,
    /// The largest moment at the kingpost's base over the mission (N m).
    pub base_moment_max_n_m: f64,
    /// Wall time of the flight (s).
    pub wall_s: f64,
}

/// The mission's statistics, gathered tick by tick.
struct Watch<'a> {
    plan: &'a Plan,
    crane: &'a CraneModel,
    estimator: Option<PayloadEstimator>,
    leg: usize,
    stats: Vec<LegStats>,
    /// The estimate at the end of each leg.
    estimate_at_end: Vec<Option<f64>>,
    /// The last hooked payload seen, per place (its position just before the release).
    released: Vec<Option<([f64; 3], f64)>>,
    /// The place whose release comes next.
    next_place: usize,
    last_hooked: Option<([f64; 3], f64)>,
    /// The true mass on the hook at the end of each leg.
    mass_at_end: Vec<Option<f64>>,
    /// The loads per tick, when they are logged.
    loads: Vec<LoadRow>,
    log: bool,
    /// Since when (s) the payload on the hook has hung free of its pad, if it does.
    airborne_since: Option<f64>,
}

#[derive(Clone, Copy)]
struct LegStats {
    n: usize,
    sum: f64,
    max: f64,
    tension_min: f64,
    margin_min: f64,
    hook_max: f64,
    base_force_max: f64,
    base_moment_max: f64,
    /// The largest |estimate − true mass| / true mass over the ticks the payload has hung free for
    /// at least [`ESTIMATE_SETTLE_S`].
    estimate_error_max: Option<f64>,
}

impl Default for LegStats {
    fn default() -> Self {
        LegStats {
            n: 0,
            sum: 0.0,
            max: 0.0,
            tension_min: f64::INFINITY,
            margin_min: f64::INFINITY,
            hook_max: 0.0,
            base_force_max: 0.0,
            base_moment_max: 0.0,
            estimate_error_max: None,
        }
    }
}

impl Observer for Watch<'_> {
    fn tick(&mut self, tick: &Tick, plant: &dyn Plant) {
        let legs = &self.plan.legs;
        while self.leg + 1 < legs.len() && tick.t >= legs[self.leg].t1 {
            self.estimate_at_end[self.leg] = self.estimator.as_ref().and_then(|e| e.estimate());
            self.mass_at_end[self.leg] = self.last_hooked.map(|(_, kg)| kg);
            self.leg += 1;
        }
        let pts = &self.crane.geometry.points;
        let e = (forward_kinematics(pts, &tick.theta).k - forward_kinematics(pts, &tick.theta_d).k)
            .norm();
        let s = &mut self.stats[self.leg];
        s.n += 1;
        s.sum += e;
        s.max = s.max.max(e);
        s.tension_min = s.tension_min.min(tick.tension[0].min(tick.tension[1]));
        s.margin_min = s.margin_min.min(self.crane.envelope.margin(&tick.theta));
        let hooked = plant.hooked();
        s.hook_max = s.hook_max.max(hooked.map_or(0.0, |h| h.sling_tension));
        if let Some(l) = plant.structure_loads() {
            s.base_force_max = s.base_force_max.max(l.joint[0].force.norm());
            s.base_moment_max = s.base_moment_max.max(l.joint[0].moment.norm());
            if self.log {
                self.loads.push(LoadRow {
                    t: tick.t,
                    joint: l.joint,
                    hook_n: hooked.map_or(0.0, |h| h.sling_tension),
                });
            }
        }
        // A place's release is at the first tick at or after its leg's end: the payload as seen
        // at the tick before.
        let now = hooked.map(|h| ([h.position.x, h.position.y, h.position.z], h.kg));
        if let (None, Some(at)) = (now, self.last_hooked) {
            if let Some(slot) = self.released.get_mut(self.next_place) {
                *slot = Some(at);
            }
            self.next_place += 1;
        }
        self.last_hooked = now;
        if let Some(est) = &mut self.estimator {
            est.update(&plant.observe_tick().readings);
        }
        // The estimate against the true mass while the payload hangs free, once settled.
        match hooked.filter(|h| h.lifted && h.pad_force == 0.0) {
            Some(h) => {
                let since = *self.airborne_since.get_or_insert(tick.t);
                let estimate = self.estimator.as_ref().and_then(|e| e.estimate());
                if let (true, Some(m)) = (tick.t - since >= ESTIMATE_SETTLE_S, estimate) {
                    let err = (m - h.kg).abs() / h.kg;
                    let s = &mut self.stats[self.leg];
                    s.estimate_error_max = Some(s.estimate_error_max.map_or(err, |e| e.max(err)));
                }
            }
            None => self.airborne_since = None,
        }
    }
}

/// The loads on the structure at one control tick of a mission (N, N m, in {G}).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadRow {
    /// Time (s).
    pub t: f64,
    /// Base on kingpost (the kingpost's base), kingpost on arm, arm on forearm: force and moment
    /// about the joint's origin ([`lsms_twin::twin::loads`]).
    pub joint: [lsms_twin::twin::loads::Wrench; 3],
    /// The sling's tension: the hook load (N; 0 with the hook empty).
    pub hook_n: f64,
}

/// The columns of [`loads_csv`].
pub const LOAD_COLUMNS: [&str; 20] = [
    "t",
    "base_fx_n",
    "base_fy_n",
    "base_fz_n",
    "base_mx_n_m",
    "base_my_n_m",
    "base_mz_n_m",
    "shoulder_fx_n",
    "shoulder_fy_n",
    "shoulder_fz_n",
    "shoulder_mx_n_m",
    "shoulder_my_n_m",
    "shoulder_mz_n_m",
    "elbow_fx_n",
    "elbow_fy_n",
    "elbow_fz_n",
    "elbow_mx_n_m",
    "elbow_my_n_m",
    "elbow_mz_n_m",
    "hook_n",
];

/// The loads of a mission's ticks as CSV ([`LOAD_COLUMNS`], {G}: z down).
pub fn loads_csv(rows: &[LoadRow]) -> String {
    use lsms_model::table::{csv_text, Fixed};
    let v = |x: nalgebra::Vector3<f64>| [x.x, x.y, x.z].map(|c| Fixed(c, 4));
    csv_text(
        LOAD_COLUMNS,
        rows.iter().map(|r| {
            (
                Fixed(r.t, 4),
                r.joint.map(|w| [v(w.force), v(w.moment)]),
                Fixed(r.hook_n, 4),
            )
        }),
    )
}

/// A mission flown ([`fly`]): its report, the flight, and the loads on the structure per control
/// tick (when the tick log was kept).
pub struct MissionRun {
    /// The report.
    pub report: MissionReport,
    /// The flight (its tick log when kept).
    pub flight: Flight,
    /// The loads per control tick (empty without the tick log).
    pub loads: Vec<LoadRow>,
}

/// Fly `plan` as `spec` (from [`Plan::spec`], on `branch`) with its law (`RunSpec::law`: the
/// paper's unless the plan asked for another), keeping the tick log and the loads per tick if
/// `log`; `observer` sees every tick too (a recorder, a progress bar).
pub fn fly(
    plan: &Plan,
    spec: &RunSpec,
    branch: Branch,
    observer: &mut dyn Observer,
    log: bool,
) -> Result<MissionRun, MissionError> {
    let crane = spec.crane();
    // The estimator believes in the pulleys the twin flies (the ideal profile's point pulleys).
    let estimator = crane
        .payload_estimator_for(plan.gravity, 0.5, spec.twin_options().pulley_radius)
        .ok();
    let mut watch = Watch {
        plan,
        crane,
        estimator,
        leg: 0,
        stats: vec![LegStats::default(); plan.legs.len()],
        estimate_at_end: vec![None; plan.legs.len()],
        mass_at_end: vec![None; plan.legs.len()],
        loads: Vec::with_capacity(if log {
            (plan.legs.last().map_or(0.0, |l| l.t1) * plan.control_hz) as usize + 2
        } else {
            0
        }),
        log,
        airborne_since: None,
        released: vec![None; plan.places.len()],
        next_place: 0,
        last_hooked: None,
    };
    let mut law = spec.law();
    let law_name = law.describe();
    let wall = std::time::Instant::now();
    let flight: Flight = {
        let mut both = crate::runner::FanOut(vec![&mut watch, observer]);
        spec.clone()
            .with_outputs(RunOutputs {
                tick_log: log,
                ..spec.outputs()
            })
            .fly(&mut *law, &mut both)?
    };
    let wall_s = wall.elapsed().as_secs_f64();
    // The last leg ends with the run.
    let last = watch.leg;
    watch.estimate_at_end[last] = watch.estimator.as_ref().and_then(|e| e.estimate());
    watch.mass_at_end[last] = watch.last_hooked.map(|(_, kg)| kg);
    let legs: Vec<LegReport> = plan
        .legs
        .iter()
        .zip(&watch.stats)
        .enumerate()
        .map(|(k, (l, s))| LegReport {
            kind: l.leg.kind().into(),
            line: l.line,
            t0_s: l.t0,
            duration_s: l.t1 - l.t0,
            k_error_max_mm: 1e3 * s.max,
            k_error_mean_mm: if s.n > 0 {
                1e3 * s.sum / s.n as f64
            } else {
                f64::NAN
            },
            tension_min_n: s.tension_min,
            omega_s_margin_min_deg: s.margin_min.to_degrees(),
            hook_load_max_n: s.hook_max,
            payload_kg: watch.mass_at_end[k],
            payload_estimate_kg: watch.mass_at_end[k].and(watch.estimate_at_end[k]),
            base_force_max_n: s.base_force_max,
            base_moment_max_n_m: s.base_moment_max,
            payload_estimate_error_max_pct: s.estimate_error_max.map(|e| 100.0 * e),
        })
        .collect();
    // The paper's ultimate bounds for this flight's disturbances and its largest ‖θ̇_d‖.
    let path = spec.path();
    let (t_start, t_end) = (path.start_time(), path.end_time());
    let n = ((t_end - t_start) / TASK_DT).ceil().max(1.0) as usize;
    let theta_d_bar = (0..=n)
        .map(|k| {
            let d = path.sample(t_start + (t_end - t_start) * k as f64 / n as f64);
            d.theta_dot[1].hypot(d.theta_dot[2])
        })
        .fold(0.0, f64::max);
    let (t1, t2) = crate::profile::theorem_bounds(
        crane,
        spec.belief().controller(),
        spec.profile(),
        theta_d_bar,
    );
    let joint_bound = t1.ultimate_bound.hypot(t2.ultimate_bound);
    let places = plan
        .places
        .iter()
        .zip(&watch.released)
        .map(|(p, at)| {
            let pose = path.sample(plan.legs[p.leg].t0).theta;
            let sigma_max = lsms_control::ik::jacobian(&crane.geometry.points, &pose)
                .singular_values()
                .max();
            // The estimate at the end of the last leg between the pick and the place that does not
            // lower K (the carry's end, at rest before the set-down).
            let before = (p.pick_leg + 1..p.leg)
                .rev()
                .find(|&k| !matches!(plan.legs[k].leg, Leg::Lower(_)));
            PlaceReport {
                leg: p.leg + 1,
                pad: p.pad.clone(),
                target_m: p.target,
                released_at_m: at.map(|(p, _)| p),
                placement_error_mm: at
                    .map(|(a, _)| 1e3 * (a[0] - p.target[0]).hypot(a[1] - p.target[1])),
                payload_kg: at.map_or(p.kg, |(_, kg)| kg),
                declared_kg: p.kg,
                theorem_bound_mm: 1e3 * sigma_max * joint_bound,
                payload_estimate_kg: before.and_then(|k| watch.estimate_at_end[k]),
            }
        })
        .collect();
    let k_error_max_mm = legs.iter().map(|l| l.k_error_max_mm).fold(0.0, f64::max);
    let base_moment_max_n_m = legs
        .iter()
        .map(|l| l.base_moment_max_n_m)
        .fold(0.0, f64::max);
    let run = &flight.run;
    let held = run
        .events
        .iter()
        .rev()
        .find_map(|e| match e {
            crate::runner::LoopEvent::Detected { t, detection } => Some((*t, *detection)),
            _ => None,
        })
        .filter(|(_, d)| !matches!(d, crate::supervisor::Detection::Resumed { .. }))
        .map(|(t, d)| format!("t = {t:.3} s: {d}"));
    let report = MissionReport {
        schema: MISSION_SCHEMA.into(),
        mission: plan.name.clone(),
        profile: match spec.profile() {
            ProfileKind::Ideal => "ideal",
            ProfileKind::Hardware => "hardware",
        }
        .into(),
        branch: match branch {
            Branch::Plus => "plus",
            Branch::Minus => "minus",
        }
        .into(),
        law: law_name,
        duration_s: plan.legs.last().map_or(0.0, |l| l.t1),
        // A run the supervisor ended holding (an overload, a cut cable) did not complete its
        // mission; one it recovered from (a slack cable taut again) did.
        completed: run.error.is_none() && held.is_none(),
        error: run.error.as_ref().map(|e| e.to_string()),
        held,
        events: run.events.iter().map(EventSummary::from).collect(),
        legs,
        places,
        k_error_max_mm,
        base_moment_max_n_m,
        wall_s,
    };
    Ok(MissionRun {
        report,
        flight,
        loads: watch.loads,
    })
}
