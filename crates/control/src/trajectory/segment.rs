//! The quintic Hermite segments a [`Trajectory`] is made of, the knot states they are built from,
//! and the C2 cubic-spline and finite-difference formulas that give knot rates and accelerations.

use super::poly::{deriv, max_abs};
use super::{Peaks, Trajectory};
use crate::ids::Joint;

/// A quantity of a joint along a segment: angle θ, rate θ̇ or acceleration θ̈.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Quantity {
    /// θ (rad).
    Angle,
    /// θ̇ (rad/s).
    Rate,
    /// θ̈ (rad/s²).
    Accel,
}

impl Quantity {
    /// The three quantities in the order the check reports ties: angle, rate, acceleration.
    pub(super) const ALL: [Quantity; 3] = [Quantity::Angle, Quantity::Rate, Quantity::Accel];

    /// Order of the time derivative of θ: 0, 1 or 2.
    pub(super) const fn order(self) -> usize {
        match self {
            Quantity::Angle => 0,
            Quantity::Rate => 1,
            Quantity::Accel => 2,
        }
    }
}

/// One quintic segment: θ_j(t) = Σ `c[j][i]` τ^i with τ = (t − t0)/h ∈ [0, 1].
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Segment {
    /// Start time (s).
    pub(super) t0: f64,
    /// Duration (s).
    pub(super) h: f64,
    /// Coefficients in τ, per joint.
    pub(super) c: [[f64; 6]; 3],
}

impl Segment {
    /// Quintic Hermite segment matching (p, v, a) at both ends.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn hermite(
        t0: f64,
        h: f64,
        p0: &[f64; 3],
        v0: &[f64; 3],
        a0: &[f64; 3],
        p1: &[f64; 3],
        v1: &[f64; 3],
        a1: &[f64; 3],
    ) -> Self {
        let mut c = [[0.0; 6]; 3];
        for j in 0..3 {
            let d = p1[j] - p0[j];
            let (vv0, vv1) = (v0[j] * h, v1[j] * h);
            let (aa0, aa1) = (a0[j] * h * h, a1[j] * h * h);
            c[j] = [
                p0[j],
                vv0,
                0.5 * aa0,
                10.0 * d - 6.0 * vv0 - 4.0 * vv1 - 0.5 * (3.0 * aa0 - aa1),
                -15.0 * d + 8.0 * vv0 + 7.0 * vv1 + 0.5 * (3.0 * aa0 - 2.0 * aa1),
                6.0 * d - 3.0 * vv0 - 3.0 * vv1 - 0.5 * (aa0 - aa1),
            ];
        }
        Segment { t0, h, c }
    }

    /// Polynomial in τ of `quantity` of `joint`.
    pub(super) fn quantity(&self, quantity: Quantity, joint: Joint) -> Vec<f64> {
        let mut q = self.c[joint.index()].to_vec();
        for _ in 0..quantity.order() {
            q = deriv(&q).into_iter().map(|x| x / self.h).collect();
        }
        q
    }

    /// Exact peak |θ̇| and |θ̈| of each joint over the segment.
    pub(super) fn peaks(&self) -> Peaks {
        let mut out = Peaks {
            rate: [0.0; 3],
            accel: [0.0; 3],
        };
        for joint in Joint::ALL {
            let j = joint.index();
            out.rate[j] = max_abs(&self.quantity(Quantity::Rate, joint));
            out.accel[j] = max_abs(&self.quantity(Quantity::Accel, joint));
        }
        out
    }
}

/// Knot states used to build a trajectory (times strictly increasing, all finite).
pub(super) struct Knots {
    /// Knot times (s).
    pub(super) t: Vec<f64>,
    /// Angles θ (rad) at the knots.
    pub(super) p: Vec<[f64; 3]>,
    /// Rates θ̇ (rad/s) at the knots.
    pub(super) v: Vec<[f64; 3]>,
    /// Accelerations θ̈ (rad/s²) at the knots.
    pub(super) a: Vec<[f64; 3]>,
}

impl Trajectory {
    /// The chain of quintic Hermite segments through the knot states.
    pub(super) fn from_knots(k: &Knots) -> Self {
        let n = k.t.len();
        let segs = (0..n.saturating_sub(1))
            .map(|i| {
                Segment::hermite(
                    k.t[i],
                    k.t[i + 1] - k.t[i],
                    &k.p[i],
                    &k.v[i],
                    &k.a[i],
                    &k.p[i + 1],
                    &k.v[i + 1],
                    &k.a[i + 1],
                )
            })
            .collect();
        Trajectory {
            times: k.t.clone(),
            segs,
            first: k.p[0],
            last: k.p[n - 1],
        }
    }
}

