//! The stages of one twin step ([`step`]) and the operations that place the twin (pose, velocity,
//! faults). Each stage reads the [`TwinModel`] and advances the [`TwinData`]; none allocates.

use super::data::{Loaded, StepPath, TwinData};
use super::events::TwinEvent;
use super::forces::{for_each_node, implicit_tensions, joint_space, static_tensions, step_start};
use super::hook::HookLoad;
use super::kinematics::{link_frames, LinkFrames};
use super::model::{TwinModel, WAIST_SERVO_GAIN};
use super::{direct, hook, inject, loads, Stepper, TwinError};
use crate::cable::MAX_PULLEYS;
use crate::convert::{from_rapier_pose, to_rapier_mat, to_rapier_vec};
use crate::motor::MotorStep;
use lsms_control::{Cable, Joint};
use nalgebra::Vector3;
use rapier3d_f64::dynamics::{JointAxesMask, JointAxis, MassProperties};
use rapier3d_f64::pipeline::PhysicsWorld;
use std::sync::Arc;

/// Distance (rad) from a joint limit at which [`TwinEvent::JointLimit`] is reported.
const LIMIT_TOL: f64 = 1.0e-3;
/// Distance from a joint limit (rad) inside which Rapier's limit constraint is kept in the step
/// ([`multibody`]) and the step is Rapier's ([`choose_step_path`]), on top of twice the joint's
/// travel in one step.
const LIMIT_ARM_MARGIN: f64 = 0.01;

/// One physics step with motor commands ω_c = (ω_0c, ω_Ac, ω_Bc) (rad/s): the stages motors → step
/// path → hook → cable forces → multibody → spools → cable paths → structure loads
/// → sensors. No allocation.
pub fn step(m: &TwinModel, d: &mut TwinData, omega_c: &[f64; 3]) -> Result<(), TwinError> {
    d.events.clear();
    const WC: [&str; 3] = ["omega_c[0]", "omega_c[1]", "omega_c[2]"];
    for k in 0..3 {
        if !omega_c[k].is_finite() {
            return Err(TwinError::NonFinite {
                quantity: WC[k],
                value: omega_c[k],
                t: d.state.t,
            });
        }
    }
    let speeds = motors(m, d, omega_c);
    d.path = choose_step_path(m, d);
    hook(m, d);
    cable_forces(m, d, &speeds);
    if m.opts.structure_loads {
        d.step_start = Some(step_start(m, d));
    }
    multibody(m, d, &speeds.mean);
    spools(m, d, &speeds);
    cable_paths(m, d, true)?;
    structure_loads(m, d);
    sensors(m, d, true)
}

/// Stage 2b: the payload on the hook, if there is one ([`mod@hook`]): the forces between K, the
/// payload and the pads at the step's start, and the payload advanced by dt under them; the
/// sling's pull on K and its generalized force Q_hook,j = (a_j × (K − o_j)) · F_K are left in the
/// data for the cable and multibody stages.
pub fn hook(m: &TwinModel, d: &mut TwinData) {
    let Some(mut h) = d.hook else {
        return;
    };
    let k = d.frames.point(2, &m.payload_local);
    let mut vk = Vector3::zeros();
    for j in 0..3 {
        vk += d.frames.axis[j].cross(&(k - d.frames.origin[j])) * d.state.theta_dot[j];
    }
    let (force_on_k, lift_off) =
        hook::advance(&mut h, k, vk, &m.opts.terrain, m.opts.gravity, m.dt);
    if lift_off {
        d.events.push(TwinEvent::PayloadLiftOff {
            kg: h.kg,
            t: d.state.t,
        });
    }
    d.hook = Some(h);
    let mut generalized = Vector3::zeros();
    for j in 0..3 {
        generalized[j] = d.frames.axis[j]
            .cross(&(k - d.frames.origin[j]))
            .dot(&force_on_k);
    }
    d.hook_load = HookLoad {
        force_on_k,
        generalized,
    };
}

