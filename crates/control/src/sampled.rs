//! The laws as the stability analysis sees them: linearized at rest on a constant reference
//! (θ_d = θ*, θ̇_d = 0) and sampled at the control period Ts.
//!
//! The paper's law (Eq. 23, 24, 27) is static there: ω_c = M(θ*) u with u = −K e, M the motor map
//! ([`crate::Controller::motor_jacobian`]) and K = diag κ. An augmentation adds its own states z to the
//! joint-rate channel, before the same map:
//!
//! ```text
//! z[k+1] = F z[k] + G e[k],   u[k] = −K e[k] + H z[k] + D e[k],   e = θ − θ*,
//! ```
//!
//! ([`SampledAugmentation`]), the law reading e_k and commanding u_k at the same tick, as the
//! runner does. A law says so through [`crate::law::Linearizable`] (implemented by the paper's
//! law, [`crate::L1Augmented`] and [`crate::IntegralAugmented`]). Near e = 0 every clip, freeze and saturation of the augmented laws is inactive, so
//! the linear model is theirs exactly to first order (`tests/sampled.rs` drives the laws and the
//! model side by side).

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
    pub(crate) fn per_joint<const N: usize>(block: impl Fn(usize) -> JointBlock<N>) -> Self {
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
pub(crate) struct JointBlock<const N: usize> {
    pub f: [[f64; N]; N],
    pub g: [f64; N],
    pub h: [f64; N],
    pub d: f64,
}
