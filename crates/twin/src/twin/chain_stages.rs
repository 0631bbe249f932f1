//! The stages of one step of the bead-chain cable model ([`step`]; [`drive`] in prescribed
//! motion): the twin's own motor, waist-servo and kinematics stages ([`super::stages`]) around the
//! chains' spools, segment lengths, Rapier step and measures. None allocates.

use super::chains::{Chain, ChainRig, SPOOL_RAMP_S};
use super::data::TwinData;
use super::kinematics::LinkFrames;
use super::model::TwinModel;
use super::{stages, TwinError};
use crate::convert::{from_rapier_pose, from_rapier_vec, to_rapier_vec};
use crate::motor::MotorStep;
use nalgebra::Vector3;
use rapier3d_f64::dynamics::JointAxis;
use rapier3d_f64::pipeline::PhysicsWorld;

/// The model's bead chains, or the error of a model built without them.
fn rig(m: &TwinModel) -> Result<&ChainRig, TwinError> {
    m.chains
        .as_ref()
        .ok_or_else(|| TwinError::Model("the model has no bead chains".into()))
}

/// One physics step of the bead chains with motor commands ω_c = (ω_0c, ω_Ac, ω_Bc) (rad/s): the
/// stages motors → waist servo (θ̇0 = i0 ω̄0, Eq. 18) → [`chain_spools`] → [`chain_lengths`] →
/// [`chain_multibody`] → kinematics read back with the wrap model's paths at the new pose
/// (the cross-check) → [`measure_chains`]. No allocation.
pub fn step(m: &TwinModel, d: &mut TwinData, omega_c: &[f64; 3]) -> Result<(), TwinError> {
    rig(m)?;
    let t = data_state_t(d)?;
    const WC: [&str; 3] = ["omega_c[0]", "omega_c[1]", "omega_c[2]"];
    for (k, w) in omega_c.iter().enumerate() {
        if !w.is_finite() {
            return Err(TwinError::NonFinite {
                quantity: WC[k],
                value: *w,
                t,
            });
        }
    }
    let speeds = stages::motors(m, d, omega_c);
    stages::set_waist_rate(m, d, m.i0 * speeds.mean[0]);
    chain_spools(m, d, &speeds);
    chain_lengths(m, d);
    chain_multibody(m, d);
    if let Some(cd) = d.chains.as_deref_mut() {
        cd.state.omega = speeds.omega;
    }
    stages::sync_kinematics(m, d, m.dt)?;
    measure_chains(m, d);
    check_finite(d)
}

/// The chains' clock (s), or the error of a data made without chains.
fn data_state_t(d: &TwinData) -> Result<f64, TwinError> {
    d.chains
        .as_deref()
        .map(|cd| cd.state.t)
        .ok_or_else(|| TwinError::Model("the data has no bead chains".into()))
}

/// Stage: the spools pay out ℓ̇0 = −ω i r (Eq. 13) at the step's mean speeds, uniformly over each
/// chain's segments.
pub fn chain_spools(m: &TwinModel, d: &mut TwinData, speeds: &MotorStep) {
    let (Some(rig), Some(cd)) = (&m.chains, d.chains.as_deref_mut()) else {
        return;
    };
    for c in 0..2 {
        cd.state.rest_length[c] -= speeds.mean[1 + c] * rig.chains[c].ir * m.dt;
    }
}