/// Stage 6b: the loads on the structure over the step just taken ([`loads`]): the external forces
/// kept at its start, θ̈ = (θ̇⁺ − θ̇)/dt. Nothing unless the options ask for them.
pub fn structure_loads(m: &TwinModel, d: &mut TwinData) {
    if let Some(s) = d.step_start.take() {
        let dd: [f64; 3] = std::array::from_fn(|j| (d.state.theta_dot[j] - s.theta_dot[j]) / m.dt);
        d.loads = Some(loads::reactions(&s, &dd, d.state.t));
    }
}

/// Stage 1: the motors' speeds over this step from the commands ω_c ([`crate::motor`]). The waist
/// servo's target θ̇0 = i0 ω̄0 (Eq. 18, ω̄ the step's mean speed) goes to Rapier's implicit motor in
/// stage 4, on the steps Rapier's pipeline takes (the direct step takes it as an argument).
pub fn motors(m: &TwinModel, d: &mut TwinData, omega_c: &[f64; 3]) -> MotorStep {
    d.motors.advance(omega_c, d.state.t, m.dt)
}

/// Stage 2: which path the multibody stage takes in the coming step (stored by [`step`] in the
/// data for stages 3 and 4): the [`super::direct`] joint-space step, unless the options ask for
/// Rapier's pipeline at every step or a joint limit is within reach of the step (twice its travel at
/// the current rate plus `LIMIT_ARM_MARGIN`), which hands the step to Rapier's pipeline and its
/// joint-limit constraints.
pub fn choose_step_path(m: &TwinModel, d: &TwinData) -> StepPath {
    if m.opts.stepper == Stepper::Direct && !limits_near(m, d).contains(&true) {
        StepPath::Direct
    } else {
        StepPath::Pipeline
    }
}

/// Stage 3: the joint-space quantities of the pose ([`super::dynamics::JointSpace`]) and the cable
/// tensions of the coming step (linearly implicit in the end velocity, the damper averaged over the
/// half steps either side of the step's start, `forces::implicit_tensions`). On the
/// pipeline path (stage 2) their forces at spools, pulley tangent points and attachments (and the
/// sling's at K) are summed per body as a force and a torque about the body's centre of mass, for
/// stage 4 to hand Rapier (whose own world centre of mass is stale until its first step, so torques
/// are not left to `add_force_at_point`); the direct step takes them as −Σ T_c ∇ℓ_c in joint space.
pub fn cable_forces(m: &TwinModel, d: &mut TwinData, speeds: &MotorStep) {
    d.joint_space = joint_space(m, d);
    let tension = implicit_tensions(m, d, &d.joint_space, speeds);
    d.state.applied_tension = tension;
    if d.path == StepPath::Direct {
        return;
    }
    let mut wrench = [(Vector3::zeros(), Vector3::zeros()); 3];
    let links = m.link_masses(d.payload_kg);
    let coms = [0, 1, 2].map(|b| d.frames.point(b, &links.com_local[b]));
    for c in 0..2 {
        if tension[c] <= 0.0 {
            continue;
        }
        for_each_node(&m.cables[c], d, c, |body, point, w| {
            let force = w * tension[c];
            let w = &mut wrench[body];
            w.0 += force;
            w.1 += (point - coms[body]).cross(&force);
        });
    }
    if d.hook.is_some() {
        let f = d.hook_load.force_on_k;
        let k = d.frames.point(2, &m.payload_local);
        wrench[2].0 += f;
        wrench[2].1 += (k - coms[2]).cross(&f);
    }
    d.wrench = wrench;
}

/// Stage 4: the multibody advances by dt on the path stage 2 chose, counted in the data's
/// [`TwinData::step_paths`], and the link frames follow θ: the direct step (`direct::advance`, the
/// frames from θ by `link_frames`), or Rapier's pipeline on the state loaded into the data's
/// workspace (`rapier_world`) with stage 3's wrenches, the waist servo's target θ̇0 = i0 ω̄0 and
/// the joint-limit constraints that can act in this step, θ, θ̇ and the frames read back
/// (`read_rapier`) (`omega` the motors' mean speeds over the step).
pub fn multibody(m: &TwinModel, d: &mut TwinData, omega: &[f64; 3]) {
    match d.path {
        StepPath::Direct => {
            direct::advance(m, d, omega);
            d.frames = link_frames(&m.joint_frames, &d.state.theta);
            d.step_paths.direct += 1;
        }
        StepPath::Pipeline => {
            let near_limit = limits_near(m, d);
            let wrench = d.wrench;
            let w = rapier_world(m, d);
            for (b, (f, tau)) in wrench.iter().enumerate() {
                if let Some(rb) = w.bodies.get_mut(m.bodies[b]) {
                    rb.reset_forces(false);
                    rb.reset_torques(false);
                    rb.add_force(to_rapier_vec(f), false);
                    rb.add_torque(to_rapier_vec(tau), false);
                }
            }
            set_waist_motor(m, w, m.i0 * omega[0]);
            arm_limits(m, w, &near_limit);
            w.step();
            read_rapier(m, d);
            d.step_paths.pipeline += 1;
        }
    }
}

