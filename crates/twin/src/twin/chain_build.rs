//! Building the bead chains into a [`TwinModel`] ([`add_chains`]): each cable's chain of beads (or
//! Rapier's soft-body rope) laid along the wrap path, pinned to the spool point and the attachment,
//! over bead-side pulley colliders, inserted into the model's Rapier world once; the template data
//! gets the chains' state at the start pose.

use super::build::check;
use super::chain_stages::{chain_lengths, measure_chains};
use super::chains::{
    BeadOptions, BeadPulley, BeadState, Chain, ChainData, ChainKind, ChainRig, ChainStats,
    PrescribedMode,
};
use super::model::TwinModel;
use super::{stages, TwinError};
use crate::cable::CablePath;
use crate::convert::{compose_poses, from_rapier_vec, to_rapier_vec};
use lsms_control::{Cable, Point, Pulley};
use lsms_model::urdf::CraneModel;
use nalgebra::{Rotation3, Unit, Vector3};
use rapier3d_f64::dynamics::{RigidBodyBuilder, RopeJointBuilder, SphericalJointBuilder};
use rapier3d_f64::dynamics::{SoftBodyBuilder, SoftBodyMaterial, SpringCoefficients};
use rapier3d_f64::geometry::{ColliderBuilder, Group, InteractionGroups};

/// Check the bead options once, where they enter (`prescribed`: the chains are built for
/// prescribed motion), naming the one at fault.
pub(crate) fn check_bead_options(bopts: &BeadOptions, prescribed: bool) -> Result<(), TwinError> {
    let b = bopts;
    check(
        "beads",
        b.beads as f64,
        (1..=10_000).contains(&b.beads),
        "must be 1..=10000",
    )?;
    check(
        "bead_radius",
        b.bead_radius,
        b.bead_radius >= 0.0,
        "must be >= 0",
    )?;
    check(
        "chain",
        1.0,
        prescribed || b.chain != ChainKind::Rope,
        "the rope chain runs prescribed motion only (BeadTwin::prescribed)",
    )?;
    check("rope_hz", b.rope_hz, b.rope_hz > 0.0, "must be > 0")?;
    check(
        "linear_damping",
        b.linear_damping,
        b.linear_damping >= 0.0,
        "must be >= 0",
    )?;
    check(
        "stretch_tau",
        b.stretch_tau,
        b.stretch_tau >= 0.0,
        "must be >= 0",
    )
}

/// Check the inputs of prescribed motion once, where they enter: the spool spans (m) and the spool
/// tensions (N) of A, B, each finite and ≥ 0.
pub(crate) fn check_prescribed(spool_span: &[f64; 2], tension: &[f64; 2]) -> Result<(), TwinError> {
    const SPAN: [&str; 2] = ["spool_span[0]", "spool_span[1]"];
    const TENSION: [&str; 2] = ["tension[0]", "tension[1]"];
    for c in 0..2 {
        let v = spool_span[c];
        check(SPAN[c], v, v >= 0.0, "must be a finite length >= 0")?;
    }
    for c in 0..2 {
        let v = tension[c];
        check(TENSION[c], v, v >= 0.0, "must be a finite force >= 0")?;
    }
    Ok(())
}

/// Beads (rope: edges) of cables A, B for `beads` on the longer cable, in proportion to the rest
/// lengths `rest` (same spacing), at least 1 each.
pub fn chain_counts(beads: usize, rest: [f64; 2]) -> [usize; 2] {
    let l_max = rest[0].max(rest[1]);
    rest.map(|l| ((beads as f64 * l / l_max).round() as usize).max(1))
}