/// Knot slopes of the C2 cubic spline through (t, y) with end slopes m0 and mn (Thomas algorithm).
pub(super) fn spline_slopes(t: &[f64], y: &[f64], m0: f64, mn: f64) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    m[0] = m0;
    m[n - 1] = mn;
    if n <= 2 {
        return m;
    }
    let h: Vec<f64> = (0..n - 1).map(|k| t[k + 1] - t[k]).collect();
    let d: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    let nu = n - 2;
    let mut sub = vec![0.0; nu];
    let mut diag = vec![0.0; nu];
    let mut sup = vec![0.0; nu];
    let mut rhs = vec![0.0; nu];
    for r in 0..nu {
        let i = r + 1;
        sub[r] = h[i];
        diag[r] = 2.0 * (h[i - 1] + h[i]);
        sup[r] = h[i - 1];
        rhs[r] = 3.0 * (h[i] * d[i - 1] + h[i - 1] * d[i]);
    }
    rhs[0] -= sub[0] * m0;
    rhs[nu - 1] -= sup[nu - 1] * mn;
    for r in 1..nu {
        let w = sub[r] / diag[r - 1];
        diag[r] -= w * sup[r - 1];
        rhs[r] -= w * rhs[r - 1];
    }
    m[nu] = rhs[nu - 1] / diag[nu - 1];
    for r in (0..nu - 1).rev() {
        m[r + 1] = (rhs[r] - sup[r] * m[r + 2]) / diag[r];
    }
    m
}

/// Knot second derivatives of the cubic Hermite interpolant with slopes m (C2 if m is a spline).
pub(super) fn spline_accels(t: &[f64], y: &[f64], m: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut a = vec![0.0; n];
    if n < 2 {
        return a;
    }
    for k in 0..n - 1 {
        let h = t[k + 1] - t[k];
        let d = (y[k + 1] - y[k]) / h;
        a[k] = (6.0 * d - 4.0 * m[k] - 2.0 * m[k + 1]) / h;
    }
    let k = n - 2;
    let h = t[k + 1] - t[k];
    let d = (y[k + 1] - y[k]) / h;
    a[n - 1] = (-6.0 * d + 2.0 * m[k] + 4.0 * m[k + 1]) / h;
    a
}

/// Derivative at `x[0]` of the polynomial interpolating (x, y) (Lagrange form, any node order).
pub(super) fn end_slope(x: &[f64], y: &[f64]) -> f64 {
    let m = x.len();
    let mut s = y[0] * (1..m).map(|j| 1.0 / (x[0] - x[j])).sum::<f64>();
    for i in 1..m {
        let (mut num, mut den) = (1.0, 1.0);
        for j in 0..m {
            if j != i {
                den *= x[i] - x[j];
                if j != 0 {
                    num *= x[0] - x[j];
                }
            }
        }
        s += y[i] * num / den;
    }
    s
}

/// Derivative of v(t) at every knot from the quadratic through three neighbouring knots
/// (one-sided at the ends; the secant if there are only two knots).
pub(super) fn diff3(t: &[f64], v: &[f64]) -> Vec<f64> {
    let n = t.len();
    if n == 2 {
        let s = (v[1] - v[0]) / (t[1] - t[0]);
        return vec![s, s];
    }
    let mut a = vec![0.0; n];
    for (k, ak) in a.iter_mut().enumerate() {
        let c = k.clamp(1, n - 2);
        let (x0, x1, x2) = (t[c - 1], t[c], t[c + 1]);
        let x = t[k];
        // derivative of the Lagrange quadratic through (x0,v0),(x1,v1),(x2,v2) at x
        let l0 = (2.0 * x - x1 - x2) / ((x0 - x1) * (x0 - x2));
        let l1 = (2.0 * x - x0 - x2) / ((x1 - x0) * (x1 - x2));
        let l2 = (2.0 * x - x0 - x1) / ((x2 - x0) * (x2 - x1));
        *ak = v[c - 1] * l0 + v[c] * l1 + v[c + 1] * l2;
    }
    a
}