/// The data's Rapier world, its multibody holding the state's θ and θ̇ and its forearm body the
/// payload hanging now: loaded (joint coordinates and velocities, forward kinematics, body poses
/// and mass properties) when they differ from what it holds, its own copy of the model's world
/// made on the first write ([`super::data::RapierWorkspace`]).
pub(crate) fn rapier_world<'a>(m: &TwinModel, d: &'a mut TwinData) -> &'a mut PhysicsWorld {
    let want = Loaded {
        theta: d.state.theta,
        theta_dot: d.state.theta_dot,
    };
    let payload_kg = d.payload_kg;
    let ws = &mut d.rapier;
    let w = &mut Arc::make_mut(&mut ws.world).0;
    if ws.payload_kg != payload_kg {
        load_forearm_mass(m, w, payload_kg);
        ws.payload_kg = payload_kg;
    }
    if ws.holds != Some(want) {
        load_joints(m, w, &want.theta, &want.theta_dot);
        ws.holds = Some(want);
    }
    w
}

/// Put θ and θ̇ into Rapier's multibody: coordinates, velocities, forward kinematics, the bodies'
/// poses and velocities.
fn load_joints(m: &TwinModel, w: &mut PhysicsWorld, theta: &[f64; 3], theta_dot: &[f64; 3]) {
    if let Some((mb, _)) = w.multibody_joints.get_mut(m.joints[0]) {
        let mut disp = [0.0; 3];
        for k in 0..3 {
            let link = mb.link(m.link_ids[k]).expect("link ids checked");
            disp[m.assembly[k]] = theta[k] - link.joint().coords()[3];
        }
        mb.apply_displacements(&disp);
        let mut v = mb.generalized_velocity_mut();
        for k in 0..3 {
            v[m.assembly[k]] = theta_dot[k];
        }
        mb.forward_kinematics(&w.bodies, false);
        mb.update_rigid_bodies(&mut w.bodies, true);
    }
}

/// The forearm body's mass properties with `payload_kg` at K ([`TwinModel::link_masses`]).
fn load_forearm_mass(m: &TwinModel, w: &mut PhysicsWorld, payload_kg: f64) {
    let links = m.link_masses(payload_kg);
    let mp = MassProperties::with_inertia_matrix(
        to_rapier_vec(&links.com_local[2].coords),
        links.mass[2],
        to_rapier_mat(&links.inertia_local[2]),
    );
    if let Some(rb) = w.bodies.get_mut(m.bodies[2]) {
        rb.set_additional_mass_properties(mp, true);
        rb.recompute_mass_properties_from_colliders(&w.colliders);
    }
}

/// Stage 5: the spools pay out ℓ̇0 = −ω i r (Eq. 13) at the step's mean speeds; the clock and the
/// motor speeds advance.
pub fn spools(m: &TwinModel, d: &mut TwinData, speeds: &MotorStep) {
    for c in 0..2 {
        d.state.rest_length[c] -= speeds.mean[1 + c] * m.cables[c].ir * m.dt;
    }
    d.state.omega = speeds.omega;
    d.state.t += m.dt;
}

/// Stage 6: new cable paths over the pulleys at the link frames stage 4 left (contact emerges from
/// the geometry), tensions of the new state, taut/slack and contact events (if `emit`).
pub fn cable_paths(m: &TwinModel, d: &mut TwinData, emit: bool) -> Result<(), TwinError> {
    for c in Cable::ALL {
        eval_cable(m, d, c)?;
    }
    tensions(m, d, emit);
    Ok(())
}

