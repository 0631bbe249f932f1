//! The built-in LSMS-L35 crane for the tests of `lsms-control`, written out so that these tests need
//! no URDF loader:
//! - points A–K: the table of `lsms-l35-reference.md` (the origins of the fixed joints `fix_A` …
//!   `fix_K` of `assets/lsms.urdf`);
//! - actuation i0, i_A, i_B, r_A, r_B: the `<lsms>` extension of `assets/lsms.urdf` (`<waist
//!   gear_ratio>`, `<cable gear_ratio spool_radius>`);
//! - arm and forearm masses and centres of mass: their `<inertial>` in `assets/lsms.urdf`;
//! - Ω_s: the `<limit lower upper>` of the joints waist, shoulder, elbow in `assets/lsms.urdf`.
//!
//! The URDF stays the one source of truth: the root test `urdf_geometry_equals_the_control_fixture`
//! (tests/analytic.rs) includes this file and checks every number here against the loaded URDF.
#![allow(dead_code)]

use lsms_control::statics::LinkMass;
use lsms_control::{Actuation, AnalyticModel, CranePoints, Geometry, SafeEnvelope, Vec3};
use std::f64::consts::{FRAC_PI_4, PI};

/// Points A–K (m), each in the frame of the link that carries it ({0}, {1}, {2}).
pub fn points() -> CranePoints {
    CranePoints {
        a: Vec3::new(-0.200000, 0.0, -0.200000),
        b: Vec3::new(-0.120000, 0.0, -0.250000),
        c: Vec3::new(0.0, 0.0, -1.200000),
        d: Vec3::new(-0.237086, -0.295802, 0.0),
        e: Vec3::new(-0.450000, 0.000000, 0.0),
        f: Vec3::new(0.050000, 0.300000, 0.0),
        g: Vec3::new(1.600000, 0.000000, 0.0),
        h: Vec3::new(-0.254325, 0.159118, 0.0),
        i: Vec3::new(0.023262, 0.319153, 0.0),
        j: Vec3::new(0.280000, 0.100000, 0.0),
        k: Vec3::new(1.500000, -0.050000, 0.0),
    }
}

/// Gear ratios and spool radii of Eq. (13) and (18).
pub fn actuation() -> Actuation {
    Actuation {
        i0: 0.02,
        i_a: 0.01,
        i_b: 0.01,
        r_a: 0.025,
        r_b: 0.025,
    }
}

/// Points and actuation: the crane as the controller knows it.
pub fn geometry() -> Geometry {
    Geometry {
        points: points(),
        actuation: actuation(),
    }
}

/// The analytic model of Section II of [`geometry`].
pub fn model() -> AnalyticModel {
    AnalyticModel::new(&geometry()).expect("the reference geometry has every transition")
}

/// Ω_s (rad) from the joint limits: waist ±180°, shoulder ±40°, elbow ±45°.
pub fn envelope() -> SafeEnvelope {
    // The URDF's 3.141592653589793 and 0.7853981633974483 are π and π/4 to the last bit.
    SafeEnvelope {
        theta_min: [-PI, -0.6981317007977318, -FRAC_PI_4],
        theta_max: [PI, 0.6981317007977318, FRAC_PI_4],
    }
}

/// The arm's mass (kg) and centre of mass in {1}.
pub fn arm() -> LinkMass {
    LinkMass {
        mass: 6.0,
        com: Vec3::new(0.60, 0.0, 0.0),
    }
}

/// The forearm's mass (kg) and centre of mass in {2}.
pub fn forearm() -> LinkMass {
    LinkMass {
        mass: 4.0,
        com: Vec3::new(0.70, 0.0, 0.0),
    }
}

/// An n × n grid of (θ1, θ2) over Ω_s, bounds included.
pub fn grid(env: &SafeEnvelope, n: usize) -> impl Iterator<Item = (f64, f64)> + '_ {
    let at = move |k: usize, j: usize| {
        env.theta_min[j] + (env.theta_max[j] - env.theta_min[j]) * k as f64 / (n - 1) as f64
    };
    (0..n).flat_map(move |i| (0..n).map(move |k| (at(i, 1), at(k, 2))))
}