/// Stage: each chain's rope-joint limits from its rest length ℓ0, with the static stretch
/// ℓ0 T/EA of the filtered tension in the closed loop of elastic chains
/// ([`super::chains::BeadOptions::elastic`]): N + 1 equal segments, or in prescribed motion a free
/// spool segment and N segments by their shares.
pub fn chain_lengths(m: &TwinModel, d: &mut TwinData) {
    let (Some(rig), Some(cd)) = (&m.chains, d.chains.as_deref()) else {
        return;
    };
    let elastic = rig.bopts.elastic && !rig.prescribed;
    let free_spool = rig.prescribed;
    let (rest, filtered) = (cd.state.rest_length, cd.tension_filtered);
    let w = stages::rapier_world(m, d);
    for (c, ch) in rig.chains.iter().enumerate() {
        let mut l = rest[c];
        if elastic && ch.ea > 0.0 {
            l *= 1.0 + filtered[c].max(0.0) / ch.ea;
        }
        // Prescribed motion: the spool segment is a free span (its rope never taut), the
        // chain's n segments share its length.
        let seg = if free_spool {
            (l / ch.n as f64).max(1e-6)
        } else {
            (l / (ch.n + 1) as f64).max(1e-6)
        };
        for (k, h) in ch.segs.iter().enumerate() {
            let max = match (free_spool, k) {
                (true, 0) => 1.0e3,
                (true, _) => ch.seg_share.get(k - 1).map_or(seg, |f| f * l),
                _ => seg,
            };
            if let Some(j) = w.impulse_joints.get_mut(*h, false) {
                j.data.set_limits(JointAxis::LinX, [0.0, max]);
            }
        }
    }
}

/// Stage: Rapier moves the crane and its chains by dt (the rope joints, and the beads' contacts
/// with their pulleys' colliders, where spreader contact emerges).
pub fn chain_multibody(m: &TwinModel, d: &mut TwinData) {
    stages::rapier_world(m, d).step();
}

/// Set cable `c`'s (0 = A, 1 = B) rest length ℓ0 (m), its segments uniformly
/// ([`chain_lengths`]); nothing for another cable index or a length that is not finite and > 0.
pub fn set_chain_rest(m: &TwinModel, d: &mut TwinData, c: usize, rest: f64) {
    if let Some(cd) = d.chains.as_deref_mut() {
        if c < 2 && rest.is_finite() && rest > 0.0 {
            cd.state.rest_length[c] = rest;
            chain_lengths(m, d);
        }
    }
}

/// Point `i` of chain `ch` in {G}: 0 the spool point, 1..=n the beads (rope: particles), n + 1 the
/// attachment point.
pub(crate) fn node(ch: &Chain, w: &PhysicsWorld, frames: &LinkFrames, i: usize) -> Vector3<f64> {
    if i == 0 {
        return (frames.pose(0) * ch.spool_local).coords;
    }
    if i > ch.n {
        return (frames.pose(ch.end_body) * ch.end_local).coords;
    }
    match ch.soft {
        Some(h) => w.soft_bodies.get(h).map_or(Vector3::zeros(), |sb| {
            from_rapier_vec(sb.particle_position(i - 1))
        }),
        None => from_rapier_vec(w.bodies[ch.beads[i - 1]].translation()),
    }
}

/// Rapier's substep (s): joint and contact impulses are per substep.
pub(crate) fn substep_dt(m: &TwinModel, rig: &ChainRig) -> f64 {
    m.dt / rig.bopts.solver_iterations.max(1) as f64
}

/// Force (N) of segment `k` of chain `ch`: the rope joint's (beads: k = 0 the spool segment, n the
/// attachment segment; the impulse of the rope's coupled distance limit, stored in the LinX limit)
/// or the rope edge's (rope: k = 0 from the spool-end particle, n − 1 the last) impulse per
/// substep `sub` (s).
pub(crate) fn seg_force(ch: &Chain, w: &PhysicsWorld, sub: f64, k: usize) -> f64 {
    match ch.soft {
        Some(h) => w.soft_bodies.get(h).map_or(0.0, |sb| {
            sb.edges().get(k).map_or(0.0, |e| e.impulse().max(0.0)) / sub
        }),
        None => ch.segs.get(k).map_or(0.0, |h| {
            w.impulse_joints.get(*h).map_or(0.0, |j| {
                j.data
                    .limits(JointAxis::LinX)
                    .map_or(0.0, |l| l.impulse.abs())
                    / sub
            })
        }),
    }
}

