//! Building a [`TwinModel`] from a checked [`CraneModel`]: the options checked, the Rapier world
//! (bodies, multibody joints, the pulley colliders), the cable rigs, and the template data placed at
//! the initial pose by the placement stages.

use super::data::{CableData, RapierWorkspace, StepPath, StepPathCounts, TwinData, World};
use super::dynamics::{with_payload, JointSpace, LinkMasses};
use super::events::EventBuffer;
use super::kinematics::{LinkFrames, Transform};
use super::model::{CableRig, TwinModel, WAIST_SERVO_GAIN};
use super::{stages, PulleyState, TwinError, TwinOptions, TwinState};
use crate::cable::{CablePath, CableRoute, RoutePulley, MAX_PULLEYS};
use crate::convert::{to_rapier_mat, to_rapier_pose, to_rapier_vec};
use crate::motor::{MotorModel, Motors};
use lsms_control::{Joint, Point, Pulley};
use lsms_model::urdf::{point_link, CraneModel, LinkInertia, PulleyRouting};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::dynamics::{
    GenericJointBuilder, JointAxesMask, JointAxis, MassProperties, MultibodyJointHandle,
    RigidBodyBuilder, RigidBodyHandle,
};
use rapier3d_f64::geometry::{ColliderBuilder, ColliderHandle, InteractionGroups};
use rapier3d_f64::pipeline::PhysicsWorld;

/// Projected Gauss–Seidel sweeps per step of Rapier's pipeline (its `num_internal_pgs_iterations`,
/// one substep): enough for the waist servo and bearing friction, which pull θ̇0 against each other,
/// to converge to the exact joint solution that the direct step computes
/// (`direct_and_rapier_pipelines_agree_step_by_step`).
pub(crate) const PIPELINE_PGS_SWEEPS: usize = 128;

impl TwinModel {
    /// Build the model of `crane` with `opts` (checked here), and its template data at rest at
    /// `opts.initial_theta` with the cables at static tension.
    pub fn new(crane: &CraneModel, opts: TwinOptions) -> Result<TwinModel, TwinError> {
        check_options(&opts)?;
        let dt = 1.0 / opts.physics_hz;
        let mut world = new_world(&opts, dt);
        let (base, bodies, mass, com_local, inertia_local) = build_bodies(&mut world, crane, &opts);
        let forearm = &crane.links[2];
        let forearm_bare = (
            forearm.mass,
            Point3::from(forearm.com),
            inertia_matrix(forearm),
        );
        let (joints, limits, link_ids, assembly, waist_effort, joint_frames) =
            build_joints(&mut world, crane, base, &bodies, &opts)?;
        let friction_cfm = world
            .multibody_joints
            .get(joints[0])
            .and_then(|(mb, id)| mb.link(id))
            .map_or(0.0, |link| link.joint.data.softness.cfm_coeff(dt));
        let (cables, routes) = build_cables(&mut world, crane, &bodies, &opts)?;
        let motors = Motors::new(
            opts.motors,
            crane.motor_max_speeds(),
            crane.motor_max_accels(),
            opts.seed,
        );
        let template = TwinData {
            rapier: RapierWorkspace {
                world: std::sync::Arc::new(World(world)),
                holds: None,
                payload_kg: opts.payload_kg,
            },
            motors,
            frames: LinkFrames::of(&[Isometry3::identity(); 3]),
            state: initial_state(&cables),
            cables: routes.map(|route| CableData {
                route,
                cut: false,
                grad: [0.0; 3],
                anchors: [Vector3::zeros(); 2],
            }),
            at_limit: [false; 3],
            joint_space: JointSpace {
                mass: Matrix3::identity(),
                gravity: Vector3::zeros(),
                bias: Vector3::zeros(),
                mass_inverse: Some(Matrix3::identity()),
            },
            path: StepPath::Pipeline,
            step_paths: StepPathCounts::default(),
            events: EventBuffer::default(),
            wrench: [(Vector3::zeros(), Vector3::zeros()); 3],
            payload_kg: opts.payload_kg,
            encoder_stuck: [None; 3],
            hook: None,
            hook_load: Default::default(),
            step_start: None,
            loads: None,
            chains: None,
        };
        let mut model = TwinModel {
            opts,
            dt,
            i0: crane.waist.gear_ratio,
            bodies,
            joints,
            link_ids,
            assembly,
            limits,
            joint_frames,
            waist_effort,
            friction_cfm,
            links: LinkMasses {
                mass,
                com_local,
                inertia_local,
            },
            forearm_bare,
            payload_local: Point3::from(crane.point(Point::K)),
            sling_m: crane.end_effector.sling_m(),
            cables,
            template,
            chains: None,
        };
        let mut data = model.template.clone();
        // Sides are a property of the routing, decided once at the design pose θ = 0.
        stages::place(&model, &mut data, [0.0; 3])?;
        stages::set_sides(&model, &mut data)?;
        stages::set_pose(&model, &mut data, opts.initial_theta)?;
        // The placements above take no step; the counts are zeroed all the same, so that every
        // data made from the template starts counting at zero.
        data.step_paths = StepPathCounts::default();
        model.template = data;
        Ok(model)
    }
}

