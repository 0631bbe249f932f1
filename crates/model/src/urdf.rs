//! Loading an LSMS crane from URDF: the controller's geometry (Assumption 2, Eq. 13), the safe envelope
//! Ω_s (joint limits), masses, pulleys, and the `<lsms>` extension element with the cable routing.
//!
//! The URDF is the one source of geometry: points A–K are the origins of the fixed joints that attach
//! the links `point_A` … `point_K`; the shoulder joint hangs from `point_C` and the elbow from `point_G`.
//!
//! The text is checked once, before anything is read from it, and refused with a one-line error
//! naming the element, the attribute and the value: the document as written (roxmltree: depth,
//! node count, root, unique links, joints, materials and extension elements, a kinematic tree
//! rooted at `base`, every token of a number attribute), then the model (points in the crane
//! plane, joint limits, masses, inertias, the `<lsms>` values inside their plausible ranges).

use lsms_control::trajectory::Limits;
use lsms_control::{
    Actuation, AnalyticModel, Cable, CranePoints, Geometry, Point, Pulley, SafeEnvelope,
    TransitionError, Vec3,
};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Error while loading a crane model; its message names the element or value at fault.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// urdf-rs rejected the document.
    #[error("invalid URDF: {0}")]
    Urdf(String),
    /// An element the project needs is absent.
    #[error("URDF lacks {0}")]
    Missing(String),
    /// A number is NaN or infinite.
    #[error("{element}: non-finite value {value}")]
    NonFinite {
        /// The element and attribute.
        element: String,
        /// The value as parsed.
        value: f64,
    },
    /// An element is present but not of the form the project needs.
    #[error("{element}: {message}")]
    Invalid {
        /// The element.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// The geometry has no transition solution (Eq. 4–12).
    #[error("geometry: {0}")]
    Transition(#[from] TransitionError),
}

/// Mass properties of one link from its `<inertial>` (in the link's frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, in the inertial frame (kg m²): ixx, iyy, izz, ixy, ixz, iyz.
    pub inertia: [f64; 6],
    /// Orientation of the inertial frame (roll, pitch, yaw) in the link frame.
    pub rpy: [f64; 3],
}

/// Whether a pulley always carries its cable or only when the taut path would cut into it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PulleyRouting {
    /// Threaded: always in the path (F).
    Always,
    /// A spreader: in the path only while the cable rests on it (D, H, I).
    Optional,
}

/// One pulley of a cable's routing.
#[derive(Clone, Debug, PartialEq)]
pub struct PulleySpec {
    /// The pulley (D, F, H, I).
    pub point: Pulley,
    /// Radius of the pulley's collision cylinder (m).
    pub radius: f64,
    /// Always or optional contact.
    pub contact: PulleyRouting,
}

/// A cable from the `<lsms>` extension: spool, routing, and material.
#[derive(Clone, Debug, PartialEq)]
pub struct CableSpec {
    /// The cable (A or B).
    pub name: Cable,
    /// The spool exit point (A or B).
    pub spool: Point,
    /// Pulleys in routing order.
    pub pulleys: Vec<PulleySpec>,
    /// The attachment point (E or J).
    pub attach: Point,
    /// Spool radius r (m), Eq. (13).
    pub spool_radius: f64,
    /// Gear ratio i (spool rad per motor rad), Eq. (13).
    pub gear_ratio: f64,
    /// Axial rigidity EA (N).
    pub ea: f64,
    /// Axial damping per unit strain rate (N s).
    pub damping: f64,
    /// Mass per length (kg/m).
    pub mass_per_length: f64,
    /// Motor speed limit (rad/s).
    pub motor_max_speed: f64,
    /// Motor acceleration limit (rad/s²).
    pub motor_max_accel: f64,
}

/// The waist drive from the `<lsms>` extension.
#[derive(Clone, Debug, PartialEq)]
pub struct WaistSpec {
    /// Gear ratio i_0 (joint rad per motor rad), Eq. (18).
    pub gear_ratio: f64,
    /// Motor speed limit (rad/s).
    pub motor_max_speed: f64,
    /// Motor acceleration limit (rad/s²).
    pub motor_max_accel: f64,
}

/// A sensor from the `<lsms>` extension, in the unit of what it measures: a joint encoder
/// (`<encoder joint noise quantum rate latency>`, rad), a motor encoder (`<motor_encoder motor …>`,
/// rad of the motor shaft) or a load cell (`<load_cell cable …>`, N): what the crane's sensor
/// delivers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EncoderSpec {
    /// Noise σ of a reading (rad): what is left of the encoder's and the state estimator's errors.
    pub noise: f64,
    /// Quantum q of a reading (rad): 2π/2ⁿ for an n-bit absolute encoder; 0 = none.
    pub quantum: f64,
    /// Sample rate (Hz).
    pub rate_hz: f64,
    /// Latency (s) from the sample to the controller.
    pub latency_s: f64,
}

impl EncoderSpec {
    /// The LSMS-L35's joint encoders, when a URDF declares none: 16-bit absolute encoders (quantum
    /// 2π/65536 ≈ 0.0055°) with 0.005° of noise, sampled at the 400 Hz control rate, no latency.
    pub const L35: EncoderSpec = EncoderSpec {
        noise: 0.005 * std::f64::consts::PI / 180.0,
        quantum: std::f64::consts::TAU / 65536.0,
        rate_hz: 400.0,
        latency_s: 0.0,
    };
}

impl EncoderSpec {
    /// The LSMS-L35's motor encoders (waist, A, B), when a URDF declares none: incremental
    /// encoders on the motor shafts, 2¹⁷ counts per turn on the waist and 2¹³ on the spool motors,
    /// sampled at the 400 Hz control rate without noise or latency. A speed reading is the
    /// difference of two samples over the period, σ_ω = q/(√6 T): 7.8·10⁻³ and 0.125 rad/s.
    pub const L35_MOTORS: [EncoderSpec; 3] = [
        EncoderSpec {
            noise: 0.0,
            quantum: std::f64::consts::TAU / 131072.0,
            rate_hz: 400.0,
            latency_s: 0.0,
        },
        EncoderSpec {
            noise: 0.0,
            quantum: std::f64::consts::TAU / 8192.0,
            rate_hz: 400.0,
            latency_s: 0.0,
        },
        EncoderSpec {
            noise: 0.0,
            quantum: std::f64::consts::TAU / 8192.0,
            rate_hz: 400.0,
            latency_s: 0.0,
        },
    ];

    /// The LSMS-L35's load cells at the spools (A, B), when a URDF declares none: exact readings at
    /// the 400 Hz control rate (what the supervisor and the integral term's slack freeze read).
    pub const L35_LOAD_CELL: EncoderSpec = EncoderSpec {
        noise: 0.0,
        quantum: 0.0,
        rate_hz: 400.0,
        latency_s: 0.0,
    };

    /// Whether the sensor delivers the quantity itself: no noise, no quantum, no latency, sampled
    /// at least at `control_hz`.
    pub fn is_exact(&self, control_hz: f64) -> bool {
        self.noise == 0.0
            && self.quantum == 0.0
            && self.latency_s == 0.0
            && self.rate_hz >= control_hz
    }
}

/// Largest noise or quantum (N) a load cell declaration may have.
pub const MAX_LOAD_CELL_NOISE_N: f64 = 1000.0;

/// Most latency (s) an encoder declaration may have.
pub const MAX_ENCODER_LATENCY_S: f64 = 1.0;
/// Highest sample rate (Hz) an encoder declaration may have (the highest physics rate).
pub const MAX_ENCODER_RATE_HZ: f64 = 100_000.0;

/// A crane loaded from URDF: everything the controller and the twin read from the file.
#[derive(Clone, Debug)]
pub struct CraneModel {
    /// Model name from the extension (e.g. LSMS-L35).
    pub name: String,
    /// The file it came from, if any.
    pub source: Option<PathBuf>,
    /// The URDF as parsed by urdf-rs (visuals, collisions, inertials).
    pub robot: urdf_rs::Robot,
    /// Points A–K and actuation (Assumption 2, Eq. 13).
    pub geometry: Geometry,
    /// Ω_s from the joint limits of waist, shoulder, elbow.
    pub envelope: SafeEnvelope,
    /// Joint rate and acceleration limits (URDF `<limit velocity acceleration>`) for trajectories.
    pub limits: Limits,
    /// Inertia of kingpost, arm, forearm.
    pub links: [LinkInertia; 3],
    /// Cables A and B.
    pub cables: [CableSpec; 2],
    /// The joint encoders of waist, shoulder and elbow (`<lsms><encoder>`; [`EncoderSpec::L35`]
    /// where none is declared).
    pub encoders: [EncoderSpec; 3],
    /// The motor encoders of waist, A and B (`<lsms><motor_encoder>`; [`EncoderSpec::L35_MOTORS`]
    /// where none is declared), from which the motor speed readings are differenced.
    pub motor_encoders: [EncoderSpec; 3],
    /// The load cells of cables A and B at their spools (`<lsms><load_cell>`;
    /// [`EncoderSpec::L35_LOAD_CELL`] where none is declared).
    pub load_cells: [EncoderSpec; 2],
    /// The waist drive.
    pub waist: WaistSpec,
    /// The crane's rated load (`<lsms><rated_load kg gravity>`), if declared: the most a mission
    /// may pick.
    pub rated_load: Option<RatedLoad>,
    /// The end effector the inverse kinematics and missions place (`<lsms><end_effector>`): K, or
    /// a hook hung below K; K where none is declared.
    pub end_effector: EndEffector,
}

/// Shortest sling (m) between K and a hooked payload's lifting point when the end effector is K
/// itself: the hook closed right on K.
pub const K_SLING_M: f64 = 0.02;

/// Longest hook drop below K (m) a crane may declare: a bound on the rigging, a few of the
/// family's largest reach.
pub const MAX_HOOK_DROP_M: f64 = 20.0;

