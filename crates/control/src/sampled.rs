//! The laws as the stability analysis sees them: linearized at rest on a constant reference
//! (θ_d = θ*, θ̇_d = 0) and sampled at the control period Ts.
//!
//! The paper's law (Eq. 23, 24, 27) is static there: ω_c = M(θ*) u with u = −K e, M the motor map
//! ([`Controller::motor_jacobian`]) and K = diag κ. An augmentation adds its own states z to the
//! joint-rate channel, before the same map:
//!
//! ```text
//! z[k+1] = F z[k] + G e[k],   u[k] = −K e[k] + H z[k] + D e[k],   e = θ − θ*,
//! ```
//!
//! ([`SampledAugmentation`]), the law reading e_k and commanding u_k at the same tick, as the
//! runner does. Near e = 0 every clip, freeze and saturation of the augmented laws is inactive, so
//! the linear model is theirs exactly to first order (`tests/sampled.rs` drives the laws and the
//! model side by side).

use crate::integral::IntegralAugmented;
use crate::l1::L1Augmented;
use crate::law::Controller;
use nalgebra::{DMatrix, Matrix3};

/// An augmentation of the paper's law, linearized at rest and sampled at Ts, in the joint-rate
/// channel (module docs): `z[k+1] = F z[k] + G e[k]`, `u_aug[k] = H z[k] + D e[k]`.
#[derive(Clone, Debug, PartialEq)]
pub struct SampledAugmentation {
    /// F (n × n).
    pub f: DMatrix<f64>,
    /// G (n × 3), from the joint errors e (rad).
    pub g: DMatrix<f64>,
    /// H (3 × n), to the joint-rate commands u (rad/s).
    pub h: DMatrix<f64>,
    /// D (3 × 3): the augmentation's direct share of u from e.
    pub d: Matrix3<f64>,
}

impl SampledAugmentation {
    /// Its number of states n.
    pub fn states(&self) -> usize {
        self.f.nrows()
    }

    /// Per-joint blocks assembled block-diagonally: joint i's `n`-state block (F_i, G_i, H_i, D_i)
    /// from `block(i)`, the joints independent (each augmentation acts joint by joint).
    fn per_joint<const N: usize>(block: impl Fn(usize) -> JointBlock<N>) -> Self {
        let n = 3 * N;
        let mut out = SampledAugmentation {
            f: DMatrix::zeros(n, n),
            g: DMatrix::zeros(n, 3),
            h: DMatrix::zeros(3, n),
            d: Matrix3::zeros(),
        };
        for i in 0..3 {
            let b = block(i);
            for r in 0..N {
                for c in 0..N {
                    out.f[(N * i + r, N * i + c)] = b.f[r][c];
                }
                out.g[(N * i + r, i)] = b.g[r];
                out.h[(i, N * i + r)] = b.h[r];
            }
            out.d[(i, i)] = b.d;
        }
        out
    }
}

/// One joint's share of a [`SampledAugmentation`].
struct JointBlock<const N: usize> {
    f: [[f64; N]; N],
    g: [f64; N],
    h: [f64; N],
    d: f64,
}

/// A law the stability analysis can linearize: the paper's law it is built on, and the
/// augmentation it adds (none for the paper's law itself).
pub trait Linearizable {
    /// The paper's law (Eq. 23, 24, 27) underneath, on the law's belief.
    fn paper_law(&self) -> &Controller;
    /// Its augmentation linearized at rest and sampled at `ts` (s); `None` when the law is the
    /// paper's.
    fn sampled_augmentation(&self, ts: f64) -> Option<SampledAugmentation>;
}

impl Linearizable for Controller {
    fn paper_law(&self) -> &Controller {
        self
    }
    fn sampled_augmentation(&self, _ts: f64) -> Option<SampledAugmentation> {
        None
    }
}

impl Linearizable for L1Augmented {
    fn paper_law(&self) -> &Controller {
        self.controller()
    }

    /// Per joint, the states (θ̂ − θ*, θ_prev − θ*, u_prev, σ̂, x_f) of the predictor, the
    /// adaptation and the filter (`crate::l1`'s module docs, in the order `adapt` evaluates them):
    ///
    /// ```text
    /// θ̂'  = e^{−a_s Ts} θ̂ + (1 − e^{−a_s Ts}) θ_prev + Ts u_prev + Φ σ̂
    /// σ̂'  = −Φ⁻¹e^{−a_s Ts} (θ̂' − e)
    /// x_f' = (1 − w) x_f + w σ̂,   w = 1 − e^{−ω_f Ts}
    /// u    = −κ e − x_f',   u_prev' = u,   θ_prev' = e
    /// ```
    fn sampled_augmentation(&self, ts: f64) -> Option<SampledAugmentation> {
        let p = self.params();
        let eas = (-p.a_s * ts).exp();
        let phi = -(-p.a_s * ts).exp_m1() / p.a_s;
        let gain = eas / phi;
        let w = -(-p.omega_f() * ts).exp_m1();
        let kappa = self.controller().gains.as_array();
        // θ̂' as a row over (θ̂, θ_prev, u_prev, σ̂, x_f).
        let hat = [eas, 1.0 - eas, ts, phi, 0.0];
        let filt = [0.0, 0.0, 0.0, w, 1.0 - w];
        Some(SampledAugmentation::per_joint::<5>(|i| JointBlock {
            f: [
                hat,
                [0.0; 5],
                filt.map(|x| -x),
                hat.map(|x| -gain * x),
                filt,
            ],
            g: [0.0, 1.0, -kappa[i], gain, 0.0],
            h: filt.map(|x| -x),
            d: 0.0,
        }))
    }
}

impl Linearizable for IntegralAugmented {
    fn paper_law(&self) -> &Controller {
        self.controller()
    }

    /// Per joint, the integral state z (`crate::integral`'s module docs): near the origin
    /// φ(e) ≈ e and v(z) ≈ κ_I z, and the law integrates before it commands, so
    /// z' = z + Ts e and u = −κ e − κ_I z' = −κ e − κ_I z − κ_I Ts e.
    fn sampled_augmentation(&self, ts: f64) -> Option<SampledAugmentation> {
        let ki = self.kappa_i();
        Some(SampledAugmentation::per_joint::<1>(|i| JointBlock {
            f: [[1.0]],
            g: [ts],
            h: [-ki[i]],
            d: -ki[i] * ts,
        }))
    }
}