/// Check every option once, where it enters, naming the one at fault.
fn check_options(opts: &TwinOptions) -> Result<(), TwinError> {
    check(
        "physics_hz",
        opts.physics_hz,
        opts.physics_hz > 0.0,
        "must be positive",
    )?;
    check("gravity", opts.gravity, true, "must be finite")?;
    check(
        "payload_kg",
        opts.payload_kg,
        opts.payload_kg >= 0.0,
        "must be >= 0",
    )?;
    check(
        "ea_scale",
        opts.ea_scale,
        opts.ea_scale > 0.0,
        "must be positive",
    )?;
    check(
        "damping_scale",
        opts.damping_scale,
        opts.damping_scale >= 0.0,
        "must be >= 0",
    )?;
    if let Some(r) = opts.pulley_radius {
        check("pulley_radius", r, r >= 0.0, "must be >= 0")?;
    }
    for (k, th) in opts.initial_theta.iter().enumerate() {
        check(
            ["initial_theta[0]", "initial_theta[1]", "initial_theta[2]"][k],
            *th,
            true,
            "must be finite",
        )?;
    }
    if let MotorModel::FirstOrder { tau, speed_error } = opts.motors {
        check("motors.tau", tau, tau >= 0.0, "must be >= 0")?;
        check(
            "motors.speed_error.period",
            speed_error.period,
            speed_error.period > 0.0,
            "must be positive",
        )?;
        for b in speed_error.bound {
            check("motors.speed_error.bound", b, b >= 0.0, "must be >= 0")?;
        }
    }
    if let Some(f) = opts.waist_friction {
        check(
            "waist_friction.coulomb",
            f.coulomb,
            f.coulomb >= 0.0,
            "must be >= 0",
        )?;
        check(
            "waist_friction.viscous",
            f.viscous,
            f.viscous >= 0.0,
            "must be >= 0",
        )?;
    }
    for k in 0..3 {
        check(
            "sensors.noise_std",
            opts.sensors.noise_std[k],
            opts.sensors.noise_std[k] >= 0.0,
            "must be >= 0",
        )?;
        check(
            "sensors.quantization",
            opts.sensors.quantization[k],
            opts.sensors.quantization[k] >= 0.0,
            "must be >= 0",
        )?;
    }
    Ok(())
}

pub(super) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), TwinError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(TwinError::BadOption {
            name,
            value,
            reason,
        })
    }
}