/// Build the bead chains of `model`'s cables with `bopts` into `tm`'s Rapier world and give its
/// template data their state: chains laid along the wrap path at the template's pose (rest lengths
/// at its static tension), or, for prescribed motion (`lay`), from `lay[c]` (m) past the spool point
/// to the attachment with the crane's joints made kinematic, refined on the stretches `fine[c]`
/// ([`BeadOptions::refine`]). The options are checked by [`check_bead_options`].
pub(crate) fn add_chains(
    tm: &mut TwinModel,
    model: &CraneModel,
    bopts: BeadOptions,
    lay: Option<[f64; 2]>,
    fine: &[Vec<(f64, f64)>; 2],
) -> Result<(), TwinError> {
    let mut d = tm.make_data();
    let bodies = tm.body_handles();
    let s0 = d.state;
    let counts = chain_counts(bopts.beads, s0.rest_length);
    let n_of = |c: usize| counts[c];
    let seg_max = (0..2)
        .map(|c| s0.rest_length[c] / (n_of(c) + 1) as f64)
        .fold(0.0, f64::max);
    let r_min = Cable::ALL
        .into_iter()
        .flat_map(|c| {
            let r = tm.cable(c);
            r.pulley_collider.into_iter().take(r.n)
        })
        .filter_map(|h| {
            d.rapier.world.0.colliders[h]
                .shape()
                .as_cylinder()
                .map(|cy| cy.radius)
        })
        .fold(f64::INFINITY, f64::min);
    let rb = if bopts.bead_radius > 0.0 {
        bopts.bead_radius
    } else if bopts.chain == ChainKind::Rope {
        // The wire's thickness: it touches nothing but the pulleys, so thin.
        (0.25 * r_min).min(0.5 * seg_max).max(1e-4)
    } else {
        (0.6 * seg_max).min(0.9 * r_min).max(1e-4)
    };
    let mut chains = Vec::with_capacity(2);
    let mut rests = [0.0; 2];
    {
        let w = stages::rapier_world(tm, &mut d);
        let ip = &mut w.integration_parameters;
        ip.num_solver_iterations = bopts.solver_iterations.max(1);
        ip.num_internal_pgs_iterations = bopts.pgs_iterations.max(1);
        ip.num_internal_stabilization_iterations = 1;
        ip.contact_softness.natural_frequency = bopts.contact_hz;
        // Rapier 0.36 keeps a pair's old contact points while it moved less than the recycle
        // distance (5 cm by default): over 2 cm pulleys that leaves stale normals, which pull
        // on the chain tangentially (measured: a 5 N drop of B's 51 N tension across one bead
        // at F) and stale contact flags. Every pair is recomputed every step.
        ip.contact_recycling = false;
        // Fixed substeps, so that an edge impulse over the substep is the rope's tension.
        ip.soft_bodies.max_extra_substeps = 0;
        ip.static_contact_softness.natural_frequency = 2.0 * bopts.contact_hz;
    }
    for cable in Cable::ALL {
        let c = cable.index();
        let rig = tm.cable(cable);
        let (spool_local, end_body, end_local, ir) =
            (rig.spool_local, rig.end_body, rig.end_local, rig.ir);
        let spec = &model.cables[c];
        let mut n = n_of(c);
        let refined = lay.is_some()
            && bopts.chain == ChainKind::Beads
            && bopts.refine > 1
            && !fine[c].is_empty();
        let bead_group = Group::from_bits_truncate(1 << (8 + c));
        let mut pulley_bits = 0u32;
        let mut pulleys = Vec::new();
        let mut centres = Vec::new();
        let mut normal = Vector3::y();
        let w = stages::rapier_world(tm, &mut d);
        for k in 0..rig.n {
            let (pulley, body, collider) =
                (rig.pulley[k], rig.pulley_body[k], rig.pulley_collider[k]);
            let (local, r, half, pos) = {
                let col = &w.colliders[collider];
                let cy = col.shape().as_cylinder().ok_or_else(|| {
                    TwinError::Model(format!("pulley {} collider is not a cylinder", pulley))
                })?;
                (
                    *col.position_wrt_parent().unwrap_or(col.position()),
                    cy.radius,
                    cy.half_height,
                    compose_poses(
                        w.bodies[bodies[body]].position(),
                        col.position_wrt_parent().unwrap_or(col.position()),
                    ),
                )
            };
            centres.push(pos.translation.vector);
            if k == 0 {
                normal = pos.rotation * Vector3::y();
            }
            let bit = 1u32 << pulley.index();
            pulley_bits |= bit;
            // Axially extended (≥ 3 r_bead) so that a bead meets the cylindrical face with an
            // in-plane normal instead of sliding off the rim out of the cable plane.
            let seg_c = match lay {
                Some(d0) => (s0.paths[c].length - d0[c]) / n as f64,
                None => s0.rest_length[c] / (n + 1) as f64,
            };
            // Beads' centres are the vertices of a polygon inscribed in their circle
            // (its length s per angle s/R matches the arc r·δ at R = r + s²/(24 r)); a rope's
            // segments touch the pulley, so its polygon circumscribes the inner circle
            // (ρ = r − s²/(12 r)).
            let arc = match (bopts.arc_correction && r > 0.0, bopts.chain) {
                (false, _) => 0.0,
                (true, ChainKind::Beads) if refined => {
                    let s = seg_c / bopts.refine as f64;
                    s * s / (24.0 * r)
                }
                (true, ChainKind::Beads) => seg_c * seg_c / (24.0 * r),
                (true, ChainKind::Rope) => -seg_c * seg_c / (12.0 * r),
            };
            let col = ColliderBuilder::cylinder(half.max(3.0 * rb), (r - rb + arc).max(1e-4))
                .position(local)
                .density(0.0)
                .friction(0.0)
                .restitution(0.0)
                .collision_groups(InteractionGroups::new(
                    Group::from_bits_truncate(bit),
                    bead_group,
                    Default::default(),
                ))
                .build();
            let h = w
                .colliders
                .insert_with_parent(col, bodies[body], &mut w.bodies);
            pulleys.push((pulley, h, r));
        }
        // The chain's beads (the rope's wire) meet only this cable's pulleys.
        let bead_groups = InteractionGroups::new(
            bead_group,
            Group::from_bits_truncate(pulley_bits),
            Default::default(),
        );
        let rest = s0.rest_length[c];
        let path = &s0.paths[c];
        let dense = dense_path(path, &centres, &normal);
        let total: f64 = dense.windows(2).map(|q| (q[1] - q[0]).norm()).sum();
        // Prescribed motion: the chain covers the path from d0 on, bead 1 at d0.
        let d0 = lay.map(|d| d[c]);
        if let Some(d0) = d0 {
            if d0 >= total {
                return Err(TwinError::BadOption {
                    name: "spool_span",
                    value: d0,
                    reason: "is longer than the cable's path",
                });
            }
        }
        let rest = d0.map_or(rest, |d0| total - d0);
        // Refined chain: segment lengths from the spool end, s on the coarse stretches and
        // s / refine on the fine ones (each stretch split evenly).
        let mut seg_share = Vec::new();
        // (`refined` holds only for prescribed motion, where the chain starts at d0.)
        if refined {
            let s_c = rest / n as f64;
            let s_f = s_c / bopts.refine as f64;
            // Fine stretches in distance v from the spool-end bead, merged.
            let mut iv: Vec<(f64, f64)> = fine[c]
                .iter()
                .map(|&(a, b)| ((rest - b).max(0.0), (rest - a).min(rest)))
                .filter(|(a, b)| b > a)
                .collect();
            iv.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut merged: Vec<(f64, f64)> = Vec::new();
            for (a, b) in iv {
                match merged.last_mut() {
                    Some(m) if a <= m.1 + s_c => m.1 = m.1.max(b),
                    _ => merged.push((a, b)),
                }
            }
            let mut v = 0.0;
            let piece = |from: f64, to: f64, s: f64, out: &mut Vec<f64>| {
                let l = to - from;
                if l > 1e-9 {
                    let m = (l / s).ceil().max(1.0) as usize;
                    out.extend(std::iter::repeat_n(l / m as f64, m));
                }
            };
            let mut lens = Vec::new();
            for (a, b) in merged {
                piece(v, a, s_c, &mut lens);
                piece(a.max(v), b, s_f, &mut lens);
                v = b.max(v);
            }
            piece(v, rest, s_c, &mut lens);
            n = lens.len();
            seg_share = lens.iter().map(|l| l / rest).collect();
        }
        let bead_mass = spec.mass_per_length * rest / n as f64;
        let rope = bopts.chain == ChainKind::Rope;
        let mut beads = Vec::with_capacity(n);
        for i in 0..if rope { 0 } else { n } {
            let x = match d0 {
                Some(d0) if !seg_share.is_empty() => {
                    at_length(&dense, d0 + rest * seg_share[..i].iter().sum::<f64>())
                }
                Some(d0) => at_length(&dense, d0 + rest * i as f64 / n as f64),
                None => at_length(&dense, total * (i + 1) as f64 / (n + 1) as f64),
            };
            let inertia = bead_mass.max(bopts.min_bead_inertia).max(1e-9);
            let body = RigidBodyBuilder::dynamic()
                .translation(to_rapier_vec(&x))
                .gravity_scale(bead_mass / inertia)
                .linear_damping(bopts.linear_damping)
                .lock_rotations()
                .can_sleep(false)
                .build();
            let h = w.bodies.insert(body);
            let col = ColliderBuilder::ball(rb)
                .mass(inertia)
                .friction(0.0)
                .restitution(0.0)
                .collision_groups(bead_groups)
                .build();
            w.colliders.insert_with_parent(col, h, &mut w.bodies);
            beads.push(h);
        }
        let seg = if d0.is_some() {
            rest / n as f64
        } else {
            rest / (n + 1) as f64
        };
        // Rapier 0.36 solves a rope joint's coupled distance limit only between rigid bodies
        // (its multibody path treats the limit as uncoupled), so each chain end is a massless-
        // ish anchor body held on the link by a spherical joint, and all ropes join rigid bodies.
        let anchor = |w: &mut rapier3d_f64::pipeline::PhysicsWorld, x: Vector3<f64>| {
            w.bodies.insert(
                RigidBodyBuilder::dynamic()
                    .translation(to_rapier_vec(&x))
                    .additional_mass(bead_mass.max(bopts.min_bead_inertia).max(1e-9))
                    .gravity_scale(bead_mass / bead_mass.max(bopts.min_bead_inertia).max(1e-9))
                    .lock_rotations()
                    .can_sleep(false)
                    .build(),
            )
        };
        let zero = to_rapier_vec(&Vector3::zeros());
        let start = w.bodies[bodies[0]]
            .position()
            .transform_point(to_rapier_vec(&spool_local.coords));
        let endp = w.bodies[bodies[end_body]]
            .position()
            .transform_point(to_rapier_vec(&end_local.coords));
        let a0 = anchor(w, from_rapier_vec(start));
        let a1 = anchor(w, from_rapier_vec(endp));
        let pin0 = SphericalJointBuilder::new()
            .local_anchor1(to_rapier_vec(&spool_local.coords))
            .local_anchor2(zero)
            .contacts_enabled(false)
            .build();
        w.impulse_joints.insert(bodies[0], a0, pin0, true);
        let pin1 = SphericalJointBuilder::new()
            .local_anchor1(to_rapier_vec(&end_local.coords))
            .local_anchor2(zero)
            .contacts_enabled(false)
            .build();
        w.impulse_joints.insert(bodies[end_body], a1, pin1, true);
        let mut segs = Vec::with_capacity(n + 1);
        let mut soft = None;
        if rope {
            // n + 1 particles from d0 to the attachment, n tension-only edges, colliding as a
            // frictionless wire of radius rb with this cable's pulleys only; the last particle
            // attached to the attachment anchor.
            let d0 = d0.unwrap_or(0.0);
            // Particles on the wrap path, those on a wrapped pulley's arc pushed out to the
            // circumradius ρ/cos(δ/2) of the polygon whose segments touch the inner circle ρ
            // (collider + wire), so that the rope starts clear of the pulleys.
            let seg = rest / n as f64;
            let pts: Vec<_> = (0..=n)
                .map(|i| {
                    let mut x = at_length(&dense, d0 + rest * i as f64 / n as f64);
                    for (k, (_, _, r)) in pulleys.iter().enumerate() {
                        if !path.pulleys()[k].in_contact {
                            continue;
                        }
                        let d = x - centres[k];
                        let d = d - normal * d.dot(&normal);
                        let rho = r - seg * seg / (12.0 * r);
                        if d.norm() < r + 1e-6 && rho > 0.0 {
                            let big = rho / (0.5 * seg / rho).min(1.2).cos();
                            x += d.normalize() * (big - d.norm());
                        }
                    }
                    to_rapier_vec(&x)
                })
                .collect();
            let edges: Vec<[u32; 2]> = (0..n as u32).map(|i| [i, i + 1]).collect();
            let material = SoftBodyMaterial {
                edge_softness: SpringCoefficients {
                    natural_frequency: bopts.rope_hz,
                    damping_ratio: 1.0,
                },
                ..SoftBodyMaterial::default()
            };
            let pm = spec.mass_per_length * rest / (n + 1) as f64;
            let inertia = pm.max(bopts.min_bead_inertia).max(1e-9);
            let wire = ColliderBuilder::ball(rb)
                .density(0.0)
                .friction(0.0)
                .restitution(0.0)
                .collision_groups(bead_groups);
            let builder = SoftBodyBuilder::new(pts)
                .edges(edges.clone())
                .wire(edges)
                .tension_only()
                .material(material)
                .particle_radius(rb)
                .particle_mass(inertia)
                .gravity_scale(pm / inertia)
                .linear_damping(bopts.linear_damping)
                .can_sleep(false)
                .surface_collider(wire);
            let h = w.insert_soft_body(builder);
            if let Some(sb) = w.soft_bodies.get_mut(h) {
                sb.attach_particle(n, a1, &w.bodies);
            }
            soft = Some(h);
        } else {
            let mut prev = a0;
            for (k, &b) in beads.iter().chain(std::iter::once(&a1)).enumerate() {
                let l = match k {
                    0 => seg,
                    _ => seg_share.get(k - 1).map_or(seg, |f| f * rest),
                };
                let j = RopeJointBuilder::new(l).contacts_enabled(false).build();
                segs.push(w.impulse_joints.insert(prev, b, j, true));
                prev = b;
            }
        }
        rests[c] = rest;
        chains.push(Chain {
            n,
            anchors: [a0, a1],
            beads,
            segs,
            soft,
            spool_local,
            end_body,
            end_local,
            ir,
            ea: spec.ea * tm.opts.ea_scale,
            pulleys,
            seg_share,
        });
    }
    let chain_b = chains.pop().expect("two chains");
    let chain_a = chains.pop().expect("two chains");
    let pulleys = Pulley::ALL.map(|point| BeadPulley {
        point,
        in_contact: false,
        normal_force: 0.0,
        gap: 0.0,
    });
    tm.chains = Some(ChainRig {
        chains: [chain_a, chain_b],
        bopts,
        bead_radius: rb,
        k_local: model.point(Point::K),
        prescribed: lay.is_some(),
    });
    d.chains = Some(Box::new(ChainData {
        state: BeadState {
            t: 0.0,
            theta: s0.theta,
            theta_dot: s0.theta_dot,
            theta_sensed: s0.theta_sensed,
            omega: [0.0; 3],
            rest_length: rests,
            path_length: [0.0; 2],
            wrap_length: [s0.paths[0].length, s0.paths[1].length],
            tension: s0.tension,
            pulleys,
            wrap_contact: [false; 4],
        },
        tension_filtered: s0.tension,
        prescribed: PrescribedMode {
            settling: true,
            tension: s0.tension,
            stats: ChainStats::new(),
        },
    }));
    if lay.is_some() {
        stages::set_kinematic(tm, &mut d, true)?;
    }
    chain_lengths(tm, &mut d);
    measure_chains(tm, &mut d);
    tm.template = d;
    Ok(())
}

