//! Fault injection into a twin's data: a motor that stops, an encoder that freezes or reports one
//! wild reading, a payload that falls off K (cutting a cable is [`super::stages::cut_cable`]). Each
//! is a stage-like operation on ([`TwinModel`], [`TwinData`]) that reports a [`TwinEvent`]; none
//! allocates except [`drop_payload`], which hands Rapier the forearm's new mass properties once.

use super::data::TwinData;
use super::dynamics::with_payload;
use super::events::TwinEvent;
use super::hook::{grip, HookError, HookLoad, HookedPayload};
use super::model::TwinModel;
use crate::convert::{to_rapier_mat, to_rapier_vec};
use lsms_control::Joint;
use nalgebra::{Matrix3, Point3};
use rapier3d_f64::dynamics::MassProperties;

/// Stall motor `motor` (0 waist, 1 spool A, 2 spool B): it stops at once and turns at speed 0 from
/// now on, whatever it is commanded ([`crate::motor::Motors::stall`]).
pub fn stall_motor(_m: &TwinModel, d: &mut TwinData, motor: usize) {
    d.motors.stall(motor);
    d.state.omega[motor] = 0.0;
    d.events.push(TwinEvent::MotorStalled { motor });
}

/// Freeze `joint`'s encoder: from now on it reports the reading it reports now.
pub fn freeze_encoder(_m: &TwinModel, d: &mut TwinData, joint: Joint) {
    let j = joint.index();
    d.encoder_stuck[j] = Some(d.state.theta_sensed[j]);
    d.events.push(TwinEvent::EncoderStuck { joint });
}

/// Offset `joint`'s current reading by `offset` rad: one sample off, until the sensors stage of
/// the next step reads the encoder again.
pub fn spike_encoder(_m: &TwinModel, d: &mut TwinData, joint: Joint, offset: f64) {
    d.state.theta_sensed[joint.index()] += offset;
    d.events.push(TwinEvent::EncoderSpike { joint, offset });
}

/// The sensors stage's part of the encoder faults: frozen readings stay frozen.
pub(crate) fn frozen_encoders(d: &mut TwinData) {
    for (j, stuck) in d.encoder_stuck.iter().enumerate() {
        if let Some(v) = stuck {
            d.state.theta_sensed[j] = *v;
        }
    }
}

/// Drop the payload at K: the forearm's mass, centre of mass and inertia become the link's own
/// (the URDF's), in the data the direct step reads and in the forearm's Rapier body (whose mass
/// properties Rapier recomputes at once, for the pipeline's steps). Nothing if no payload hangs.
pub fn drop_payload(m: &TwinModel, d: &mut TwinData) {
    let kg = d.payload_kg;
    if kg <= 0.0 {
        return;
    }
    let (mass, com, inertia) = m.forearm_bare;
    set_forearm_mass(m, d, mass, com, inertia);
    d.payload_kg = 0.0;
    d.events.push(TwinEvent::PayloadDropped { kg });
}

/// Hang `kg` at K instead of the current payload (the inverse of [`drop_payload`]; `kg` ≥ 0).
pub fn set_payload(m: &TwinModel, d: &mut TwinData, kg: f64) {
    let (mass, com, inertia) = m.forearm_bare;
    let (mass, com, inertia) = if kg > 0.0 {
        let (mt, c, i) = with_payload(mass, &com.coords, &inertia, &m.payload_local.coords, kg);
        (mt, Point3::from(c), i)
    } else {
        (mass, com, inertia)
    };
    set_forearm_mass(m, d, mass, com, inertia);
    d.payload_kg = kg.max(0.0);
}

/// The forearm's mass properties in the data and in its Rapier body.
fn set_forearm_mass(
    m: &TwinModel,
    d: &mut TwinData,
    mass: f64,
    com: Point3<f64>,
    inertia: Matrix3<f64>,
) {
    d.links.mass[2] = mass;
    d.links.com_local[2] = com;
    d.links.inertia_local[2] = inertia;
    let mp = MassProperties::with_inertia_matrix(
        to_rapier_vec(&com.coords),
        mass,
        to_rapier_mat(&inertia),
    );
    let w = d.world_mut();
    if let Some(rb) = w.bodies.get_mut(m.bodies[2]) {
        rb.set_additional_mass_properties(mp, true);
        rb.recompute_mass_properties_from_colliders(&w.colliders);
    }
}

/// Close the hook on a payload of `kg` resting on the pad under K, spilling `spill_kg_s` kg/s in
/// the air ([`super::hook`]): refused with a payload already on the hook, with a fixed payload at
/// K, off a pad or out of the hook's reach.
pub fn pick(m: &TwinModel, d: &mut TwinData, kg: f64, spill_kg_s: f64) -> Result<(), HookError> {
    if let Some(h) = &d.hook {
        return Err(HookError::Occupied { kg: h.kg });
    }
    if d.payload_kg > 0.0 {
        return Err(HookError::FixedPayload(d.payload_kg));
    }
    let k = d.frames.point(2, &m.payload_local);
    d.hook = Some(grip(
        kg,
        spill_kg_s,
        k,
        m.sling_m,
        &m.opts.terrain,
        m.opts.gravity,
    )?);
    d.events.push(TwinEvent::PayloadHooked { kg });
    Ok(())
}

/// Open the hook: the payload stays where it is (on a pad, or it falls if it is in the air) and
/// leaves the twin; the event gives its mass, position and the sling's tension at the release.
pub fn release(_m: &TwinModel, d: &mut TwinData) -> Result<HookedPayload, HookError> {
    let Some(h) = d.hook.take() else {
        return Err(HookError::Empty);
    };
    d.hook_load = HookLoad::default();
    d.events.push(TwinEvent::PayloadReleased {
        kg: h.kg,
        position: [h.position.x, h.position.y, h.position.z],
        sling_tension: h.sling_tension,
    });
    Ok(h)
}
