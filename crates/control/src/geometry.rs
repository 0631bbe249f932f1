//! Frames, rotations (Eq. 1), forward kinematics, and the fixed distances d_XY and structural angles θ_Z
//! of Assumption 2.
//!
//! Points A, B, C are given in {0} (the waist frame, north-east-down, origin on the waist axis at the
//! base); D, E, F, G in {1} with origin C; H, I, J, K in {2} with origin G. The crane's plane is the x–z
//! plane of {0} and the x–y plane of {1} and {2}.

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::TAU;

/// A vector in R³ (metres), f64.
pub type Vec3 = Vector3<f64>;

/// R_0^G(θ0) of Eq. (1): rotation of the waist frame {0} about z of the ground frame {G}.
pub fn r0g(theta0: f64) -> Matrix3<f64> {
    let (s, c) = theta0.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// R_1^0(θ1) of Eq. (1): shoulder frame {1} in {0} (rotation about z by θ1, then about x by −90°).
pub fn r10(theta1: f64) -> Matrix3<f64> {
    let (s, c) = theta1.sin_cos();
    Matrix3::new(c, -s, 0.0, 0.0, 0.0, 1.0, -s, -c, 0.0)
}

/// R_2^1(θ2) of Eq. (1): elbow frame {2} in {1} (rotation about z by θ2).
pub fn r21(theta2: f64) -> Matrix3<f64> {
    let (s, c) = theta2.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// The named points A–K of Fig. 1–2, each in the frame of the link that carries it (see module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CranePoints {
    /// Spool A exit point, in {0}.
    pub a: Vec3,
    /// Spool B exit point, in {0}.
    pub b: Vec3,
    /// Shoulder joint, in {0}.
    pub c: Vec3,
    /// Spreader pulley D, in {1}.
    pub d: Vec3,
    /// Cable A attachment E, in {1}.
    pub e: Vec3,
    /// Internal pulley F (always carries cable B), in {1}.
    pub f: Vec3,
    /// Elbow joint G, in {1}.
    pub g: Vec3,
    /// Spreader pulley H, in {2}.
    pub h: Vec3,
    /// Spreader pulley I, in {2}.
    pub i: Vec3,
    /// Cable B attachment J, in {2}.
    pub j: Vec3,
    /// End effector K, in {2}.
    pub k: Vec3,
}

/// Gear ratios and spool radii of Eq. (13) and (18).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Actuation {
    /// Waist gear ratio i_0 (joint rad per motor rad), Eq. (18).
    pub i0: f64,
    /// Motor A gear ratio i_A (spool rad per motor rad), Eq. (13).
    pub i_a: f64,
    /// Motor B gear ratio i_B (spool rad per motor rad), Eq. (13).
    pub i_b: f64,
    /// Spool A radius r_A (m), Eq. (13).
    pub r_a: f64,
    /// Spool B radius r_B (m), Eq. (13).
    pub r_b: f64,
}

/// The crane as the controller knows it: points A–K and actuation (Assumption 2 and Eq. 13).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Geometry {
    /// The named points, each in its link's frame.
    pub points: CranePoints,
    /// Gear ratios and spool radii.
    pub actuation: Actuation,
}

/// Positions of the points A–K in the ground frame {G} for one θ (forward kinematics, Eq. 1): the
/// same named points as [`CranePoints`], all in {G}.
pub type GroundPoints = CranePoints;

/// The frames {0}, {1}, {2} in {G} for θ (Eq. 1): each link's rotation R_i^G and origin (the base,
/// C and G), as forward kinematics needs them.
pub fn link_frames(p: &CranePoints, theta: &[f64; 3]) -> [(Matrix3<f64>, Vec3); 3] {
    let rg0 = r0g(theta[0]);
    let rg1 = rg0 * r10(theta[1]);
    let rg2 = rg1 * r21(theta[2]);
    let c = rg0 * p.c;
    let g = c + rg1 * p.g;
    [(rg0, Vec3::zeros()), (rg1, c), (rg2, g)]
}