/// The point the crane places (`<lsms><end_effector point="K"/>` or
/// `<end_effector point="hook" below_k="…"/>`): K, the forearm's tip, or a hook hung on a sling
/// below K, which hangs plumb at rest: the hook point is K + d ẑ in {G} (z is down), so its
/// inverse kinematics is K's at the target less d ẑ and its Jacobian is K's.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum EndEffector {
    /// K itself; a hooked payload hangs [`K_SLING_M`] below it.
    #[default]
    K,
    /// A hook whose lifting point hangs `below_k_m` (m, in [[`K_SLING_M`], [`MAX_HOOK_DROP_M`]])
    /// below K; a hooked payload hangs there.
    Hook {
        /// The sling's length from K to the hook's lifting point (m).
        below_k_m: f64,
    },
}

impl EndEffector {
    /// How far below K the end effector is at rest (m): 0 for K, d for a hook.
    pub fn below_k_m(&self) -> f64 {
        match self {
            EndEffector::K => 0.0,
            EndEffector::Hook { below_k_m } => *below_k_m,
        }
    }

    /// The sling's rest length between K and a hooked payload's lifting point (m): [`K_SLING_M`]
    /// for K, the hook's drop for a hook.
    pub fn sling_m(&self) -> f64 {
        match self {
            EndEffector::K => K_SLING_M,
            EndEffector::Hook { below_k_m } => *below_k_m,
        }
    }

    /// K's position (m, in {G}) for the end effector at `p` at rest: p − d ẑ.
    pub fn k_for(&self, p: lsms_control::Vec3) -> lsms_control::Vec3 {
        p - lsms_control::Vec3::new(0.0, 0.0, self.below_k_m())
    }

    /// Its name in reports: `K`, or `hook 0.3 m below K`.
    pub fn describe(&self) -> String {
        match self {
            EndEffector::K => "K".into(),
            EndEffector::Hook { below_k_m } => format!("hook {below_k_m} m below K"),
        }
    }
}

/// A crane's rated load: a mass in the gravity it is rated for. What it may lift elsewhere weighs
/// the same: [`RatedLoad::capacity_kg`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RatedLoad {
    /// The rated mass (kg).
    pub kg: f64,
    /// The gravity it is rated in (m/s²; the Moon's, 1.62, unless declared).
    pub gravity_m_s2: f64,
}

impl RatedLoad {
    /// The most the crane may lift (kg) in `gravity` (m/s²): the rated weight over g (the rated
    /// mass in its own gravity; unbounded without gravity).
    pub fn capacity_kg(&self, gravity: f64) -> f64 {
        if gravity > 0.0 {
            self.kg * self.gravity_m_s2 / gravity
        } else {
            f64::INFINITY
        }
    }
}

/// The name of the fixed-joint link of a point: `point_X`.
pub fn point_link(point: Point) -> String {
    point.link_name()
}

fn finite(element: impl Into<String>, v: f64) -> Result<f64, ModelError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ModelError::NonFinite {
            element: element.into(),
            value: v,
        })
    }
}

fn finite3(element: &str, v: &[f64; 3]) -> Result<Vec3, ModelError> {
    for (k, x) in v.iter().enumerate() {
        finite(format!("{element}[{k}]"), *x)?;
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

fn joint_by_child<'a>(robot: &'a urdf_rs::Robot, child: &str) -> Option<&'a urdf_rs::Joint> {
    robot.joints.iter().find(|j| j.child.link == child)
}

fn joint_by_name<'a>(
    robot: &'a urdf_rs::Robot,
    name: &str,
) -> Result<&'a urdf_rs::Joint, ModelError> {
    robot
        .joints
        .iter()
        .find(|j| j.name == name)
        .ok_or_else(|| ModelError::Missing(format!("joint '{name}'")))
}

/// Largest deviation of a joint's origin rpy (rad) and axis from the frames of Eq. (1) that the
/// crane model accepts (the twin holds its joint axes to it too).
pub const FRAME_TOL: f64 = 1e-9;

fn near(a: &[f64; 3], b: &[f64; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < FRAME_TOL)
}

/// Largest joint rate, acceleration and effort limit of a revolute joint (rad/s, rad/s², N m).
pub const MAX_JOINT_LIMIT: f64 = 1e4;

/// Check a revolute joint's form: parent, child, origin and axis (the frames of Eq. 1), and its
/// limits: position within ±`bound` rad (±2π for the waist, ±π/2 for shoulder and elbow), lower
/// below upper, velocity, acceleration and effort positive and at most [`MAX_JOINT_LIMIT`]. The
/// acceleration limit is `<lsms><joint_limit acceleration>` (`ext_accel`, the URDF 1.0 form) or
/// URDF 1.2's `<limit acceleration>`; both may be given if they agree.
fn check_revolute(
    robot: &urdf_rs::Robot,
    name: &str,
    parent: &str,
    child: &str,
    rpy: [f64; 3],
    bound: f64,
    ext_accel: Option<f64>,
) -> Result<[f64; 4], ModelError> {
    let j = joint_by_name(robot, name)?;
    let el = format!("joint '{name}'");
    if !matches!(j.joint_type, urdf_rs::JointType::Revolute) {
        return Err(ModelError::Invalid {
            element: el,
            message: "must be revolute".into(),
        });
    }
    if j.parent.link != parent || j.child.link != child {
        return Err(ModelError::Invalid {
            element: el,
            message: format!(
                "must join parent '{parent}' to child '{child}' (has '{}' to '{}')",
                j.parent.link, j.child.link
            ),
        });
    }
    let xyz = finite3(&format!("{el} origin xyz"), &j.origin.xyz.0)?;
    let r = finite3(&format!("{el} origin rpy"), &j.origin.rpy.0)?;
    let axis = finite3(&format!("{el} axis"), &j.axis.xyz.0)?;
    if xyz.norm() > 1e-12
        || !near(&[r.x, r.y, r.z], &rpy)
        || !near(&[axis.x, axis.y, axis.z], &[0.0, 0.0, 1.0])
    {
        return Err(ModelError::Invalid {
            element: el,
            message: format!(
                "must have origin xyz 0 0 0, rpy {} {} {} and axis 0 0 1 (the frames of Eq. 1)",
                rpy[0], rpy[1], rpy[2]
            ),
        });
    }
    let lo = finite(format!("{el} limit lower"), j.limit.lower)?;
    let hi = finite(format!("{el} limit upper"), j.limit.upper)?;
    in_range(&format!("{el} limit lower"), lo, -bound, bound, "rad")?;
    in_range(&format!("{el} limit upper"), hi, -bound, bound, "rad")?;
    if !(lo < hi) {
        return Err(ModelError::Invalid {
            element: el,
            message: format!("limit lower {lo} must be below upper {hi}"),
        });
    }
    let rate = finite(format!("{el} limit velocity"), j.limit.velocity)?;
    // urdf-rs gives infinity for an omitted limit and for any limit of a URDF before 1.2.
    let urdf_accel = Some(j.limit.acceleration).filter(|a| a.is_finite());
    let accel = match (ext_accel, urdf_accel) {
        (Some(e), Some(u)) if e != u => {
            return Err(ModelError::Invalid {
                element: format!("{el} limit acceleration"),
                message: format!(
                    "is {u} here and {e} in <lsms><joint_limit joint=\"{name}\">: give it once"
                ),
            })
        }
        (Some(a), _) | (None, Some(a)) => a,
        (None, None) => {
            return Err(ModelError::Invalid {
                element: format!("{el} limit acceleration"),
                message: format!(
                    "must be given: <lsms><joint_limit joint=\"{name}\" acceleration=\"…\"/> (or URDF 1.2's <limit acceleration> with <robot version=\"1.2\">)"
                ),
            })
        }
    };
    for (what, v, unit) in [
        ("velocity", rate, "rad/s"),
        ("acceleration", accel, "rad/s²"),
        ("effort", j.limit.effort, "N m"),
    ] {
        let e = format!("{el} limit {what}");
        finite(e.clone(), v)?;
        if v <= 0.0 {
            return Err(ModelError::Invalid {
                element: e,
                message: format!("must be positive (is {v})"),
            });
        }
        in_range(&e, v, 0.0, MAX_JOINT_LIMIT, unit)?;
    }
    Ok([lo, hi, rate, accel])
}

/// Farthest a point A–K may lie from the origin of its carrier's frame, per coordinate (m).
pub const MAX_POINT_COORDINATE: f64 = 100.0;
/// Largest distance of a point from the crane plane where the paper's planar model needs it (m).
pub const PLANE_TOLERANCE: f64 = 1e-9;

/// A point A–K where the paper's model needs it: every coordinate within
/// ±[`MAX_POINT_COORDINATE`], and in the crane plane within [`PLANE_TOLERANCE`]: y = 0 in {0} for
/// A, B, C; z = 0 in {1} for D–G and in {2} for H–K.
fn check_point_placement(p: Point, el: &str, v: &Vec3) -> Result<(), ModelError> {
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        in_range(
            &format!("{el} origin xyz {axis}"),
            v[k],
            -MAX_POINT_COORDINATE,
            MAX_POINT_COORDINATE,
            "m",
        )?;
    }
    let (k, axis, frame) = match p.frame() {
        lsms_control::Joint::Waist => (1, "y", "{0}"),
        lsms_control::Joint::Shoulder => (2, "z", "{1}"),
        lsms_control::Joint::Elbow => (2, "z", "{2}"),
    };
    if v[k].abs() > PLANE_TOLERANCE {
        return Err(ModelError::Invalid {
            element: format!("{el} origin xyz"),
            message: format!(
                "point {p} is off the crane plane: {axis} = {} m in {frame} (must be 0 within {PLANE_TOLERANCE:e} m)",
                num(v[k])
            ),
        });
    }
    Ok(())
}

fn link_inertia(robot: &urdf_rs::Robot, name: &str) -> Result<LinkInertia, ModelError> {
    let link = robot
        .links
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| ModelError::Missing(format!("link '{name}'")))?;
    let i = &link.inertial;
    let el = format!("link '{name}' inertial");
    let mass = finite(format!("{el} mass"), i.mass.value)?;
    if mass <= 0.0 {
        return Err(ModelError::Invalid {
            element: el,
            message: format!("mass must be positive (is {mass})"),
        });
    }
    let com = finite3(&format!("{el} origin xyz"), &i.origin.xyz.0)?;
    for k in 0..3 {
        // The centre of mass lies within the crane's reach of the link frame.
        in_range(
            &format!("{el} origin xyz[{k}]"),
            com[k],
            -MAX_POINT_COORDINATE,
            MAX_POINT_COORDINATE,
            "m",
        )?;
    }
    let rpy = finite3(&format!("{el} origin rpy"), &i.origin.rpy.0)?;
    let t = &i.inertia;
    let inertia = [t.ixx, t.iyy, t.izz, t.ixy, t.ixz, t.iyz];
    for (k, v) in inertia.iter().enumerate() {
        finite(format!("{el} inertia[{k}]"), *v)?;
    }
    in_range(&format!("{el} mass"), mass, 1e-6, 1e5, "kg")?;
    check_inertia(&el, &inertia)?;
    Ok(LinkInertia {
        mass,
        com,
        inertia,
        rpy: [rpy.x, rpy.y, rpy.z],
    })
}