/// Points of the wrap path of `path` densified with arcs over the wrapped pulleys (centres `c`).
fn dense_path(
    path: &CablePath,
    centres: &[Vector3<f64>],
    normal: &Vector3<f64>,
) -> Vec<Vector3<f64>> {
    let pts = path.points();
    let mut out = vec![pts[0]];
    let mut i = 1;
    for (k, pc) in path.pulleys().iter().enumerate() {
        if !pc.in_contact || i + 1 >= pts.len() {
            continue;
        }
        let (a, b) = (pts[i], pts[i + 1]);
        let c = centres[k];
        let (ra, rb) = (a - c, b - c);
        let mut ang = ra.angle(&rb);
        if ra.cross(&rb).dot(normal) < 0.0 {
            ang = -ang;
        }
        let m = 16;
        for s in 0..=m {
            let rot = Rotation3::from_axis_angle(
                &Unit::new_normalize(*normal),
                ang * s as f64 / m as f64,
            );
            out.push(c + rot * ra);
        }
        i += 2;
    }
    out.extend_from_slice(&pts[i..]);
    out
}

/// Point at arc length `s` along the polyline `p`.
fn at_length(p: &[Vector3<f64>], mut s: f64) -> Vector3<f64> {
    for w in p.windows(2) {
        let l = (w[1] - w[0]).norm();
        if s <= l && l > 0.0 {
            return w[0] + (w[1] - w[0]) * (s / l);
        }
        s -= l;
    }
    *p.last().expect("non-empty path")
}