/// An empty Rapier world with the twin's integration parameters (one substep of [`PIPELINE_PGS_SWEEPS`]
/// Gauss–Seidel sweeps, no stabilization iterations, no CCD).
fn new_world(opts: &TwinOptions, dt: f64) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = to_rapier_vec(&Vector3::new(0.0, 0.0, opts.gravity));
    world.integration_parameters.dt = dt;
    world.integration_parameters.num_solver_iterations = 1;
    world.integration_parameters.num_internal_pgs_iterations = PIPELINE_PGS_SWEEPS;
    world.integration_parameters.max_ccd_substeps = 0;
    world
        .integration_parameters
        .num_internal_stabilization_iterations = 0;
    world
}

/// The base, and the moving links with their masses, centres of mass and inertias as the twin uses them.
type BodyProps = (
    RigidBodyHandle,
    [RigidBodyHandle; 3],
    [f64; 3],
    [Point3<f64>; 3],
    [Matrix3<f64>; 3],
);

/// Bodies: base (fixed), kingpost {0}, arm {1}, forearm {2} with the payload at K, mass properties
/// from the URDF.
fn build_bodies(world: &mut PhysicsWorld, crane: &CraneModel, opts: &TwinOptions) -> BodyProps {
    let base = world.bodies.insert(RigidBodyBuilder::fixed().build());
    let mut mass = [0.0; 3];
    let mut com_local = [Point3::origin(); 3];
    let mut inertia_local = [Matrix3::zeros(); 3];
    let mut handles = [base; 3];
    for b in 0..3 {
        let li = &crane.links[b];
        let mut m = li.mass;
        let mut com = li.com;
        let mut inertia = inertia_matrix(li);
        if b == 2 && opts.payload_kg > 0.0 {
            (m, com, inertia) =
                with_payload(m, &com, &inertia, &crane.point(Point::K), opts.payload_kg);
        }
        mass[b] = m;
        com_local[b] = Point3::from(com);
        inertia_local[b] = inertia;
        let mp =
            MassProperties::with_inertia_matrix(to_rapier_vec(&com), m, to_rapier_mat(&inertia));
        handles[b] = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .additional_mass_properties(mp)
                .can_sleep(false)
                .build(),
        );
    }
    (base, handles, mass, com_local, inertia_local)
}

/// Joint handles, limits, multibody link ids and assembly ids of waist, shoulder, elbow, the waist
/// servo's torque limit, and the joints' URDF frames in their parents (F_k).
type JointProps = (
    [MultibodyJointHandle; 3],
    [[f64; 2]; 3],
    [usize; 3],
    [usize; 3],
    f64,
    [Transform; 3],
);