/// A number for a message: plain when moderate, in exponent form when tiny or huge.
fn num(v: f64) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) || !v.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `value` of `element` within its plausible range [lo, hi] (in `unit`), or an error naming both.
fn in_range(element: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, ModelError> {
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(ModelError::Invalid {
            element: element.to_string(),
            message: format!(
                "{} is outside the plausible range [{}, {}] {unit}",
                num(value),
                num(lo),
                num(hi)
            ),
        })
    }
}

/// An inertia tensor (ixx, iyy, izz, ixy, ixz, iyz) that a rigid body can have: symmetric positive
/// definite with principal moments satisfying the triangle inequality (each at most the sum of the
/// other two).
fn check_inertia(el: &str, i: &[f64; 6]) -> Result<(), ModelError> {
    let [ixx, iyy, izz, ixy, ixz, iyz] = *i;
    let m = nalgebra::Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let e = m.symmetric_eigenvalues();
    let (lo, hi) = (e.min(), e.max());
    let bad = |message: String| ModelError::Invalid {
        element: format!("{el} inertia"),
        message,
    };
    if !(lo > 0.0) || hi > 1e6 {
        return Err(bad(format!(
            "principal moments {:.3e}, {:.3e}, {:.3e} kg m² must be positive (and at most 1e6)",
            e[0], e[1], e[2]
        )));
    }
    let sum = e[0] + e[1] + e[2];
    if e.iter().any(|&x| x > sum - x + 1e-9 * sum) {
        return Err(bad(format!(
            "principal moments {:.3e}, {:.3e}, {:.3e} kg m² break the triangle inequality",
            e[0], e[1], e[2]
        )));
    }
    Ok(())
}

/// The radius of the collision cylinder of `point_X`.
fn pulley_radius(robot: &urdf_rs::Robot, point: Pulley) -> Result<f64, ModelError> {
    let name = point_link(point.point());
    let link = robot
        .links
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| ModelError::Missing(format!("link '{name}'")))?;
    for c in &link.collision {
        if let urdf_rs::Geometry::Cylinder { radius, .. } = c.geometry {
            let r = finite(format!("link '{name}' collision cylinder radius"), radius)?;
            if r < 0.0 {
                return Err(ModelError::Invalid {
                    element: format!("link '{name}' collision cylinder"),
                    message: format!("negative radius {r}"),
                });
            }
            // A pulley's radius: at most 1 m.
            return in_range(
                &format!("link '{name}' collision cylinder radius"),
                r,
                0.0,
                1.0,
                "m",
            );
        }
    }
    Err(ModelError::Missing(format!(
        "a collision cylinder on link '{name}' (pulley {point})"
    )))
}

fn attr_f64(node: roxmltree::Node, name: &str, what: &str) -> Result<f64, ModelError> {
    let raw = node
        .attribute(name)
        .ok_or_else(|| ModelError::Missing(format!("attribute '{name}' of {what}")))?;
    let v: f64 = raw.trim().parse().map_err(|_| ModelError::Invalid {
        element: format!("{what} attribute '{name}'"),
        message: format!("'{raw}' is not a number"),
    })?;
    finite(format!("{what} attribute '{name}'"), v)
}

fn attr_point(node: roxmltree::Node, name: &str, what: &str) -> Result<Point, ModelError> {
    let raw = node
        .attribute(name)
        .ok_or_else(|| ModelError::Missing(format!("attribute '{name}' of {what}")))?;
    raw.strip_prefix("point_")
        .and_then(|s| s.chars().next().filter(|_| s.len() == 1))
        .and_then(Point::from_letter)
        .ok_or_else(|| ModelError::Invalid {
            element: format!("{what} attribute '{name}'"),
            message: format!("'{raw}' is not a point link (point_A … point_K)"),
        })
}

/// Longest model name of `<lsms model>` (characters).
pub const MAX_MODEL_NAME_CHARS: usize = 64;

/// Index (0 waist, 1 shoulder, 2 elbow) of the joint an `<lsms>` element names in its `joint`
/// attribute, or an error naming the element and the value.
fn joint_index(n: Node) -> Result<usize, ModelError> {
    match n.attribute("joint") {
        Some("waist") => Ok(0),
        Some("shoulder") => Ok(1),
        Some("elbow") => Ok(2),
        other => Err(invalid(
            n,
            Some("joint"),
            format!(
                "'{}' is not a joint of the crane (waist, shoulder or elbow)",
                show(other.unwrap_or(""))
            ),
        )),
    }
}

/// The motors of `<motor_encoder motor>`, in the order of ω = (ω0, ω_A, ω_B).
const MOTORS: [&str; 3] = ["waist", "A", "B"];
/// The cables of `<load_cell cable>`.
const CABLES: [&str; 2] = ["A", "B"];

/// The index in `names` of `n`'s attribute `attr`, or an error naming the element and the value.
fn named_index(n: Node, attr: &str, names: &[&str]) -> Result<usize, ModelError> {
    let v = n.attribute(attr);
    names.iter().position(|x| Some(*x) == v).ok_or_else(|| {
        invalid(
            n,
            Some(attr),
            format!(
                "'{}' is not a {attr} of the crane ({})",
                show(v.unwrap_or("")),
                names.join(", ")
            ),
        )
    })
}

/// The `<lsms>` element: one `<waist>`, one `<cable name="A">` and one `name="B"`, nothing else;
/// in a cable only `<pulley>` and one `<attach>`.
fn check_extension_structure(ext: Node) -> Result<(), ModelError> {
    let mut waist: Option<Node> = None;
    let mut cables: [Option<Node>; 2] = [None, None];
    let mut joint_limits: [Option<Node>; 3] = [None, None, None];
    let mut encoders: [Option<Node>; 3] = [None, None, None];
    let mut motor_encoders: [Option<Node>; 3] = [None, None, None];
    let mut load_cells: [Option<Node>; 2] = [None, None];
    let mut rated_load: Option<Node> = None;
    let mut end_effector: Option<Node> = None;
    for n in elements(ext) {
        let slot = match (n.tag_name().name(), n.attribute("name")) {
            ("waist", _) => &mut waist,
            ("end_effector", _) => &mut end_effector,
            ("joint_limit", _) => &mut joint_limits[joint_index(n)?],
            ("encoder", _) => &mut encoders[joint_index(n)?],
            ("motor_encoder", _) => &mut motor_encoders[named_index(n, "motor", &MOTORS)?],
            ("load_cell", _) => &mut load_cells[named_index(n, "cable", &CABLES)?],
            ("rated_load", _) => &mut rated_load,
            ("cable", Some("A")) => &mut cables[0],
            ("cable", Some("B")) => &mut cables[1],
            ("cable", other) => {
                return Err(invalid(
                    n,
                    Some("name"),
                    format!(
                        "'{}' is not a cable of the crane (A or B)",
                        show(other.unwrap_or(""))
                    ),
                ))
            }
            (tag, _) => {
                return Err(invalid(
                    n,
                    None,
                    format!(
                    "unknown element <{}> in <lsms> (expected <waist>, <cable>, <joint_limit>, <encoder>, <motor_encoder>, <load_cell>, <rated_load> and <end_effector>)",
                    show(tag)
                ),
                ))
            }
        };
        if let Some(first) = slot {
            return Err(invalid(
                n,
                None,
                format!(
                    "declared twice (first at line {}); it may appear once",
                    line_of(*first)
                ),
            ));
        }
        *slot = Some(n);
        if n.has_tag_name("cable") {
            let mut attach: Option<Node> = None;
            for c in elements(n) {
                match c.tag_name().name() {
                    "pulley" => {}
                    "attach" => {
                        if let Some(first) = attach {
                            return Err(invalid(
                                c,
                                None,
                                format!(
                                    "a second <attach> (the first is at line {}); a cable has one end",
                                    line_of(first)
                                ),
                            ));
                        }
                        attach = Some(c);
                    }
                    tag => {
                        return Err(invalid(
                            c,
                            None,
                            format!(
                                "unknown element <{}> in a cable (expected <pulley> and <attach>)",
                                show(tag)
                            ),
                        ))
                    }
                }
            }
        }
    }
    if let Some(w) = waist {
        if let Some(j) = w.attribute("joint") {
            if j != "waist" {
                return Err(invalid(
                    w,
                    Some("joint"),
                    format!("'{}' must be 'waist'", show(j)),
                ));
            }
        }
    }
    if let Some(m) = ext.attribute("model") {
        if m.is_empty()
            || m.chars().count() > MAX_MODEL_NAME_CHARS
            || m.chars().any(char::is_control)
        {
            return Err(invalid(
                ext,
                Some("model"),
                format!(
                    "'{}' must be 1 to {MAX_MODEL_NAME_CHARS} characters, none of them a control character",
                    show(m)
                ),
            ));
        }
    }
    Ok(())
}

/// The `<lsms>` extension element of `doc`, its structure checked.
fn extension<'a, 'i>(doc: &'a roxmltree::Document<'i>) -> Result<Node<'a, 'i>, ModelError> {
    let ext = elements(doc.root_element())
        .find(|n| n.has_tag_name("lsms") && n.tag_name().namespace().is_none())
        .ok_or_else(|| ModelError::Missing("the <lsms> extension element".into()))?;
    check_extension_structure(ext)?;
    Ok(ext)
}