/// Stage: the chains' state from the world Rapier left: chain lengths, tensions (the spool
/// segment's; in prescribed motion the one that reaches the attachment), each pulley's narrow-phase
/// contact, normal force and smallest gap, the wrap model's lengths and contacts at the pose (the
/// cross-check), the filtered tensions, θ, θ̇ and the sensed angles; in prescribed motion past the
/// settling, the run's figures.
pub fn measure_chains(m: &TwinModel, d: &mut TwinData) {
    let (Some(rig), Some(cd)) = (&m.chains, d.chains.as_deref_mut()) else {
        return;
    };
    let ts = &d.state;
    let w = &d.rapier.world.0;
    let frames = &d.frames;
    let dt = m.dt;
    let sub = substep_dt(m, rig);
    for c in 0..2 {
        let ch = &rig.chains[c];
        let n_nodes = ch.n + 2;
        let mut length = 0.0;
        let mut prev = node(ch, w, frames, 0);
        for i in 1..n_nodes {
            let x = node(ch, w, frames, i);
            length += (x - prev).norm();
            prev = x;
        }
        cd.state.path_length[c] = length;
        cd.state.wrap_length[c] = ts.paths[c].length;
        // Prescribed motion: the tension that reaches the attachment, past every pulley.
        let t = match (rig.prescribed, ch.soft.is_some()) {
            (true, true) => seg_force(ch, w, sub, ch.n - 1),
            (true, false) => seg_force(ch, w, sub, ch.n),
            (false, _) => seg_force(ch, w, sub, 0),
        };
        for (k, (p, col, r)) in ch.pulleys.iter().enumerate() {
            let mut f = 0.0;
            let mut touching = false;
            for pair in w.narrow_phase.contact_pairs_with(*col) {
                if pair.has_any_active_contact() {
                    // A pair's impulse is summed over the step's substeps (measured on a
                    // rope over one pulley: Σ impulse / dt = 2 T sin(φ/2) at 4 and at 16
                    // substeps).
                    let i = pair.total_impulse_magnitude();
                    f += i / dt;
                    if i > 0.0 {
                        touching = true;
                    }
                }
            }
            let cp = w.colliders[*col].position();
            let centre = from_rapier_vec(cp.translation);
            let axis = from_rapier_pose(cp).rotation * Vector3::y();
            let mut gap = f64::INFINITY;
            for i in 1..n_nodes - 1 {
                let d = node(ch, w, frames, i) - centre;
                gap = gap.min((d - axis * d.dot(&axis)).norm() - r);
            }
            let slot = p.index();
            let s = &mut cd.state.pulleys[slot];
            s.in_contact = touching;
            s.normal_force = f;
            s.gap = gap;
            cd.state.wrap_contact[slot] = ts.paths[c].pulleys[k].in_contact;
        }
        cd.state.tension[c] = t;
    }
    let tau = rig.bopts.stretch_tau;
    let a = if tau > 0.0 { dt / (tau + dt) } else { 1.0 };
    for c in 0..2 {
        let t = cd.state.tension[c];
        cd.tension_filtered[c] += a * (t - cd.tension_filtered[c]);
    }
    cd.state.theta = ts.theta;
    cd.state.theta_dot = ts.theta_dot;
    cd.state.t = ts.t;
    let o = &m.opts;
    cd.state.theta_sensed = o.sensors.sense(&ts.theta, o.seed, ts.t);
    if rig.prescribed && !cd.prescribed.settling {
        let spool = frames.pose(0);
        let span = [0, 1].map(|c| {
            let ch = &rig.chains[c];
            ((spool * ch.spool_local).coords - node(ch, w, frames, 1)).norm()
        });
        let s = cd.state;
        let st = &mut cd.prescribed.stats;
        for c in 0..2 {
            st.max_length_err[c] =
                st.max_length_err[c].max((s.path_length[c] - s.wrap_length[c]).abs());
            let k = st.steps as f64;
            st.tension_mean[c] = (st.tension_mean[c] * k + s.tension[c]) / (k + 1.0);
            let tr = &mut st.tension_range[c];
            if s.tension[c] < tr[0] {
                tr[0] = s.tension[c];
                st.tension_extreme_t[c][0] = s.t;
            }
            if s.tension[c] > tr[1] {
                tr[1] = s.tension[c];
                st.tension_extreme_t[c][1] = s.t;
            }
            let sr = &mut st.span_range[c];
            sr[0] = sr[0].min(span[c]);
            sr[1] = sr[1].max(span[c]);
        }
        if s.tension[1] > 0.0 && !s.pulleys[lsms_control::Pulley::F.index()].in_contact {
            st.f_lift_steps += 1;
        }
        st.steps += 1;
    }
}