/// Joints: waist, shoulder, elbow as multibody revolute joints (reduced coordinates), the waist with
/// Rapier's velocity motor; joint damping off except the waist's optional bearing friction.
fn build_joints(
    world: &mut PhysicsWorld,
    crane: &CraneModel,
    base: RigidBodyHandle,
    handles: &[RigidBodyHandle; 3],
    opts: &TwinOptions,
) -> Result<JointProps, TwinError> {
    let robot = &crane.robot;
    let mut joints = [MultibodyJointHandle::invalid(); 3];
    let mut limits = [[0.0; 2]; 3];
    let mut waist_effort = f64::MAX;
    let mut joint_frames = [Transform::IDENTITY; 3];
    let parents = [base, handles[0], handles[1]];
    for joint in Joint::ALL {
        let (k, name) = (joint.index(), joint.name());
        let (parent, frame, axis, lim, effort) = revolute(robot, name)?;
        let want = match Joint::from_index(k.wrapping_sub(1)) {
            Some(p) => p.child_link(),
            None => "base",
        };
        if parent != want {
            return Err(TwinError::Model(format!(
                "joint '{name}' must hang from '{want}' (hangs from '{parent}')"
            )));
        }
        limits[k] = lim;
        // Each joint turns about z of its frame (Eq. 1; the crane model checks the URDF axis to
        // 1e-9): the twin takes z exactly, so that Rapier's joint and the direct kinematics
        // (`kinematics::link_frames`) turn about the same axis.
        if (axis - Vector3::z()).amax() >= lsms_model::urdf::FRAME_TOL {
            return Err(TwinError::Model(format!(
                "joint '{name}' must turn about z of its frame (axis {} {} {})",
                axis.x, axis.y, axis.z
            )));
        }
        // Rapier's revolute axis is x of the joint frames: rotate x onto z.
        let align = UnitQuaternion::rotation_between(&Vector3::x(), &Vector3::z())
            .expect("x and z are not opposite");
        let f1 = frame * Isometry3::from_parts(Translation3::identity(), align);
        let f2 = Isometry3::from_parts(Translation3::identity(), align);
        joint_frames[k] = Transform::of(&frame);
        let mut jb = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(to_rapier_pose(&f1))
            .local_frame2(to_rapier_pose(&f2))
            .limits(JointAxis::AngX, lim);
        if joint == Joint::Waist {
            waist_effort = if effort > 0.0 { effort } else { f64::MAX };
            jb = jb
                .motor_model(
                    JointAxis::AngX,
                    rapier3d_f64::dynamics::MotorModel::ForceBased,
                )
                .motor_velocity(JointAxis::AngX, 0.0, WAIST_SERVO_GAIN)
                .motor_max_force(JointAxis::AngX, waist_effort);
        }
        joints[k] = world
            .multibody_joints
            .insert(parents[k], handles[k], jb.build(), true)
            .ok_or_else(|| TwinError::Model(format!("joint '{name}' closes a loop")))?;
    }
    // A new multibody has a free (6-DoF) root until Rapier notices the root body is fixed; let it
    // notice now so that the generalized coordinates are exactly (θ0, θ1, θ2).
    if let Some((mb, _)) = world.multibody_joints.get_mut(joints[0]) {
        mb.forward_kinematics(&world.bodies, true);
    }
    let mut link_ids = [0; 3];
    let mut assembly = [0; 3];
    for joint in Joint::ALL {
        let k = joint.index();
        let (mb, id) = world
            .multibody_joints
            .get(joints[k])
            .ok_or_else(|| TwinError::Model(format!("joint '{joint}' not in the multibody")))?;
        link_ids[k] = id;
        assembly[k] = mb
            .link(id)
            .ok_or_else(|| TwinError::Model(format!("joint '{joint}' has no link")))?
            .assembly_id();
    }
    if let Some((mb, _)) = world.multibody_joints.get_mut(joints[0]) {
        if mb.ndofs() != 3 || assembly != [0, 1, 2] {
            return Err(TwinError::Model(format!(
                "the multibody has {} degrees of freedom (expected waist, shoulder, elbow)",
                mb.ndofs()
            )));
        }
        // Rapier adds 0.1 N m s/rad per joint by default; the twin's joints are frictionless except
        // the waist's optional bearing friction, which Rapier treats implicitly: viscous as joint
        // damping (in the augmented mass), Coulomb as an impulse-bounded velocity constraint.
        mb.damping_mut().fill(0.0);
        if let Some(f) = opts.waist_friction {
            mb.damping_mut()[assembly[0]] = f.viscous;
            mb.frictions_mut()[assembly[0]] = f.coulomb;
        }
    }
    Ok((
        joints,
        limits,
        link_ids,
        assembly,
        waist_effort,
        joint_frames,
    ))
}