/// The joint acceleration limits of `<lsms><joint_limit joint acceleration>` (rad/s²) of waist,
/// shoulder and elbow, where given: URDF 1.0 has no `<limit acceleration>`, so a crane that ROS
/// tools load declares them here.
fn extension_accels(ext: Node) -> Result<[Option<f64>; 3], ModelError> {
    let mut out = [None; 3];
    for n in elements(ext).filter(|n| n.has_tag_name("joint_limit")) {
        let k = joint_index(n)?;
        let what = format!(
            "<joint_limit joint=\"{}\">",
            ["waist", "shoulder", "elbow"][k]
        );
        out[k] = Some(attr_f64(n, "acceleration", &what)?);
    }
    Ok(out)
}

/// The joint encoders of `<lsms><encoder joint noise quantum rate latency>` (SI: rad, rad, Hz, s)
/// of waist, shoulder and elbow, each checked: noise and quantum finite and ≥ 0 (at most 1°), the
/// rate in (0, [`MAX_ENCODER_RATE_HZ`]], the latency in [0, [`MAX_ENCODER_LATENCY_S`]];
/// [`EncoderSpec::L35`] for a joint without one.
fn extension_encoders(ext: Node) -> Result<[EncoderSpec; 3], ModelError> {
    let one_deg = 1f64.to_radians();
    let mut out = [EncoderSpec::L35; 3];
    extension_sensors(
        ext,
        "encoder",
        "joint",
        &["waist", "shoulder", "elbow"],
        (one_deg, "rad"),
        &mut out,
    )?;
    Ok(out)
}

/// The motor encoders of `<lsms><motor_encoder motor noise quantum rate latency>` (rad of the
/// motor shaft, Hz, s) of waist, A and B, checked as the joint encoders are (noise and quantum at
/// most 1 rad); [`EncoderSpec::L35_MOTORS`] for a motor without one.
fn extension_motor_encoders(ext: Node) -> Result<[EncoderSpec; 3], ModelError> {
    let mut out = EncoderSpec::L35_MOTORS;
    extension_sensors(
        ext,
        "motor_encoder",
        "motor",
        &MOTORS,
        (1.0, "rad"),
        &mut out,
    )?;
    Ok(out)
}

/// The load cells of `<lsms><load_cell cable noise quantum rate latency>` (N, Hz, s) of cables A
/// and B (noise and quantum at most [`MAX_LOAD_CELL_NOISE_N`]); [`EncoderSpec::L35_LOAD_CELL`]
/// for a cable without one.
fn extension_load_cells(ext: Node) -> Result<[EncoderSpec; 2], ModelError> {
    let mut out = [EncoderSpec::L35_LOAD_CELL; 2];
    extension_sensors(
        ext,
        "load_cell",
        "cable",
        &CABLES,
        (MAX_LOAD_CELL_NOISE_N, "N"),
        &mut out,
    )?;
    Ok(out)
}

/// Every `<tag key="name">` of the extension into `out[index of name]`: noise and quantum finite,
/// in [0, max] of `unit`, the rate in (0, [`MAX_ENCODER_RATE_HZ`]], the latency in
/// [0, [`MAX_ENCODER_LATENCY_S`]].
fn extension_sensors(
    ext: Node,
    tag: &str,
    key: &str,
    names: &[&str],
    (max, unit): (f64, &str),
    out: &mut [EncoderSpec],
) -> Result<(), ModelError> {
    for n in elements(ext).filter(|n| n.has_tag_name(tag)) {
        let k = named_index(n, key, names)?;
        let what = format!("<{tag} {key}=\"{}\">", names[k]);
        let noise = attr_f64(n, "noise", &what)?;
        let quantum = attr_f64(n, "quantum", &what)?;
        let rate = attr_f64(n, "rate", &what)?;
        let latency = attr_f64(n, "latency", &what)?;
        out[k] = EncoderSpec {
            noise: in_range(&format!("{what} noise"), noise, 0.0, max, unit)?,
            quantum: in_range(&format!("{what} quantum"), quantum, 0.0, max, unit)?,
            rate_hz: if rate > 0.0 {
                in_range(
                    &format!("{what} rate"),
                    rate,
                    0.0,
                    MAX_ENCODER_RATE_HZ,
                    "Hz",
                )?
            } else {
                return Err(ModelError::Invalid {
                    element: format!("{what} rate"),
                    message: format!("{} must be a rate > 0 Hz", num(rate)),
                });
            },
            latency_s: in_range(
                &format!("{what} latency"),
                latency,
                0.0,
                MAX_ENCODER_LATENCY_S,
                "s",
            )?,
        };
    }
    Ok(())
}

/// Most rated load (kg) a crane may declare: the family's largest member, the LSMS-1000, is rated
/// for 1000 kg (Section I), the payload bound of a run.
pub const MAX_RATED_LOAD_KG: f64 = 1000.0;

/// The rated load of `<lsms><rated_load kg gravity>` (kg in (0, [`MAX_RATED_LOAD_KG`]]; gravity in
/// (0, 30] m/s², lunar if not given), if declared.
fn extension_rated_load(ext: Node) -> Result<Option<RatedLoad>, ModelError> {
    let Some(n) = elements(ext).find(|n| n.has_tag_name("rated_load")) else {
        return Ok(None);
    };
    let what = "<rated_load>";
    let kg = attr_f64(n, "kg", what)?;
    if !(kg > 0.0) {
        return Err(ModelError::Invalid {
            element: format!("{what} kg"),
            message: format!("{} must be a mass > 0 kg", num(kg)),
        });
    }
    let kg = in_range(&format!("{what} kg"), kg, 0.0, MAX_RATED_LOAD_KG, "kg")?;
    let gravity_m_s2 = match n.attribute("gravity") {
        None => 1.62,
        Some(_) => {
            let g = attr_f64(n, "gravity", what)?;
            if !(g > 0.0) {
                return Err(ModelError::Invalid {
                    element: format!("{what} gravity"),
                    message: format!("{} must be a gravity > 0 m/s²", num(g)),
                });
            }
            in_range(&format!("{what} gravity"), g, 0.0, 30.0, "m/s²")?
        }
    };
    Ok(Some(RatedLoad { kg, gravity_m_s2 }))
}

/// The end effector of `<lsms><end_effector point="K"/>` or `<end_effector point="hook"
/// below_k="…"/>` (m, in [[`K_SLING_M`], [`MAX_HOOK_DROP_M`]]); K if none is declared.
fn extension_end_effector(ext: Node) -> Result<EndEffector, ModelError> {
    let Some(n) = elements(ext).find(|n| n.has_tag_name("end_effector")) else {
        return Ok(EndEffector::K);
    };
    let what = "<end_effector>";
    for a in n.attributes() {
        if !matches!(a.name(), "point" | "below_k") {
            return Err(invalid(
                n,
                Some(a.name()),
                format!(
                    "unknown attribute '{}' (expected point and below_k)",
                    show(a.name())
                ),
            ));
        }
    }
    match n.attribute("point") {
        Some("K") => match n.attribute("below_k") {
            None => Ok(EndEffector::K),
            Some(_) => Err(invalid(
                n,
                Some("below_k"),
                "K is the forearm's tip: below_k belongs to point=\"hook\"",
            )),
        },
        Some("hook") => {
            let d = attr_f64(n, "below_k", what)?;
            let d = in_range(
                &format!("{what} below_k"),
                d,
                K_SLING_M,
                MAX_HOOK_DROP_M,
                "m",
            )?;
            Ok(EndEffector::Hook { below_k_m: d })
        }
        other => Err(invalid(
            n,
            Some("point"),
            format!(
                "'{}' is not an end effector (K, or hook with below_k)",
                show(other.unwrap_or(""))
            ),
        )),
    }
}