/// Forward kinematics: the points A–K in {G} for θ = (θ0, θ1, θ2), by the rotations of Eq. (1).
pub fn forward_kinematics(p: &CranePoints, theta: &[f64; 3]) -> GroundPoints {
    let [(rg0, _), (rg1, c), (rg2, g)] = link_frames(p, theta);
    GroundPoints {
        a: rg0 * p.a,
        b: rg0 * p.b,
        c,
        d: c + rg1 * p.d,
        e: c + rg1 * p.e,
        f: c + rg1 * p.f,
        g,
        h: g + rg2 * p.h,
        i: g + rg2 * p.i,
        j: g + rg2 * p.j,
        k: g + rg2 * p.k,
    }
}

/// Angle in [0, 2π) of the in-plane vector (x, y).
fn angle_2pi(y: f64, x: f64) -> f64 {
    let a = y.atan2(x);
    if a < 0.0 {
        a + TAU
    } else {
        a
    }
}

/// Fixed distances d_XY and structural angles θ_Z of Assumption 2 (Eq. 17), derived from [`CranePoints`].
///
/// Angle conventions (so that Eq. 3 holds as printed, with the interior angles α, γ, β decreasing as
/// their joint angle grows):
/// - θ_A, θ_B: angle of ⁰v_CA, ⁰v_CB from e_{0x} toward e_{0z} (in the crane's x–z plane of {0});
/// - θ_D, θ_E, θ_{F1}: angle of ¹v_CD, ¹v_CE, ¹v_CF from e_{1x} toward e_{1y};
/// - θ_{F2}: angle of ¹v_GF from e_{1x} toward −e_{1y};
/// - θ_H, θ_I, θ_J: angle of ²v_GH, ²v_GI, ²v_GJ from e_{2x} toward e_{2y}.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StructuralParams {
    /// d_AC (m).
    pub d_ac: f64,
    /// d_BC (m).
    pub d_bc: f64,
    /// d_CD (m).
    pub d_cd: f64,
    /// d_CE (m).
    pub d_ce: f64,
    /// d_CF (m).
    pub d_cf: f64,
    /// d_FG (m).
    pub d_fg: f64,
    /// d_GH (m).
    pub d_gh: f64,
    /// d_GI (m).
    pub d_gi: f64,
    /// d_GJ (m).
    pub d_gj: f64,
    /// d_DE (m), Table I configuration (b).
    pub d_de: f64,
    /// d_HI (m), Table II configuration (c).
    pub d_hi: f64,
    /// d_IJ (m), Table II configurations (b), (c).
    pub d_ij: f64,
    /// θ_A (rad).
    pub theta_a: f64,
    /// θ_B (rad).
    pub theta_b: f64,
    /// θ_D (rad).
    pub theta_d: f64,
    /// θ_E (rad).
    pub theta_e: f64,
    /// θ_{F1} (rad).
    pub theta_f1: f64,
    /// θ_{F2} (rad).
    pub theta_f2: f64,
    /// θ_H (rad).
    pub theta_h: f64,
    /// θ_I (rad).
    pub theta_i: f64,
    /// θ_J (rad).
    pub theta_j: f64,
}

impl StructuralParams {
    /// Derive d_XY and θ_Z (Assumption 2) from the points.
    pub fn from_points(p: &CranePoints) -> Self {
        let v_ca = p.a - p.c;
        let v_cb = p.b - p.c;
        let v_gf = p.f - p.g;
        StructuralParams {
            d_ac: v_ca.norm(),
            d_bc: v_cb.norm(),
            d_cd: p.d.norm(),
            d_ce: p.e.norm(),
            d_cf: p.f.norm(),
            d_fg: v_gf.norm(),
            d_gh: p.h.norm(),
            d_gi: p.i.norm(),
            d_gj: p.j.norm(),
            d_de: (p.e - p.d).norm(),
            d_hi: (p.i - p.h).norm(),
            d_ij: (p.j - p.i).norm(),
            theta_a: angle_2pi(v_ca.z, v_ca.x),
            theta_b: angle_2pi(v_cb.z, v_cb.x),
            theta_d: angle_2pi(p.d.y, p.d.x),
            theta_e: angle_2pi(p.e.y, p.e.x),
            theta_f1: angle_2pi(p.f.y, p.f.x),
            theta_f2: angle_2pi(-v_gf.y, v_gf.x),
            theta_h: angle_2pi(p.h.y, p.h.x),
            theta_i: angle_2pi(p.i.y, p.i.x),
            theta_j: angle_2pi(p.j.y, p.j.x),
        }
    }
}