/// The cable rigs of the URDF's `<lsms>` routing, with the pulley shapes as colliders that collide
/// with nothing (queried by the wrap model only), and each cable's route.
fn build_cables(
    world: &mut PhysicsWorld,
    crane: &CraneModel,
    handles: &[RigidBodyHandle; 3],
    opts: &TwinOptions,
) -> Result<([CableRig; 2], [CableRoute; 2]), TwinError> {
    let robot = &crane.robot;
    let mut specs = Vec::with_capacity(2);
    let mut routes = Vec::with_capacity(2);
    let mut seen = 0usize;
    for spec in &crane.cables {
        let n = spec.pulleys.len();
        if n > MAX_PULLEYS {
            return Err(TwinError::Model(format!(
                "cable {} has {} pulleys (at most {MAX_PULLEYS})",
                spec.name, n
            )));
        }
        let mut rig = CableRig {
            name: spec.name,
            spool_local: Point3::from(crane.point(spec.spool)),
            end_body: spec.attach.frame().index(),
            end_local: Point3::from(crane.point(spec.attach)),
            n,
            pulley: [Pulley::D; MAX_PULLEYS],
            pulley_body: [0; MAX_PULLEYS],
            pulley_collider: [ColliderHandle::invalid(); MAX_PULLEYS],
            pulley_centre_local: [Point3::origin(); MAX_PULLEYS],
            normal_local: Vector3::zeros(),
            pulley_radius: [0.0; MAX_PULLEYS],
            ea: spec.ea * opts.ea_scale,
            damping: spec.damping * opts.damping_scale,
            ir: spec.gear_ratio * spec.spool_radius,
            spring_implicitness: 0.0,
            tau: 0.0,
        };
        rig.tau = rig.damping / rig.ea;
        rig.spring_implicitness = (1.0 - 2.0 * rig.tau * opts.physics_hz).clamp(0.0, 1.0);
        let mut pulleys = [RoutePulley::new(Vector3::zeros(), 0.0, 1.0, true); MAX_PULLEYS];
        for (k, p) in spec.pulleys.iter().enumerate() {
            let (b, iso, half, radius) = pulley_collider(robot, p.point)?;
            // `+ 0.0` turns a radius of -0 (which `>= 0` admits) into +0: parry's cylinder asserts
            // a positive sign bit.
            let r = opts.pulley_radius.unwrap_or(radius) + 0.0;
            let col = ColliderBuilder::cylinder(half, r)
                .position(to_rapier_pose(&iso))
                .density(0.0)
                .collision_groups(InteractionGroups::none())
                .solver_groups(InteractionGroups::none())
                // Queried by the cable model only: kept out of the broad phase, whose per-step
                // cylinder AABBs cost ~15 % of a step and could never produce a pair anyway.
                .enabled(false)
                .build();
            rig.pulley_collider[k] =
                world
                    .colliders
                    .insert_with_parent(col, handles[b], &mut world.bodies);
            rig.pulley_body[k] = b;
            rig.pulley_centre_local[k] = Point3::from(iso.translation.vector);
            if k == 0 {
                rig.normal_local = iso.rotation * Vector3::y();
            }
            rig.pulley_radius[k] = r;
            rig.pulley[k] = p.point;
            seen += 1;
            pulleys[k] =
                RoutePulley::new(Vector3::zeros(), r, 1.0, p.contact == PulleyRouting::Always);
        }
        let route =
            CableRoute::new(&pulleys[..n], Vector3::y()).map_err(|source| TwinError::Cable {
                cable: spec.name,
                pulleys: rig.pulley_list(),
                source,
            })?;
        specs.push(rig);
        routes.push(route);
    }
    if seen != 4 {
        return Err(TwinError::Model(format!(
            "the routing has {seen} pulleys; the twin expects D, F, H, I"
        )));
    }
    let specs: [CableRig; 2] = specs.try_into().expect("two cables");
    let routes: [CableRoute; 2] = routes.try_into().expect("two cables");
    Ok((specs, routes))
}

/// The state before the first placement: zeros, the pulleys named.
fn initial_state(cables: &[CableRig; 2]) -> TwinState {
    let mut pulleys = Pulley::ALL.map(PulleyState::empty);
    for rig in cables {
        for &p in &rig.pulley[..rig.n] {
            pulleys[p.index()].point = p;
        }
    }
    TwinState {
        t: 0.0,
        theta: [0.0; 3],
        theta_dot: [0.0; 3],
        theta_sensed: [0.0; 3],
        omega: [0.0; 3],
        rest_length: [0.0; 2],
        path_length: [0.0; 2],
        length_rate: [0.0; 2],
        tension: [0.0; 2],
        applied_tension: [0.0; 2],
        paths: [CablePath::default(); 2],
        pulleys,
    }
}