/// Stage 7: joint-limit events (if `emit`), the sensed joint angles, and the finiteness check.
pub fn sensors(m: &TwinModel, d: &mut TwinData, emit: bool) -> Result<(), TwinError> {
    if emit {
        for joint in Joint::ALL {
            let j = joint.index();
            let th = d.state.theta[j];
            let at = th <= m.limits[j][0] + LIMIT_TOL || th >= m.limits[j][1] - LIMIT_TOL;
            if at && !d.at_limit[j] {
                d.events.push(TwinEvent::JointLimit { joint, theta: th });
            }
            d.at_limit[j] = at;
        }
    }
    d.state.theta_sensed = m.opts.sensors.sense(&d.state.theta, m.opts.seed, d.state.t);
    inject::frozen_encoders(d);
    check_finite(d)
}

/// Refuse `operation`, which places or drives the wrap cable only, on a model whose cable model is
/// the bead chains (they would be left where they are): such a model is built at its pose, and its
/// prescribed motion is `chain_stages::drive`.
fn wrap_only(m: &TwinModel, operation: &str) -> Result<(), TwinError> {
    if m.chains.is_some() {
        return Err(TwinError::Model(format!(
            "{operation} works on the wrap cable model; this model's cables are bead chains"
        )));
    }
    Ok(())
}

/// Cut `cable`: its tension is zero from now on (fault injection).
pub fn cut_cable(m: &TwinModel, d: &mut TwinData, cable: Cable) {
    d.cables[cable.index()].cut = true;
    d.events.push(TwinEvent::CableCut {
        cable: m.cables[cable.index()].name,
    });
}

/// Put the twin at rest at θ with the cables at the static tension that holds the pose
/// (ℓ0 = ℓ EA / (EA + T)); motors at rest; time unchanged. Also a kinematic probe (sweeps).
pub fn set_pose(m: &TwinModel, d: &mut TwinData, theta: [f64; 3]) -> Result<(), TwinError> {
    wrap_only(m, "set_pose")?;
    d.events.clear();
    place(m, d, theta)?;
    d.motors.reset([0.0; 3]);
    d.state.omega = [0.0; 3];
    for c in Cable::ALL {
        d.cables[c.index()].route.reset_contacts();
        eval_cable(m, d, c)?;
    }
    let t = static_tensions(m, d);
    for c in 0..2 {
        let rig = &m.cables[c];
        let l = d.state.paths[c].length;
        let tc = if d.cables[c].cut { 0.0 } else { t[c].max(0.0) };
        d.state.rest_length[c] = l * rig.ea / (rig.ea + tc);
    }
    tensions(m, d, false);
    sensors(m, d, false)
}

/// Set the joint rates θ̇ (rad/s) of the current pose, with the motors turning at the speeds that
/// keep the cables' stretch constant (ℓ̇0 = ℓ̇, Eq. 13; θ̇0 = i0 ω0, Eq. 18): the twin then starts in
/// steady motion instead of at rest, as the closed loop of Lemma 1 does.
pub fn set_velocity(m: &TwinModel, d: &mut TwinData, theta_dot: [f64; 3]) -> Result<(), TwinError> {
    const TD: [&str; 3] = ["theta_dot[0]", "theta_dot[1]", "theta_dot[2]"];
    for (k, v) in theta_dot.iter().enumerate() {
        if !v.is_finite() {
            return Err(TwinError::NonFinite {
                quantity: TD[k],
                value: *v,
                t: d.state.t,
            });
        }
    }
    wrap_only(m, "set_velocity")?;
    d.events.clear();
    d.state.theta_dot = theta_dot;
    let mut omega = [theta_dot[0] / m.i0, 0.0, 0.0];
    for c in 0..2 {
        let g = &d.cables[c].grad;
        let rate = g[0] * theta_dot[0] + g[1] * theta_dot[1] + g[2] * theta_dot[2];
        omega[1 + c] = -rate / m.cables[c].ir;
    }
    d.motors.reset(omega);
    d.state.omega = omega;
    tensions(m, d, false);
    sensors(m, d, false)
}