/// One step of prescribed motion of the bead chains (a model whose chains were built for it,
/// `ChainRig::prescribed`): the kinematic joints move to θ in this step, each chain's spool-end
/// bead is pulled toward its spool point by `tension` (N; ramped up over [`SPOOL_RAMP_S`] while the
/// chains settle), Rapier steps the chains over the pulleys, and the wrap model is evaluated at
/// the new pose for the cross-check ([`measure_chains`]). No allocation.
pub fn drive(
    m: &TwinModel,
    d: &mut TwinData,
    theta: &[f64; 3],
    tension: &[f64; 2],
) -> Result<(), TwinError> {
    let rig = rig(m)?;
    let t = data_state_t(d)?;
    const Q: [&str; 5] = ["theta[0]", "theta[1]", "theta[2]", "tension A", "tension B"];
    for (k, v) in theta.iter().chain(tension.iter()).enumerate() {
        if !v.is_finite() {
            return Err(TwinError::NonFinite {
                quantity: Q[k],
                value: *v,
                t,
            });
        }
    }
    let Some(cd) = d.chains.as_deref_mut().filter(|_| rig.prescribed) else {
        return Err(TwinError::Model(
            "drive needs a bead twin built for prescribed motion".into(),
        ));
    };
    cd.prescribed.tension = *tension;
    let ramp = if cd.prescribed.settling {
        (cd.state.t / SPOOL_RAMP_S).min(1.0)
    } else {
        1.0
    };
    let tension = &[tension[0] * ramp, tension[1] * ramp];
    let spool = d.frames.pose(0);
    stages::prescribe_joints(m, d, theta)?;
    let w = stages::rapier_world(m, d);
    for (c, ch) in rig.chains.iter().enumerate() {
        let s = (spool * ch.spool_local).coords;
        let pull = |x1: Vector3<f64>| (s - x1) / (s - x1).norm().max(1e-9) * tension[c].max(0.0);
        if let Some(sb) = ch.soft.and_then(|h| w.soft_bodies.get_mut(h)) {
            let f = pull(from_rapier_vec(sb.particle_position(0)));
            sb.reset_forces(false);
            sb.add_particle_force(0, to_rapier_vec(&f), true);
        } else if let Some(rb) = ch.beads.first().and_then(|h| w.bodies.get_mut(*h)) {
            let f = pull(from_rapier_vec(rb.translation()));
            rb.reset_forces(false);
            rb.add_force(to_rapier_vec(&f), true);
        }
    }
    w.step();
    stages::sync_kinematics(m, d, m.dt)?;
    measure_chains(m, d);
    check_finite(d)
}

/// The chains' settling at their start pose is over ([`crate::beads::BeadTwin::prescribed`]): the
/// clock restarts at 0, and the run's figures are kept from now on.
pub(crate) fn end_settling(d: &mut TwinData) {
    d.state.t = 0.0;
    if let Some(cd) = d.chains.as_deref_mut() {
        cd.state.t = 0.0;
        cd.prescribed.settling = false;
    }
}

/// The chains' state variables finite, or an error naming the first that is not.
fn check_finite(d: &TwinData) -> Result<(), TwinError> {
    let Some(cd) = d.chains.as_deref() else {
        return Ok(());
    };
    let s = &cd.state;
    let vals = [
        ("theta[0]", s.theta[0]),
        ("theta[1]", s.theta[1]),
        ("theta[2]", s.theta[2]),
        ("tension A", s.tension[0]),
        ("tension B", s.tension[1]),
        ("path length A", s.path_length[0]),
        ("path length B", s.path_length[1]),
    ];
    for (q, v) in vals {
        if !v.is_finite() {
            return Err(TwinError::NonFinite {
                quantity: q,
                value: v,
                t: s.t,
            });
        }
    }
    Ok(())
}
