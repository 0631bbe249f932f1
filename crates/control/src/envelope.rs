//! The safe envelope Ω_s of Assumption 1 and the angle bounds of Eq. (29)–(31).

/// Ω_s as a box of joint angles (rad): θ_i ∈ `[theta_min[i], theta_max[i]]`, i = 0, 1, 2 (Assumption 1).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SafeEnvelope {
    /// Lower bounds (rad) of θ0, θ1, θ2.
    pub theta_min: [f64; 3],
    /// Upper bounds (rad) of θ0, θ1, θ2.
    pub theta_max: [f64; 3],
}

impl SafeEnvelope {
    /// Whether θ lies inside Ω_s (bounds included).
    pub fn contains(&self, theta: &[f64; 3]) -> bool {
        (0..3).all(|i| theta[i] >= self.theta_min[i] && theta[i] <= self.theta_max[i])
    }

    /// How far θ lies inside Ω_s (rad): the smallest distance of a joint angle to its bounds,
    /// negative outside.
    pub fn margin(&self, theta: &[f64; 3]) -> f64 {
        (0..3)
            .map(|i| (theta[i] - self.theta_min[i]).min(self.theta_max[i] - theta[i]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The first joint whose angle lies outside Ω_s, if any.
    pub fn violation(&self, theta: &[f64; 3]) -> Option<crate::Joint> {
        crate::Joint::ALL.into_iter().find(|j| {
            let i = j.index();
            !(theta[i] >= self.theta_min[i] && theta[i] <= self.theta_max[i])
        })
    }
}