/// Make the multibody's three joints kinematic (`on`) or dynamic again: a kinematic joint moves
/// only at the velocity it is given, and neither gravity, cable forces nor contacts act on it
/// (prescribed motion, see [`prescribe_joints`]).
pub(crate) fn set_kinematic(m: &TwinModel, d: &mut TwinData, on: bool) -> Result<(), TwinError> {
    let (mb, _) = rapier_world(m, d)
        .multibody_joints
        .get_mut(m.joints[0])
        .ok_or_else(|| TwinError::Model("multibody lost".into()))?;
    for k in 0..3 {
        if let Some(link) = mb.link_mut(m.link_ids[k]) {
            link.joint.kinematic = on;
            if on {
                // Rapier builds no limit or motor constraint a kinematic joint can take (its
                // limit solve panics on the reduced mass matrix): the prescribed motion stays
                // inside the limits by construction.
                link.joint.data.limit_axes = JointAxesMask::empty();
                link.joint.data.motor_axes = JointAxesMask::empty();
            }
        }
    }
    Ok(())
}

/// Prescribed motion of kinematic joints ([`set_kinematic`]) for the next Rapier step: the joint
/// velocities that bring θ from its current value to `theta` in one step, in the state's Rapier
/// world ([`rapier_world`]; the state's θ̇ is what the step reads back).
pub(crate) fn prescribe_joints(
    m: &TwinModel,
    d: &mut TwinData,
    theta: &[f64; 3],
) -> Result<(), TwinError> {
    let now = d.state.theta;
    let dt = m.dt;
    let (mb, _) = rapier_world(m, d)
        .multibody_joints
        .get_mut(m.joints[0])
        .ok_or_else(|| TwinError::Model("multibody lost".into()))?;
    let mut v = mb.generalized_velocity_mut();
    for k in 0..3 {
        v[m.assembly[k]] = (theta[k] - now[k]) / dt;
    }
    Ok(())
}

/// One step of prescribed motion of the wrap model: the crane placed at θ with rates θ̇ (no
/// dynamics), the clock advanced by dt, new cable paths over the pulleys (contact from the
/// geometry alone), and the spools paying out so that each cable holds `tension` (N): rest length
/// ℓ0 = ℓ EA/(EA + T), spool speed ω = −ℓ̇/(i r) (no damper force). No allocation.
pub fn prescribed(
    m: &TwinModel,
    d: &mut TwinData,
    theta: &[f64; 3],
    theta_dot: &[f64; 3],
    tension: &[f64; 2],
) -> Result<(), TwinError> {
    wrap_only(m, "prescribed")?;
    d.events.clear();
    place(m, d, *theta)?;
    d.state.theta_dot = *theta_dot;
    d.state.t += m.dt;
    for c in Cable::ALL {
        eval_cable(m, d, c)?;
    }
    let mut omega = [theta_dot[0] / m.i0, 0.0, 0.0];
    for c in 0..2 {
        let rig = &m.cables[c];
        let g = &d.cables[c].grad;
        let rate = g[0] * theta_dot[0] + g[1] * theta_dot[1] + g[2] * theta_dot[2];
        omega[1 + c] = -rate / rig.ir;
        let t = tension[c].max(0.0);
        d.state.rest_length[c] = d.state.paths[c].length * rig.ea / (rig.ea + t);
    }
    d.state.omega = omega;
    tensions(m, d, true);
    sensors(m, d, true)
}

/// Put the crane kinematically at θ with zero velocity (no cable update): θ loaded into the data's
/// Rapier multibody ([`rapier_world`]), and θ, θ̇ and the link frames read back from it
/// ([`read_rapier`]).
pub(crate) fn place(m: &TwinModel, d: &mut TwinData, theta: [f64; 3]) -> Result<(), TwinError> {
    if d.rapier.world.0.multibody_joints.get(m.joints[0]).is_none() {
        return Err(TwinError::Model("multibody lost".into()));
    }
    d.state.theta = theta;
    d.state.theta_dot = [0.0; 3];
    let w = rapier_world(m, d);
    for h in m.bodies {
        if let Some(rb) = w.bodies.get_mut(h) {
            rb.set_linvel(to_rapier_vec(&Vector3::zeros()), false);
            rb.set_angvel(to_rapier_vec(&Vector3::zeros()), false);
        }
    }
    read_rapier(m, d);
    Ok(())
}

