//! Fault injection into a twin's data: a motor that stops, an encoder that freezes or reports one
//! wild reading, a payload that falls off K (cutting a cable is [`super::stages::cut_cable`]). Each
//! is a stage-like operation on ([`TwinModel`], [`TwinData`]) that reports a [`TwinEvent`]; none
//! allocates.

use super::data::TwinData;
use super::events::TwinEvent;
use super::hook::{grip, HookError, HookLoad, HookedPayload};
use super::model::TwinModel;
use lsms_control::Joint;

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
/// (the URDF's, `TwinModel::link_masses`), for the direct step at once and for Rapier's forearm
/// body when the pipeline next loads the state (`stages::rapier_world`). Nothing if no
/// payload hangs.
pub fn drop_payload(_m: &TwinModel, d: &mut TwinData) {
    let kg = d.payload_kg;
    if kg <= 0.0 {
        return;
    }
    d.payload_kg = 0.0;
    d.events.push(TwinEvent::PayloadDropped { kg });
}

/// Hang `kg` at K instead of the current payload (the inverse of [`drop_payload`]; `kg` ≥ 0).
pub fn set_payload(_m: &TwinModel, d: &mut TwinData, kg: f64) {
    d.payload_kg = kg.max(0.0);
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