fn parse_extension(
    ext: Node,
    robot: &urdf_rs::Robot,
) -> Result<(String, WaistSpec, [CableSpec; 2]), ModelError> {
    let name = ext.attribute("model").unwrap_or("LSMS").to_string();
    let w = ext
        .children()
        .find(|n| n.has_tag_name("waist"))
        .ok_or_else(|| ModelError::Missing("<lsms><waist>".into()))?;
    let waist = WaistSpec {
        gear_ratio: attr_f64(w, "gear_ratio", "<waist>")?,
        motor_max_speed: attr_f64(w, "motor_max_speed", "<waist>")?,
        motor_max_accel: attr_f64(w, "motor_max_accel", "<waist>")?,
    };
    let mut cables = Vec::new();
    for (want, spool, attach) in [
        (Cable::A, Point::A, Point::E),
        (Cable::B, Point::B, Point::J),
    ] {
        let c = ext
            .children()
            .find(|n| n.has_tag_name("cable") && n.attribute("name") == Some(&want.to_string()))
            .ok_or_else(|| ModelError::Missing(format!("<lsms><cable name=\"{want}\">")))?;
        let what = format!("<cable name=\"{want}\">");
        let got_spool = attr_point(c, "spool", &what)?;
        if got_spool != spool {
            return Err(ModelError::Invalid {
                element: what,
                message: format!("spool must be point_{spool} (is point_{got_spool})"),
            });
        }
        let mut pulleys = Vec::new();
        let mut got_attach = None;
        for n in c.children().filter(|n| n.is_element()) {
            match n.tag_name().name() {
                "pulley" => {
                    let p = attr_point(n, "link", &format!("{what} <pulley>"))?;
                    let contact = match n.attribute("contact") {
                        Some("always") => PulleyRouting::Always,
                        Some("optional") | None => PulleyRouting::Optional,
                        Some(other) => {
                            return Err(ModelError::Invalid {
                                element: format!("{what} <pulley link=\"point_{p}\">"),
                                message: format!(
                                    "contact must be 'always' or 'optional' (is '{other}')"
                                ),
                            })
                        }
                    };
                    let Some(p) = Pulley::from_letter(p.letter()) else {
                        return Err(ModelError::Invalid {
                            element: format!("{what} <pulley>"),
                            message: format!("point_{p} is not a pulley (D, F, H, I)"),
                        });
                    };
                    pulleys.push(PulleySpec {
                        point: p,
                        radius: pulley_radius(robot, p)?,
                        contact,
                    });
                }
                "attach" => got_attach = Some(attr_point(n, "link", &format!("{what} <attach>"))?),
                _ => {}
            }
        }
        let got_attach =
            got_attach.ok_or_else(|| ModelError::Missing(format!("{what} <attach>")))?;
        if got_attach != attach {
            return Err(ModelError::Invalid {
                element: what,
                message: format!("attachment must be point_{attach} (is point_{got_attach})"),
            });
        }
        let expected: &[char] = if want == Cable::A {
            &['D']
        } else {
            &['F', 'H', 'I']
        };
        let got: Vec<char> = pulleys.iter().map(|p| p.point.letter()).collect();
        if got != expected {
            return Err(ModelError::Invalid {
                element: what,
                message: format!(
                    "routing must pass pulleys {:?} in that order (Tables I-II); has {:?}",
                    expected, got
                ),
            });
        }
        cables.push(CableSpec {
            name: want,
            spool,
            pulleys,
            attach,
            spool_radius: attr_f64(c, "spool_radius", &what)?,
            gear_ratio: attr_f64(c, "gear_ratio", &what)?,
            ea: attr_f64(c, "ea", &what)?,
            damping: attr_f64(c, "damping", &what)?,
            mass_per_length: attr_f64(c, "mass_per_length", &what)?,
            motor_max_speed: attr_f64(c, "motor_max_speed", &what)?,
            motor_max_accel: attr_f64(c, "motor_max_accel", &what)?,
        });
    }
    let (ca, cb) = ("<lsms><cable name=\"A\">", "<lsms><cable name=\"B\">");
    for (e, k, v) in [
        ("<lsms><waist>", "gear_ratio", waist.gear_ratio),
        (ca, "spool_radius", cables[0].spool_radius),
        (ca, "gear_ratio", cables[0].gear_ratio),
        (cb, "spool_radius", cables[1].spool_radius),
        (cb, "gear_ratio", cables[1].gear_ratio),
        (ca, "ea", cables[0].ea),
        (cb, "ea", cables[1].ea),
    ] {
        if v <= 0.0 {
            return Err(ModelError::Invalid {
                element: format!("{e} {k}"),
                message: format!("must be positive (is {v})"),
            });
        }
    }
    // Plausible ranges of every physical value of the extension (documented in docs/model.md).
    let w = "<lsms><waist>";
    in_range(&format!("{w} gear_ratio"), waist.gear_ratio, 1e-6, 1.0, "")?;
    in_range(
        &format!("{w} motor_max_speed"),
        waist.motor_max_speed,
        1e-3,
        1e5,
        "rad/s",
    )?;
    in_range(
        &format!("{w} motor_max_accel"),
        waist.motor_max_accel,
        1e-3,
        1e7,
        "rad/s²",
    )?;
    for c in &cables {
        let e = format!("<lsms><cable name=\"{}\">", c.name);
        in_range(&format!("{e} spool_radius"), c.spool_radius, 1e-4, 1.0, "m")?;
        in_range(&format!("{e} gear_ratio"), c.gear_ratio, 1e-6, 1.0, "")?;
        in_range(&format!("{e} ea"), c.ea, 1.0, 1e10, "N")?;
        in_range(&format!("{e} damping"), c.damping, 0.0, 1e8, "N s")?;
        in_range(
            &format!("{e} mass_per_length"),
            c.mass_per_length,
            0.0,
            100.0,
            "kg/m",
        )?;
        in_range(
            &format!("{e} motor_max_speed"),
            c.motor_max_speed,
            1e-3,
            1e5,
            "rad/s",
        )?;
        in_range(
            &format!("{e} motor_max_accel"),
            c.motor_max_accel,
            1e-3,
            1e7,
            "rad/s²",
        )?;
    }
    let b = cables.pop().expect("two cables");
    let a = cables.pop().expect("two cables");
    Ok((name, waist, [a, b]))
}

// ---------------------------------------------------------------------------------------------
// The document as written: checked with roxmltree before urdf-rs reads it, so that nothing the
// URDF parser would drop, merge or misread silently (duplicates, junk tokens, dangling joints,
// depth) gets through.
// ---------------------------------------------------------------------------------------------

/// Deepest element nesting accepted: URDF needs 5 levels; urdf-rs's XML reader recurses per level.
pub const MAX_XML_DEPTH: usize = 64;
/// Most XML nodes (elements, text, comments) a URDF may hold; the reference model has about 420.
pub const MAX_XML_NODES: u32 = 100_000;
/// Largest magnitude of any number of a `<link>`, `<joint>` or `<material>` (SI units).
pub const MAX_URDF_NUMBER: f64 = 1e6;
/// Longest link, joint or material name (characters).
pub const MAX_NAME_CHARS: usize = 128;

type Node<'a, 'i> = roxmltree::Node<'a, 'i>;

/// A value from the file for a message: one line (control characters escaped), its first 60
/// characters.
fn show(raw: &str) -> String {
    let mut out = String::new();
    for (k, c) in raw.trim().chars().enumerate() {
        if k == 60 {
            out.push('…');
            break;
        }
        out.extend(c.escape_debug());
    }
    out
}

fn line_of(node: Node) -> u32 {
    node.document().text_pos_at(node.range().start).row
}

/// `link 'arm'`, `joint 'fix_A'`, `<cable name="A">`, or `<tag>`.
fn node_label(node: Node) -> String {
    let tag = node.tag_name().name();
    match (tag, node.attribute("name")) {
        ("link" | "joint" | "material", Some(n)) => format!("{tag} '{}'", show(n)),
        ("cable", Some(n)) => format!("<cable name=\"{}\">", show(n)),
        _ => format!("<{}>", show(tag)),
    }
}

/// The element for a message: its top-level element (`joint 'fix_A'`), the tags down to it
/// (`<origin>`, `<visual #2>` among siblings of one tag), the attribute if any, and the line.
fn describe(node: Node, attr: Option<&str>) -> String {
    let mut chain: Vec<Node> = node.ancestors().filter(|n| n.is_element()).collect();
    chain.reverse();
    let mut s = match chain.get(1) {
        Some(top) => node_label(*top),
        None => format!("root element {}", node_label(node)),
    };
    for n in chain.iter().skip(2) {
        let tag = n.tag_name().name();
        let same: Vec<Node> = n
            .parent()
            .into_iter()
            .flat_map(|p| p.children())
            .filter(|c| c.is_element() && c.tag_name().name() == tag)
            .collect();
        s.push(' ');
        if tag == "cable" {
            s.push_str(&node_label(*n));
        } else if same.len() > 1 {
            let k = same.iter().position(|c| c == n).unwrap_or(0) + 1;
            s.push_str(&format!("<{} #{k}>", show(tag)));
        } else {
            s.push_str(&format!("<{}>", show(tag)));
        }
    }
    if let Some(a) = attr {
        s.push_str(&format!(" attribute '{a}'"));
    }
    format!("{s} (line {})", line_of(node))
}

fn invalid(node: Node, attr: Option<&str>, message: impl Into<String>) -> ModelError {
    ModelError::Invalid {
        element: describe(node, attr),
        message: message.into(),
    }
}

fn elements<'a, 'i>(node: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(|n| n.is_element())
}

/// Largest URDF text (bytes): the reference is 10 kB and meshes are separate files.
pub const MAX_URDF_BYTES: usize = 16 << 20;
/// Most attributes one element may have (XML parsers compare them pairwise for duplicates).
pub const MAX_XML_ATTRIBUTES: usize = 64;
/// Most namespace declarations (`xmlns…`) in a URDF (parsers copy those in scope per element).
pub const MAX_XML_NAMESPACES: usize = 16;

/// A linear scan of the text before any XML parser sees it, for what would make a parser recurse,
/// loop or allocate without bound: more than [`MAX_URDF_BYTES`], nesting deeper than
/// [`MAX_XML_DEPTH`], an element with more than [`MAX_XML_ATTRIBUTES`] attributes, more than
/// [`MAX_XML_NAMESPACES`] namespace declarations, a DTD with an internal subset. Malformed text is
/// left to the parser to report.
fn prescan(text: &str) -> Result<(), ModelError> {
    if text.len() > MAX_URDF_BYTES {
        return Err(ModelError::Invalid {
            element: "document".into(),
            message: format!(
                "{} bytes: larger than the {MAX_URDF_BYTES}-byte limit for a URDF",
                text.len()
            ),
        });
    }
    let b = text.as_bytes();
    let line = |at: usize| 1 + b[..at].iter().filter(|&&c| c == b'\n').count();
    let after = |from: usize, pat: &str| text.get(from..)?.find(pat).map(|k| from + k + pat.len());
    let (mut i, mut depth, mut namespaces) = (0usize, 0usize, 0usize);
    while let Some(k) = text.get(i..).and_then(|r| r.find('<')) {
        i += k;
        let rest = &b[i..];
        let skip_to = if rest.starts_with(b"<!--") {
            after(i + 4, "-->")
        } else if rest.starts_with(b"<![CDATA[") {
            after(i + 9, "]]>")
        } else if rest.starts_with(b"<?") {
            after(i + 2, "?>")
        } else if rest.starts_with(b"<!") {
            let end = after(i, ">");
            if text[i..end.unwrap_or(text.len())].contains('[') {
                return Err(ModelError::Invalid {
                    element: format!("<!DOCTYPE> (line {})", line(i)),
                    message: "a DTD with declarations is not allowed in a URDF".into(),
                });
            }
            end
        } else if rest.starts_with(b"</") {
            depth = depth.saturating_sub(1);
            after(i, ">")
        } else {
            // A start tag: to its '>' outside quoted values, counting '=' (attributes) and xmlns.
            let (mut j, mut attrs) = (i + 1, 0usize);
            while j < b.len() {
                match b[j] {
                    // A quoted value: jump to its closing quote (a fast search, values can be long).
                    q @ (b'"' | b'\'') => match text[j + 1..].find(q as char) {
                        Some(k) => j += k + 1,
                        None => return Ok(()),
                    },
                    b'=' => attrs += 1,
                    b'>' => break,
                    b'x' if b[j - 1].is_ascii_whitespace() && b[j..].starts_with(b"xmlns") => {
                        namespaces += 1
                    }
                    _ => {}
                }
                j += 1;
            }
            if j >= b.len() {
                return Ok(());
            }
            let bad = |message: String| ModelError::Invalid {
                element: format!("element at line {}", line(i)),
                message,
            };
            if attrs > MAX_XML_ATTRIBUTES {
                return Err(bad(format!(
                    "{attrs} attributes: more than the limit of {MAX_XML_ATTRIBUTES}"
                )));
            }
            if namespaces > MAX_XML_NAMESPACES {
                return Err(bad(format!(
                    "more than {MAX_XML_NAMESPACES} namespace declarations in the document (the limit)"
                )));
            }
            if b[j - 1] != b'/' {
                depth += 1;
                if depth > MAX_XML_DEPTH {
                    return Err(bad(format!(
                        "elements nested {depth} deep: deeper than the limit of {MAX_XML_DEPTH} levels"
                    )));
                }
            }
            Some(j + 1)
        };
        match skip_to {
            Some(next) => i = next,
            None => return Ok(()),
        }
    }
    Ok(())
}