/// Decide each pulley's side from the strut root (C for D and F, G for H and I: the origin of the
/// pulley's carrier link): a pulley carries its cable on the side away from its strut's root, so
/// its centre lies on the root's side of the cable's local direction (previous node → next node),
/// evaluated at the design pose θ = 0.
pub(crate) fn set_sides(m: &TwinModel, d: &mut TwinData) -> Result<(), TwinError> {
    for cable in Cable::ALL {
        let c = cable.index();
        locate_pulleys(m, d, cable);
        let rig = &m.cables[c];
        let start = d.frames.point(0, &rig.spool_local);
        let end = d.frames.point(rig.end_body, &rig.end_local);
        let route = &mut d.cables[c].route;
        let n = route.normal();
        let centres: [Vector3<f64>; MAX_PULLEYS] = {
            let mut a = [Vector3::zeros(); MAX_PULLEYS];
            for (k, p) in route.pulleys().iter().enumerate() {
                a[k] = p.centre;
            }
            a
        };
        for k in 0..rig.n {
            let prev = if k == 0 { start } else { centres[k - 1] };
            let next = if k + 1 == rig.n { end } else { centres[k + 1] };
            let root = d.frames.origin[rig.pulley_body[k]];
            let s = (next - prev).cross(&(root - centres[k])).dot(&n);
            if s.is_nan() || s.abs() <= 1e-12 {
                return Err(TwinError::Model(format!(
                    "pulley {}: its strut root lies on the cable's line; cannot decide its side",
                    rig.pulley[k]
                )));
            }
            route.pulleys_mut()[k].side = s.signum();
        }
    }
    Ok(())
}

/// Set the waist servo's target rate θ̇0 (rad/s) for the next Rapier step of the data's world.
pub(crate) fn set_waist_rate(m: &TwinModel, d: &mut TwinData, rate: f64) {
    set_waist_motor(m, rapier_world(m, d), rate);
}

/// Set the waist servo's target rate θ̇0 (rad/s) in the world `w`.
fn set_waist_motor(m: &TwinModel, w: &mut PhysicsWorld, rate: f64) {
    if let Some((mb, id)) = w.multibody_joints.get_mut(m.joints[0]) {
        if let Some(link) = mb.link_mut(id) {
            link.joint
                .data
                .set_motor_velocity(JointAxis::AngX, rate, WAIST_SERVO_GAIN);
        }
    }
}

/// After the world was stepped by another cable model: advance the clock by `dt`, read θ, θ̇ and the
/// frames back ([`read_rapier`]), and evaluate the wrap-model paths of both cables at this pose
/// (`state.paths`).
pub(crate) fn sync_kinematics(m: &TwinModel, d: &mut TwinData, dt: f64) -> Result<(), TwinError> {
    d.state.t += dt;
    read_rapier(m, d);
    for c in Cable::ALL {
        eval_cable(m, d, c)?;
    }
    Ok(())
}

/// θ, θ̇ from the data's Rapier multibody's coordinates and the link frames from its bodies, after
/// Rapier moved the crane; the workspace then holds the state.
pub(crate) fn read_rapier(m: &TwinModel, d: &mut TwinData) {
    let w = &d.rapier.world.0;
    let (mb, _) = w.multibody_joints.get(m.joints[0]).expect("multibody");
    for k in 0..3 {
        let link = mb.link(m.link_ids[k]).expect("link ids checked");
        d.state.theta[k] = link.joint().coords()[3];
        d.state.theta_dot[k] = mb.joint_velocity(link)[0];
    }
    let poses = m.bodies.map(|h| from_rapier_pose(w.bodies[h].position()));
    d.frames = LinkFrames::of(&poses);
    d.rapier.holds = Some(Loaded {
        theta: d.state.theta,
        theta_dot: d.state.theta_dot,
    });
}