fn iso_of(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

/// The body (joint index of its frame) whose child link is `link`.
fn body_index(link: &str) -> Option<usize> {
    Joint::ALL
        .into_iter()
        .find(|j| j.child_link() == link)
        .map(Joint::index)
}

/// The pose of link `link` in the frame of the moving body (or `base`) it is fixed to, walking up
/// the chain of fixed joints; returns that body's name and the pose.
fn fixed_chain(robot: &urdf_rs::Robot, link: &str) -> Result<(String, Isometry3<f64>), TwinError> {
    let mut iso = Isometry3::identity();
    let mut cur = link.to_string();
    for _ in 0..64 {
        if cur == "base" || body_index(&cur).is_some() {
            return Ok((cur, iso));
        }
        let j = robot
            .joints
            .iter()
            .find(|j| j.child.link == cur)
            .ok_or_else(|| TwinError::Model(format!("link '{cur}' has no parent joint")))?;
        if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
            return Err(TwinError::Model(format!(
                "joint '{}' above link '{link}' must be fixed",
                j.name
            )));
        }
        iso = iso_of(&j.origin) * iso;
        cur = j.parent.link.clone();
    }
    Err(TwinError::Model(format!(
        "fixed-joint chain above '{link}' does not end"
    )))
}

/// A revolute joint as the twin needs it: parent body, joint frame in it, axis, limits, effort.
type RevoluteSpec = (String, Isometry3<f64>, Vector3<f64>, [f64; 2], f64);

/// The revolute joint `name` of the URDF.
fn revolute(robot: &urdf_rs::Robot, name: &str) -> Result<RevoluteSpec, TwinError> {
    let j = robot
        .joints
        .iter()
        .find(|j| j.name == name)
        .ok_or_else(|| TwinError::Model(format!("missing joint '{name}'")))?;
    let (parent, up) = fixed_chain(robot, &j.parent.link)?;
    let [ax, ay, az] = j.axis.xyz.0;
    let axis = Vector3::new(ax, ay, az);
    if axis.norm().is_nan() || axis.norm() <= 0.5 {
        return Err(TwinError::Model(format!(
            "joint '{name}' axis has zero length"
        )));
    }
    Ok((
        parent,
        up * iso_of(&j.origin),
        axis.normalize(),
        [j.limit.lower, j.limit.upper],
        j.limit.effort,
    ))
}

/// Pulley collider of `pulley`: carrier body index, collider pose in the body, half length, radius.
fn pulley_collider(
    robot: &urdf_rs::Robot,
    pulley: Pulley,
) -> Result<(usize, Isometry3<f64>, f64, f64), TwinError> {
    let name = point_link(pulley.point());
    let (body, iso) = fixed_chain(robot, &name)?;
    let b = body_index(&body).ok_or_else(|| {
        TwinError::Model(format!(
            "pulley link '{name}' is fixed to '{body}', not a moving link"
        ))
    })?;
    let link = robot
        .links
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| TwinError::Model(format!("missing link '{name}'")))?;
    for c in &link.collision {
        if let urdf_rs::Geometry::Cylinder { radius, length } = c.geometry {
            // parry's cylinder axis is y; URDF's is z: rotate y onto z by +90° about x.
            let y_to_z = Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
            return Ok((b, iso * iso_of(&c.origin) * y_to_z, 0.5 * length, radius));
        }
    }
    Err(TwinError::Model(format!(
        "link '{name}' has no collision cylinder (pulley {pulley})"
    )))
}

/// Inertia tensor about the centre of mass in the link frame from the URDF's (ixx, iyy, izz, ixy, ixz, iyz, rpy).
fn inertia_matrix(i: &LinkInertia) -> Matrix3<f64> {
    let [ixx, iyy, izz, ixy, ixz, iyz] = i.inertia;
    let m = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let r = UnitQuaternion::from_euler_angles(i.rpy[0], i.rpy[1], i.rpy[2]).to_rotation_matrix();
    r.matrix() * m * r.matrix().transpose()
}