/// Parse the text with roxmltree after [`prescan`]: no DTD (so no entity expansion), at most
/// [`MAX_XML_NODES`] nodes.
fn parse_document(text: &str) -> Result<roxmltree::Document<'_>, ModelError> {
    prescan(text)?;
    let opt = roxmltree::ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_XML_NODES,
        ..Default::default()
    };
    roxmltree::Document::parse_with_options(text, opt).map_err(|e| match e {
        roxmltree::Error::NodesLimitReached => ModelError::Invalid {
            element: "document".into(),
            message: format!("more than {MAX_XML_NODES} XML nodes (the limit for a URDF)"),
        },
        e => ModelError::Urdf(e.to_string()),
    })
}

/// Number attributes: (element, [(attribute, count of numbers)]).
const NUMBER_ATTRS: &[(&str, &[(&str, usize)])] = &[
    ("origin", &[("xyz", 3), ("rpy", 3), ("quat_xyzw", 4)]),
    ("axis", &[("xyz", 3)]),
    ("mass", &[("value", 1)]),
    (
        "inertia",
        &[
            ("ixx", 1),
            ("ixy", 1),
            ("ixz", 1),
            ("iyy", 1),
            ("iyz", 1),
            ("izz", 1),
        ],
    ),
    (
        "limit",
        &[
            ("lower", 1),
            ("upper", 1),
            ("effort", 1),
            ("velocity", 1),
            ("acceleration", 1),
            ("deceleration", 1),
            ("jerk", 1),
        ],
    ),
    ("dynamics", &[("damping", 1), ("friction", 1)]),
    (
        "safety_controller",
        &[
            ("soft_lower_limit", 1),
            ("soft_upper_limit", 1),
            ("k_position", 1),
            ("k_velocity", 1),
        ],
    ),
    (
        "calibration",
        &[("rising", 1), ("falling", 1), ("reference_position", 1)],
    ),
    ("mimic", &[("multiplier", 1), ("offset", 1)]),
    ("box", &[("size", 3)]),
    ("cylinder", &[("radius", 1), ("length", 1)]),
    ("sphere", &[("radius", 1)]),
    ("capsule", &[("radius", 1), ("length", 1)]),
    ("mesh", &[("scale", 3)]),
    ("color", &[("rgba", 4)]),
];