/// Move `cable`'s pulleys to their colliders' current poses (centre, axis = plane normal, radius):
/// each carrier body's pose times the pulley's pose on it.
fn locate_pulleys(m: &TwinModel, d: &mut TwinData, cable: Cable) {
    let rig = &m.cables[cable.index()];
    let route = &mut d.cables[cable.index()].route;
    for k in 0..rig.n {
        let p = &mut route.pulleys_mut()[k];
        p.centre = d
            .frames
            .point(rig.pulley_body[k], &rig.pulley_centre_local[k]);
        p.radius = rig.pulley_radius[k];
    }
    let normal = if rig.n > 0 {
        d.frames.rot[rig.pulley_body[0]] * rig.normal_local
    } else {
        Vector3::zeros()
    };
    route.set_normal(normal);
}

/// Path, gradient ∂ℓ/∂θ and force nodes of `cable` at the current poses.
fn eval_cable(m: &TwinModel, d: &mut TwinData, cable: Cable) -> Result<(), TwinError> {
    locate_pulleys(m, d, cable);
    let c = cable.index();
    let rig = &m.cables[c];
    let start = d.frames.point(0, &rig.spool_local);
    let end = d.frames.point(rig.end_body, &rig.end_local);
    let cd = &mut d.cables[c];
    cd.anchors = [start, end];
    cd.route
        .evaluate(&start, &end, &mut d.state.paths[c])
        .map_err(|source| TwinError::Cable {
            cable: rig.name,
            pulleys: rig.pulley_list(),
            source,
        })?;
    // ∂ℓ/∂θ_j = −Σ_{nodes on bodies b ≥ j} w · (a_j × (p − o_j)) = −a_j · (M_j − o_j × W_j), w the
    // force per unit tension, M_j = Σ p × w and W_j = Σ w over those nodes (suffix sums per body).
    let mut sums = BodySums::default();
    for_each_node(rig, d, c, |body, point, w| sums.add(body, point, &w));
    let f = &d.frames;
    let (moment, force) = sums.suffix();
    let grad = &mut d.cables[c].grad;
    for j in 0..3 {
        grad[j] = -f.axis[j].dot(&(moment[j] - f.origin[j].cross(&force[j])));
    }
    Ok(())
}

/// Per-body sums of the cable's force nodes (per unit tension): moments Σ p × w about the origin
/// and forces Σ w, each body's kept in a slot addressed by a constant index.
#[derive(Default)]
struct BodySums {
    moment: [Vector3<f64>; 3],
    force: [Vector3<f64>; 3],
}

impl BodySums {
    /// Adds the node of force `w` at `p` on body `body` (0, 1 or 2).
    #[inline]
    fn add(&mut self, body: usize, p: &Vector3<f64>, w: &Vector3<f64>) {
        let pw = p.cross(w);
        match body {
            0 => {
                self.moment[0] += pw;
                self.force[0] += w;
            }
            1 => {
                self.moment[1] += pw;
                self.force[1] += w;
            }
            _ => {
                self.moment[2] += pw;
                self.force[2] += w;
            }
        }
    }

    /// The sums over bodies b ≥ j for j = 0, 1, 2.
    fn suffix(&self) -> ([Vector3<f64>; 3], [Vector3<f64>; 3]) {
        let (m, w) = (&self.moment, &self.force);
        let (m12, w12) = (m[1] + m[2], w[1] + w[2]);
        ([m[0] + m12, m12, m[2]], [w[0] + w12, w12, w[2]])
    }
}

/// Tension of each cable in the current state, its forces on the bodies and the pulleys' contact
/// state; with `emit`, the taut/slack and contact-change events.
fn tensions(m: &TwinModel, d: &mut TwinData, emit: bool) {
    let prev_contact = d.state.pulleys.map(|p| p.in_contact);
    let prev_taut = d.state.tension.map(|t| t > 0.0);
    for c in 0..2 {
        let rig = &m.cables[c];
        let cd = &d.cables[c];
        let g = &cd.grad;
        let td = &d.state.theta_dot;
        let rate = g[0] * td[0] + g[1] * td[1] + g[2] * td[2];
        let l = d.state.paths[c].length;
        let l0 = d.state.rest_length[c];
        d.state.path_length[c] = l;
        d.state.length_rate[c] = rate;
        let stretch = l - l0;
        let t = if cd.cut || stretch <= 0.0 {
            0.0
        } else {
            let strain_rate = rate + d.state.omega[1 + c] * rig.ir;
            ((rig.ea * stretch + rig.damping * strain_rate) / l0).max(0.0)
        };
        d.state.tension[c] = t;
        pulley_states(m, d, c);
        if emit && prev_taut[c] != (t > 0.0) {
            let cable = rig.name;
            d.events.push(if t > 0.0 {
                TwinEvent::Taut { cable }
            } else {
                TwinEvent::Slack { cable, stretch }
            });
        }
    }
    if emit {
        for k in 0..4 {
            let p = d.state.pulleys[k];
            if p.in_contact != prev_contact[k] {
                d.events.push(if p.in_contact {
                    TwinEvent::ContactGained { pulley: p.point }
                } else {
                    TwinEvent::ContactLost { pulley: p.point }
                });
            }
        }
    }
}

