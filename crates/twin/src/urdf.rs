//! Loading an LSMS crane from URDF: the controller's geometry (Assumption 2, Eq. 13), the safe envelope
//! Ω_s (joint limits), masses, pulleys, and the `<lsms>` extension element with the cable routing.
//!
//! The URDF is the one source of geometry: points A–K are the origins of the fixed joints that attach
//! the links `point_A` … `point_K`; the shoulder joint hangs from `point_C` and the elbow from `point_G`.

use lsms_control::trajectory::Limits;
use lsms_control::{
    Actuation, AnalyticModel, Cable, CranePoints, Geometry, Point, Pulley, SafeEnvelope,
    TransitionError, Vec3,
};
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
pub enum PulleyContact {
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
    pub contact: PulleyContact,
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
    /// The waist drive.
    pub waist: WaistSpec,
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

fn near(a: &[f64; 3], b: &[f64; 3]) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9)
}

/// Check a revolute joint's form: parent, child, origin and axis (the frames of Eq. 1).
fn check_revolute(
    robot: &urdf_rs::Robot,
    name: &str,
    parent: &str,
    child: &str,
    rpy: [f64; 3],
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
    if !(lo < hi) {
        return Err(ModelError::Invalid {
            element: el,
            message: format!("limit lower {lo} must be below upper {hi}"),
        });
    }
    let rate = finite(format!("{el} limit velocity"), j.limit.velocity)?;
    let accel = j.limit.acceleration;
    if !(rate > 0.0) || accel.is_nan() || !(accel > 0.0) {
        return Err(ModelError::Invalid {
            element: el,
            message: format!("limit velocity {rate} and acceleration {accel} must be positive (URDF 1.2 <limit acceleration>)"),
        });
    }
    Ok([lo, hi, rate, accel])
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

/// `value` of `element` within its plausible range [lo, hi] (in `unit`), or an error naming both.
fn in_range(element: &str, value: f64, lo: f64, hi: f64, unit: &str) -> Result<f64, ModelError> {
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(ModelError::Invalid {
            element: element.to_string(),
            message: format!("{value} is outside the plausible range [{lo}, {hi}] {unit}"),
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
            return Ok(r);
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

fn parse_extension(
    text: &str,
    robot: &urdf_rs::Robot,
) -> Result<(String, WaistSpec, [CableSpec; 2]), ModelError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| ModelError::Urdf(e.to_string()))?;
    let ext = doc
        .root_element()
        .children()
        .find(|n| n.has_tag_name("lsms"))
        .ok_or_else(|| ModelError::Missing("the <lsms> extension element".into()))?;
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
                        Some("always") => PulleyContact::Always,
                        Some("optional") | None => PulleyContact::Optional,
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
    for (k, v) in [
        ("waist gear_ratio", waist.gear_ratio),
        ("cable A spool_radius", cables[0].spool_radius),
        ("cable A gear_ratio", cables[0].gear_ratio),
        ("cable B spool_radius", cables[1].spool_radius),
        ("cable B gear_ratio", cables[1].gear_ratio),
        ("cable A ea", cables[0].ea),
        ("cable B ea", cables[1].ea),
    ] {
        if v <= 0.0 {
            return Err(ModelError::Invalid {
                element: format!("<lsms> {k}"),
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

    /// Load a crane from URDF text.
    pub fn from_urdf_str(text: &str) -> Result<Self, ModelError> {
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
        }
        let limits = [
            check_revolute(&robot, "waist", "base", "kingpost", [0.0; 3])?,
            check_revolute(
                &robot,
                "shoulder",
                "point_C",
                "arm",
                [-std::f64::consts::FRAC_PI_2, 0.0, 0.0],
            )?,
            check_revolute(&robot, "elbow", "point_G", "forearm", [0.0; 3])?,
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
        let (name, waist, cables) = parse_extension(text, &robot)?;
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
            waist,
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

    /// The point A–K of [`CranePoints`], in its carrier's frame.
    pub fn point(&self, p: Point) -> Vec3 {
        self.geometry.points[p]
    }
}

/// The built-in model: `assets/lsms.urdf`, searched upward from the working directory, then at the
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