/// Attributes an element must have: (element, [attributes]).
const REQUIRED_ATTRS: &[(&str, &[&str])] = &[
    ("mass", &["value"]),
    ("inertia", &["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]),
    ("box", &["size"]),
    ("cylinder", &["radius", "length"]),
    ("sphere", &["radius"]),
    ("capsule", &["radius", "length"]),
    ("mesh", &["filename"]),
    ("axis", &["xyz"]),
    ("color", &["rgba"]),
    ("texture", &["filename"]),
    ("material", &["name"]),
    ("parent", &["link"]),
    ("child", &["link"]),
    ("mimic", &["joint"]),
];

/// The shapes a `<geometry>` may hold.
const SHAPES: &[&str] = &["box", "cylinder", "sphere", "capsule", "mesh"];

/// The URDF versions understood (urdf-rs reads 1.2 features only from 1.2 on).
const URDF_VERSIONS: &[&str] = &["1.0", "1.1", "1.2"];

/// Children that an element may have at most once: (element, [children]).
const SINGLE_CHILDREN: &[(&str, &[&str])] = &[
    (
        "joint",
        &[
            "parent",
            "child",
            "origin",
            "axis",
            "limit",
            "dynamics",
            "calibration",
            "mimic",
            "safety_controller",
        ],
    ),
    ("link", &["inertial"]),
    ("inertial", &["origin", "mass", "inertia"]),
    ("visual", &["origin", "geometry", "material"]),
    ("collision", &["origin", "geometry"]),
    ("material", &["color", "texture"]),
];

/// The joint types of URDF.
const JOINT_TYPES: &[&str] = &[
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Required attributes present; every token of a number attribute a finite number, as many as the
/// attribute holds, each within ±[`MAX_URDF_NUMBER`]; shape sizes positive, masses not negative,
/// colours in [0, 1], quaternions not zero and not given beside `rpy`.
fn check_number_attrs(node: Node) -> Result<(), ModelError> {
    let tag = node.tag_name().name();
    if let Some((_, required)) = REQUIRED_ATTRS.iter().find(|(t, _)| *t == tag) {
        for name in required.iter() {
            if node.attribute(*name).is_none() {
                return Err(invalid(node, Some(name), "missing"));
            }
        }
    }
    if tag == "origin" && node.has_attribute("rpy") && node.has_attribute("quat_xyzw") {
        return Err(invalid(
            node,
            Some("quat_xyzw"),
            "given beside 'rpy': an orientation is one or the other",
        ));
    }
    let Some((_, attrs)) = NUMBER_ATTRS.iter().find(|(t, _)| *t == tag) else {
        return Ok(());
    };
    for &(name, count) in attrs.iter() {
        let Some(raw) = node.attribute(name) else {
            continue;
        };
        let mut values = Vec::with_capacity(count);
        for tok in raw.split_whitespace() {
            let v: f64 = tok.parse().map_err(|_| {
                invalid(
                    node,
                    Some(name),
                    format!(
                        "'{}' must be {count} number{}: '{}' is not a number",
                        show(raw),
                        if count == 1 { "" } else { "s" },
                        show(tok)
                    ),
                )
            })?;
            if !v.is_finite() {
                return Err(ModelError::NonFinite {
                    element: describe(node, Some(name)),
                    value: v,
                });
            }
            if v.abs() > MAX_URDF_NUMBER {
                return Err(invalid(
                    node,
                    Some(name),
                    format!(
                        "{v:e} is outside the plausible range [-{MAX_URDF_NUMBER:e}, {MAX_URDF_NUMBER:e}]"
                    ),
                ));
            }
            values.push(v);
            if values.len() > count {
                break; // Enough to know it is too many: do not read megabytes of tokens.
            }
        }
        if values.len() > count {
            return Err(invalid(
                node,
                Some(name),
                format!("'{}' holds more than {count} numbers", show(raw)),
            ));
        }
        if values.len() != count {
            return Err(invalid(
                node,
                Some(name),
                format!(
                    "'{}' holds {} numbers, must hold {count}",
                    show(raw),
                    values.len()
                ),
            ));
        }
        match (tag, name) {
            ("box" | "cylinder" | "sphere" | "capsule", _) if values.iter().any(|&v| v <= 0.0) => {
                return Err(invalid(
                    node,
                    Some(name),
                    format!("'{}' must be positive", show(raw)),
                ));
            }
            ("mass", _) if values.iter().any(|&v| v < 0.0) => {
                return Err(invalid(
                    node,
                    Some(name),
                    format!("'{}' must not be negative", show(raw)),
                ));
            }
            ("color", _) if values.iter().any(|&v| !(0.0..=1.0).contains(&v)) => {
                return Err(invalid(
                    node,
                    Some(name),
                    format!("'{}' must lie in [0, 1]", show(raw)),
                ));
            }
            ("origin", "quat_xyzw") if values.iter().map(|v| v * v).sum::<f64>() < 1e-12 => {
                return Err(invalid(
                    node,
                    Some(name),
                    format!("'{}' is not a rotation (zero quaternion)", show(raw)),
                ));
            }
            _ => {}
        }
    }
    Ok(())
}

/// The `name` of a link, joint or material: present, at most [`MAX_NAME_CHARS`], no control
/// characters.
fn element_name<'a>(node: Node<'a, '_>) -> Result<&'a str, ModelError> {
    let tag = node.tag_name().name();
    let name = node.attribute("name").ok_or_else(|| {
        invalid(
            node,
            Some("name"),
            format!("missing (a {tag} needs a name)"),
        )
    })?;
    if name.is_empty()
        || name.chars().count() > MAX_NAME_CHARS
        || name.chars().any(char::is_control)
    {
        return Err(invalid(
            node,
            Some("name"),
            format!(
                "'{}' must be 1 to {MAX_NAME_CHARS} characters, none of them a control character",
                show(name)
            ),
        ));
    }
    Ok(name)
}

/// The `link` of a joint's one `<parent>` or `<child>`.
fn joint_end<'a>(joint: Node<'a, '_>, which: &str) -> Result<&'a str, ModelError> {
    let mut ends = elements(joint).filter(|n| n.has_tag_name(which));
    let end = ends
        .next()
        .ok_or_else(|| invalid(joint, None, format!("has no <{which} link=\"…\"/>")))?;
    end.attribute("link")
        .ok_or_else(|| invalid(end, Some("link"), "missing"))
}

/// Structure and numbers of one `<link>`, `<joint>` or `<material>` subtree: singleton children at
/// most once, a geometry of exactly one shape, the joint type, every number attribute.
fn check_subtree(top: Node) -> Result<(), ModelError> {
    for node in top.descendants().filter(|n| n.is_element()) {
        let tag = node.tag_name().name();
        if let Some((_, single)) = SINGLE_CHILDREN.iter().find(|(t, _)| *t == tag) {
            for child in single.iter() {
                let mut same = elements(node).filter(|n| n.has_tag_name(*child));
                if let (Some(first), Some(second)) = (same.next(), same.next()) {
                    return Err(invalid(
                        second,
                        None,
                        format!(
                            "a second <{child}> (the first is at line {}); it may appear once",
                            line_of(first)
                        ),
                    ));
                }
            }
        }
        if tag == "geometry" {
            let n = elements(node).count();
            if n != 1 {
                return Err(invalid(
                    node,
                    None,
                    format!("holds {n} shapes, must hold exactly one"),
                ));
            }
            for shape in elements(node) {
                if !SHAPES.contains(&shape.tag_name().name()) {
                    return Err(invalid(
                        shape,
                        None,
                        format!("not a URDF shape ({})", SHAPES.join(", ")),
                    ));
                }
            }
        }
        if tag == "joint" && node == top {
            let t = node.attribute("type").unwrap_or("");
            if !JOINT_TYPES.contains(&t) {
                return Err(invalid(
                    node,
                    Some("type"),
                    format!(
                        "'{}' is not a URDF joint type ({})",
                        show(t),
                        JOINT_TYPES.join(", ")
                    ),
                ));
            }
            if matches!(t, "revolute" | "prismatic")
                && !elements(node).any(|n| n.has_tag_name("limit"))
            {
                return Err(invalid(node, None, format!("a {t} joint needs a <limit>")));
            }
        }
        check_number_attrs(node)?;
    }
    Ok(())
}

/// The document as a whole: nesting at most [`MAX_XML_DEPTH`] levels; the root `<robot>` of a
/// valid version; every link, joint and material declared once; the joints' links declared; the
/// links a tree rooted at `base` (one parent joint per link, no cycle, no other root); one
/// `<lsms>` element.
fn check_document(doc: &roxmltree::Document) -> Result<(), ModelError> {
    // Depth first, iteratively over the parsed nodes (roxmltree itself does not recurse).
    let mut depth = vec![0usize; doc.descendants().count()];
    for node in doc.descendants() {
        let id = node.id().get_usize();
        let d = node
            .parent()
            .and_then(|p| depth.get(p.id().get_usize()).copied())
            .unwrap_or(0)
            + node.is_element() as usize;
        if let Some(slot) = depth.get_mut(id) {
            *slot = d;
        }
        if d > MAX_XML_DEPTH {
            return Err(ModelError::Invalid {
                element: format!(
                    "<{}> (line {})",
                    show(node.tag_name().name()),
                    line_of(node)
                ),
                message: format!(
                    "elements nested {d} deep: deeper than the limit of {MAX_XML_DEPTH} levels"
                ),
            });
        }
    }
    let root = doc.root_element();
    if root.tag_name().name() != "robot" || root.tag_name().namespace().is_some() {
        return Err(invalid(root, None, "must be <robot> (a URDF document)"));
    }
    if let Some(v) = root.attribute("version") {
        if !URDF_VERSIONS.contains(&v.trim()) {
            return Err(invalid(
                root,
                Some("version"),
                format!(
                    "'{}' is not a URDF version this program reads ({})",
                    show(v),
                    URDF_VERSIONS.join(", ")
                ),
            ));
        }
    }
    let robot_name = root
        .attribute("name")
        .ok_or_else(|| invalid(root, Some("name"), "missing (a URDF robot has a name)"))?;
    if robot_name.is_empty()
        || robot_name.chars().count() > MAX_NAME_CHARS
        || robot_name.chars().any(char::is_control)
    {
        return Err(invalid(
            root,
            Some("name"),
            format!(
                "'{}' must be 1 to {MAX_NAME_CHARS} characters, none of them a control character",
                show(robot_name)
            ),
        ));
    }
    let mut links: Vec<(&str, Node)> = Vec::new();
    let mut joints: Vec<(&str, Node)> = Vec::new();
    let mut seen: HashMap<(&str, &str), Node> = HashMap::new();
    let mut lsms: Option<Node> = None;
    for c in elements(root) {
        if c.tag_name().namespace().is_some() {
            continue;
        }
        let tag = c.tag_name().name();
        match tag {
            "link" | "joint" | "material" => {}
            "lsms" => {
                if let Some(first) = lsms {
                    return Err(invalid(
                        c,
                        None,
                        format!(
                            "a second <lsms> element (the first is at line {}); it may appear once",
                            line_of(first)
                        ),
                    ));
                }
                lsms = Some(c);
                continue;
            }
            _ => continue,
        }
        let name = element_name(c)?;
        if let Some(first) = seen.insert((tag, name), c) {
            return Err(invalid(
                c,
                None,
                format!(
                    "declared twice (first at line {}); each {tag} must be unique",
                    line_of(first)
                ),
            ));
        }
        match tag {
            "link" => links.push((name, c)),
            "joint" => joints.push((name, c)),
            _ => {}
        }
        check_subtree(c)?;
    }
    // The kinematic tree.
    let declared = |name: &str| seen.contains_key(&("link", name));
    let mut parent_of: HashMap<&str, (&str, &str)> = HashMap::new(); // child -> (joint, parent)
    for (jname, j) in &joints {
        let parent = joint_end(*j, "parent")?;
        let child = joint_end(*j, "child")?;
        for (which, link) in [("parent", parent), ("child", child)] {
            if !declared(link) {
                let end = elements(*j).find(|n| n.has_tag_name(which)).unwrap_or(*j);
                return Err(invalid(
                    end,
                    Some("link"),
                    format!("link '{}' is not declared", show(link)),
                ));
            }
        }
        if parent == child {
            return Err(invalid(
                *j,
                None,
                format!("joins link '{}' to itself (a cycle)", show(parent)),
            ));
        }
        if let Some((other, _)) = parent_of.insert(child, (jname, parent)) {
            return Err(invalid(
                *j,
                None,
                format!(
                    "link '{}' is already the child of joint '{}': a tree has one parent per link",
                    show(child),
                    show(other)
                ),
            ));
        }
    }
    if !declared("base") {
        return Err(ModelError::Missing(
            "link 'base' (the root of the kinematic tree)".into(),
        ));
    }
    if let Some((j, _)) = parent_of.get("base") {
        let node = seen.get(&("joint", *j)).copied().unwrap_or(root);
        return Err(invalid(
            node,
            None,
            "has child 'base', the root of the kinematic tree",
        ));
    }
    for (name, node) in &links {
        if *name != "base" && !parent_of.contains_key(name) {
            return Err(invalid(
                *node,
                None,
                "has no parent joint: the kinematic tree must have the one root 'base'",
            ));
        }
    }
    // Every link reaches 'base' going up: walk up from each, marking the links on the way (1) and
    // those known to reach the root (2); meeting a link of the current walk again is a cycle.
    let mut state: HashMap<&str, u8> = HashMap::new();
    state.insert("base", 2);
    for (name, node) in &links {
        let mut path: Vec<&str> = Vec::new();
        let mut at: &str = name;
        loop {
            match state.get(at).copied().unwrap_or(0) {
                2 => break,
                1 => {
                    let from = path.iter().position(|l| *l == at).unwrap_or(0);
                    let cycle: Vec<String> = path[from..]
                        .iter()
                        .map(|l| format!("'{}'", show(l)))
                        .collect();
                    let on = seen.get(&("link", path[from])).copied().unwrap_or(*node);
                    return Err(invalid(
                        on,
                        None,
                        format!(
                            "lies on a joint cycle through links {} (the tree must be rooted at 'base')",
                            cycle.join(", ")
                        ),
                    ));
                }
                _ => {
                    state.insert(at, 1);
                    path.push(at);
                    match parent_of.get(at) {
                        Some((_, p)) => at = p,
                        None => break,
                    }
                }
            }
        }
        for l in path {
            state.insert(l, 2);
        }
    }
    if lsms.is_none() {
        return Err(ModelError::Missing("the <lsms> extension element".into()));
    }
    Ok(())
}

impl CraneModel {
    /// Load a crane from a URDF file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ModelError> {
        let path = path.as_ref();
        let text = crate::files::read_input(path).map_err(|source| ModelError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut m = Self::from_urdf_str(&text)?;
        m.source = Some(path.to_path_buf());
        Ok(m)
    }

    /// The built-in crane ([`BUILTIN_URDF`], the LSMS-L35).
    pub fn builtin() -> Self {
        Self::from_urdf_str(BUILTIN_URDF).expect("the built-in URDF is a valid crane (tested)")
    }

    /// Load a crane from URDF text.
    pub fn from_urdf_str(text: &str) -> Result<Self, ModelError> {
        // The document as written first (depth, duplicates, tree, number tokens): urdf-rs would
        // recurse without bound, let the first duplicate win and skip junk tokens.
        let doc = parse_document(text)?;
        check_document(&doc)?;
        let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Urdf(e.to_string()))?;
        let mut pts = [Vec3::zeros(); 11];
        for (k, p) in Point::ALL.iter().enumerate() {
            let link = point_link(*p);
            let j = joint_by_child(&robot, &link).ok_or_else(|| {
                ModelError::Missing(format!("link '{link}' (point {p}) and its fixed joint"))
            })?;
            let el = format!("joint '{}' (point {p})", j.name);
            if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                return Err(ModelError::Invalid {
                    element: el,
                    message: "must be fixed".into(),
                });
            }
            if j.parent.link != p.frame().child_link() {
                return Err(ModelError::Invalid {
                    element: el,
                    message: format!(
                        "must attach point_{p} to '{}' (attached to '{}')",
                        p.frame().child_link(),
                        j.parent.link
                    ),
                });
            }
            finite3(&format!("{el} origin rpy"), &j.origin.rpy.0)?;
            pts[k] = finite3(&format!("{el} origin xyz"), &j.origin.xyz.0)?;
            check_point_placement(*p, &el, &pts[k])?;
        }
        use std::f64::consts::{FRAC_PI_2, TAU};
        let ext = extension(&doc)?;
        let accel = extension_accels(ext)?;
        let encoders = extension_encoders(ext)?;
        let motor_encoders = extension_motor_encoders(ext)?;
        let load_cells = extension_load_cells(ext)?;
        let rated_load = extension_rated_load(ext)?;
        let end_effector = extension_end_effector(ext)?;
        let limits = [
            check_revolute(&robot, "waist", "base", "kingpost", [0.0; 3], TAU, accel[0])?,
            check_revolute(
                &robot,
                "shoulder",
                "point_C",
                "arm",
                [-FRAC_PI_2, 0.0, 0.0],
                FRAC_PI_2,
                accel[1],
            )?,
            check_revolute(
                &robot, "elbow", "point_G", "forearm", [0.0; 3], FRAC_PI_2, accel[2],
            )?,
        ];
        let envelope = SafeEnvelope {
            theta_min: [limits[0][0], limits[1][0], limits[2][0]],
            theta_max: [limits[0][1], limits[1][1], limits[2][1]],
        };
        let limits_ = Limits {
            rate_max: [limits[0][2], limits[1][2], limits[2][2]],
            accel_max: [limits[0][3], limits[1][3], limits[2][3]],
        };
        let links = [
            link_inertia(&robot, "kingpost")?,
            link_inertia(&robot, "arm")?,
            link_inertia(&robot, "forearm")?,
        ];
        let (name, waist, cables) = parse_extension(ext, &robot)?;
        let points = CranePoints {
            a: pts[0],
            b: pts[1],
            c: pts[2],
            d: pts[3],
            e: pts[4],
            f: pts[5],
            g: pts[6],
            h: pts[7],
            i: pts[8],
            j: pts[9],
            k: pts[10],
        };
        let geometry = Geometry {
            points,
            actuation: Actuation {
                i0: waist.gear_ratio,
                i_a: cables[0].gear_ratio,
                i_b: cables[1].gear_ratio,
                r_a: cables[0].spool_radius,
                r_b: cables[1].spool_radius,
            },
        };
        // The analytic model must exist for this geometry: fail here, naming the spreader, if not.
        AnalyticModel::new(&geometry)?;
        Ok(CraneModel {
            name,
            source: None,
            robot,
            geometry,
            envelope,
            limits: limits_,
            links,
            cables,
            encoders,
            motor_encoders,
            load_cells,
            waist,
            rated_load,
            end_effector,
        })
    }

    /// The analytic model (d_XY, θ_Z, i, r, transitions) of this crane.
    pub fn analytic(&self) -> AnalyticModel {
        AnalyticModel::new(&self.geometry).expect("checked when loaded")
    }

    /// The radii of the pulleys D, F, H, I (their collision cylinders), for the sheave model.
    pub fn pulley_radii(&self) -> lsms_control::sheave::PulleyRadii {
        let mut r = lsms_control::sheave::PulleyRadii::POINT;
        for c in &self.cables {
            for p in &c.pulleys {
                r[p.point] = p.radius;
            }
        }
        r
    }

    /// The sheave model (finite-radius cables) of this crane with `radii` (the URDF's by default).
    pub fn sheave(
        &self,
        radii: Option<lsms_control::sheave::PulleyRadii>,
    ) -> Result<lsms_control::SheaveModel, lsms_control::SheaveError> {
        lsms_control::SheaveModel::new(&self.geometry, radii.unwrap_or(self.pulley_radii()))
    }

    /// Motor speed limits (rad/s) of waist, spool A and spool B (URDF `<lsms>`).
    pub fn motor_max_speeds(&self) -> [f64; 3] {
        [
            self.waist.motor_max_speed,
            self.cables[0].motor_max_speed,
            self.cables[1].motor_max_speed,
        ]
    }

    /// Motor acceleration limits (rad/s²) of waist, spool A and spool B (URDF `<lsms>`).
    pub fn motor_max_accels(&self) -> [f64; 3] {
        [
            self.waist.motor_max_accel,
            self.cables[0].motor_max_accel,
            self.cables[1].motor_max_accel,
        ]
    }

    /// The payload-mass estimator of this crane in gravity `gravity` (m/s²) with the low-pass time
    /// constant `tau_s` (s): its links' masses and the cable-length gradients of its sheaves (the
    /// URDF's pulley radii), from the spool tension readings and the encoders
    /// (`lsms_control::payload`).
    pub fn payload_estimator(
        &self,
        gravity: f64,
        tau_s: f64,
    ) -> Result<lsms_control::payload::PayloadEstimator, lsms_control::SheaveError> {
        self.payload_estimator_for(gravity, tau_s, None)
    }

    /// [`CraneModel::payload_estimator`] for a twin whose pulleys all have radius `pulley_radius`
    /// (m) instead of the URDF's: the paper's point pulleys for 0 (Eq. 14, 36), as the ideal profile
    /// flies; the URDF's radii for `None`.
    pub fn payload_estimator_for(
        &self,
        gravity: f64,
        tau_s: f64,
        pulley_radius: Option<f64>,
    ) -> Result<lsms_control::payload::PayloadEstimator, lsms_control::SheaveError> {
        use lsms_control::payload::LengthGradients;
        let cables = match pulley_radius {
            Some(0.0) => LengthGradients::Point(self.analytic()),
            Some(r) => LengthGradients::Sheave(
                self.sheave(Some(lsms_control::sheave::PulleyRadii::uniform(r)))?,
            ),
            None => LengthGradients::Sheave(self.sheave(None)?),
        };
        let mass = |l: &LinkInertia| lsms_control::statics::LinkMass {
            mass: l.mass,
            com: l.com,
        };
        Ok(lsms_control::payload::PayloadEstimator::new(
            self.geometry.points,
            cables,
            mass(&self.links[1]),
            mass(&self.links[2]),
            gravity,
            tau_s,
        ))
    }

    /// The point A–K of [`CranePoints`], in its carrier's frame.
    pub fn point(&self, p: Point) -> Vec3 {
        self.geometry.points[p]
    }
}

/// The built-in crane, the LSMS-L35 of `assets/lsms.urdf`, compiled into the program: a binary
/// copied to another machine or into a container carries it (`lsms export-urdf` writes it out).
pub const BUILTIN_URDF: &str = include_str!("../../../assets/lsms.urdf");

/// The file `assets/lsms.urdf` of a checkout (for tools that want the file itself; the program's
/// default crane is [`BUILTIN_URDF`]): searched upward from the working directory, then at the
/// path of this checkout.
pub fn default_urdf_path() -> PathBuf {
    if let Ok(mut dir) = std::env::current_dir() {
        loop {
            let cand = dir.join("assets").join("lsms.urdf");
            if cand.is_file() {
                return cand;
            }
            if !dir.pop() {
                break;
            }
        }
    }
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("..")
        .join("assets")
        .join("lsms.urdf")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> String {
        BUILTIN_URDF.to_string()
    }

    /// The compiled-in crane is the checkout's `assets/lsms.urdf`, and it loads.
    #[test]
    fn the_builtin_crane_is_the_assets_file_and_loads() {
        let file = std::fs::read_to_string(default_urdf_path()).unwrap();
        assert_eq!(BUILTIN_URDF, file);
        let c = CraneModel::builtin();
        assert_eq!(c.name, "LSMS-L35");
        assert!(c.source.is_none());
    }

    /// The depth checks (the text scan, and the walk over the parsed nodes behind it) do not
    /// recurse: a document nested as deep as the node limit allows is refused on a thread with a
    /// 128 KiB stack.
    #[test]
    fn a_deep_document_is_refused_without_deep_recursion() {
        let n = MAX_XML_NODES as usize - 1000;
        let text = reference().replace(
            "</robot>",
            &format!("{}{}</robot>", "<x>".repeat(n), "</x>".repeat(n)),
        );
        let errs = std::thread::Builder::new()
            .stack_size(128 << 10)
            .spawn(move || {
                let scanned = CraneModel::from_urdf_str(&text).unwrap_err().to_string();
                let doc = roxmltree::Document::parse(&text).unwrap();
                let walked = check_document(&doc).unwrap_err().to_string();
                [scanned, walked]
            })
            .unwrap()
            .join()
            .unwrap();
        for err in errs {
            assert!(err.contains("deeper than the limit of 64"), "{err}");
        }
        let text = reference().replace("</robot>", &format!("{}</robot>", "<x/>".repeat(n + 2000)));
        let err = CraneModel::from_urdf_str(&text).unwrap_err().to_string();
        assert!(err.contains("XML nodes"), "{err}");
    }

    #[test]
    fn the_text_scan_bounds_attributes_namespaces_and_size() {
        let with = |insert: &str| {
            let text = reference().replace("</robot>", &format!("{insert}</robot>"));
            CraneModel::from_urdf_str(&text)
                .map(|_| ())
                .map_err(|e| e.to_string())
        };
        let attrs = |n: usize| (0..n).map(|k| format!(" a{k}='>{k}'")).collect::<String>();
        assert_eq!(with(&format!("<x{}/>", attrs(64))), Ok(()));
        let err = with(&format!("<x{}/>", attrs(65))).unwrap_err();
        assert!(err.contains("65 attributes"), "{err}");
        let ns: String = (0..17)
            .map(|k| format!(" xmlns:n{k}=\"urn:{k}\""))
            .collect();
        let err = with(&format!("<x{ns}/>")).unwrap_err();
        assert!(err.contains("namespace declarations"), "{err}");
        // Markup inside comments and CDATA does not count.
        let deep = "<x>".repeat(100);
        assert_eq!(
            with(&format!("<!--{deep}--><y><![CDATA[{deep}]]></y>")),
            Ok(())
        );
        let err = with(&format!("<!--{}-->", "x".repeat(MAX_URDF_BYTES))).unwrap_err();
        assert!(err.contains("byte limit"), "{err}");
    }

    #[test]
    fn the_reference_loads_and_its_document_passes_every_check() {
        let text = reference();
        let doc = parse_document(&text).unwrap();
        check_document(&doc).unwrap();
        CraneModel::from_urdf_str(&text).unwrap();
    }

    #[test]
    fn junk_tokens_duplicates_and_dangling_joints_are_named() {
        let text = reference();
        for (from, to, needle) in [
            (
                "xyz=\"-0.200000 0 -0.200000\"",
                "xyz=\"-0.2 junk 0 -0.2\"",
                "joint 'fix_A' <origin> attribute 'xyz'",
            ),
            (
                "<link name=\"point_C\"/>",
                "<link name=\"point_C\"/><link name=\"point_C\"/>",
                "link 'point_C'",
            ),
            (
                "<link name=\"point_J\"/>",
                "",
                "link 'point_J' is not declared",
            ),
            (
                "xyz=\"0.280000 0.100000 0\"",
                "xyz=\"0.28 0.1 0.001\"",
                "point J is off the crane plane",
            ),
        ] {
            assert!(text.contains(from), "{from}");
            let err = CraneModel::from_urdf_str(&text.replacen(from, to, 1))
                .unwrap_err()
                .to_string();
            assert!(err.contains(needle), "{err}");
            assert_eq!(err.lines().count(), 1, "{err}");
        }
    }
}