/// The contact state and force of cable `c`'s pulleys at its tension.
fn pulley_states(m: &TwinModel, d: &mut TwinData, c: usize) {
    let t = d.state.tension[c];
    let rig = &m.cables[c];
    for k in 0..rig.n {
        let pc = &d.state.paths[c].pulleys[k];
        let s = &mut d.state.pulleys[rig.pulley[k].index()];
        s.in_contact = pc.in_contact;
        s.wrap_angle = pc.wrap_angle;
        s.clearance = pc.clearance;
        s.force = pc.force(t);
    }
}

/// Every state variable finite, or an error naming the first that is not.
fn check_finite(d: &TwinData) -> Result<(), TwinError> {
    const TH: [&str; 3] = ["theta[0]", "theta[1]", "theta[2]"];
    const TD: [&str; 3] = ["theta_dot[0]", "theta_dot[1]", "theta_dot[2]"];
    const OM: [&str; 3] = ["omega[0]", "omega[1]", "omega[2]"];
    const L: [&str; 2] = ["path length A", "path length B"];
    const L0: [&str; 2] = ["rest length A", "rest length B"];
    const T: [&str; 2] = ["tension A", "tension B"];
    let s = &d.state;
    let t = s.t;
    let bad = |q: &'static str, v: f64| -> Result<(), TwinError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(TwinError::NonFinite {
                quantity: q,
                value: v,
                t,
            })
        }
    };
    for k in 0..3 {
        bad(TH[k], s.theta[k])?;
        bad(TD[k], s.theta_dot[k])?;
        bad(OM[k], s.omega[k])?;
    }
    for c in 0..2 {
        bad(L[c], s.path_length[c])?;
        bad(L0[c], s.rest_length[c])?;
        bad(T[c], s.tension[c])?;
    }
    Ok(())
}

/// Hand Rapier the joint-limit constraints of the joints that can reach a limit in this step and
/// withdraw the others. Rapier's limit constraint has zero impulse bounds while the joint is inside
/// its limits, so a withdrawn constraint is one that could not act: the dynamics are unchanged, and
/// a step without them skips three constraint builds (about 4 % of a step, measured).
fn arm_limits(m: &TwinModel, w: &mut PhysicsWorld, near_limit: &[bool; 3]) {
    let Some((mb, _)) = w.multibody_joints.get_mut(m.joints[0]) else {
        return;
    };
    for k in 0..3 {
        let [lo, hi] = m.limits[k];
        let near = near_limit[k];
        if let Some(link) = mb.link_mut(m.link_ids[k]) {
            let data = &mut link.joint.data;
            if near != data.limit_axes.contains(JointAxesMask::ANG_X) {
                if near {
                    data.set_limits(JointAxis::AngX, [lo, hi]);
                } else {
                    data.limit_axes.remove(JointAxesMask::ANG_X);
                }
            }
        }
    }
}

/// Whether each joint can reach its limit in the coming step: the reach in one step at the current
/// rate, doubled, plus `LIMIT_ARM_MARGIN` for the rate's change.
fn limits_near(m: &TwinModel, d: &TwinData) -> [bool; 3] {
    let (theta, theta_dot) = (d.state.theta, d.state.theta_dot);
    [0, 1, 2].map(|k| {
        let reach = 2.0 * theta_dot[k].abs() * m.dt + LIMIT_ARM_MARGIN;
        let [lo, hi] = m.limits[k];
        theta[k] - reach <= lo || theta[k] + reach >= hi
    })
}
