//! The trajectory-tracking control law of Eq. (23), (24) and (27).

use crate::cables::{CableAConfig, CableBConfig};
use crate::model::{AnalyticModel, CableState};
use crate::readings::Readings;
use crate::sampled::SampledAugmentation;
use crate::sheave::SheaveModel;

/// Control gains κ0, κ1, κ2 of Eq. (23)–(27) (1/s).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Gains {
    /// κ0 (waist).
    pub kappa0: f64,
    /// κ1 (shoulder).
    pub kappa1: f64,
    /// κ2 (elbow).
    pub kappa2: f64,
}

impl Gains {
    /// The gains of the paper's tests, Eq. (53): κ0 = 1.25, κ1 = 3.50, κ2 = 3.50.
    pub const PAPER: Gains = Gains {
        kappa0: 1.25,
        kappa1: 3.50,
        kappa2: 3.50,
    };
    /// The gains as an array indexed by joint.
    pub fn as_array(&self) -> [f64; 3] {
        [self.kappa0, self.kappa1, self.kappa2]
    }
}

/// Output of one evaluation of the control law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// Motor speed commands ω_c = (ω_0c, ω_Ac, ω_Bc) (rad/s), Eq. (23), (24), (27).
    pub omega_c: [f64; 3],
    /// Joint errors e_θ = θ − θ_d (rad), Eq. (15).
    pub e: [f64; 3],
    /// Cable A configuration the controller believes (Eq. 24's switch).
    pub config_a: CableAConfig,
    /// Cable B configuration the controller believes (Eq. 27's switch).
    pub config_b: CableBConfig,
}

/// The cable geometry the controller believes in: the paper's point pulleys, or sheaves of finite
/// radius ([`crate::sheave`]).
#[derive(Clone, Copy, Debug, PartialEq)]
#[allow(
    clippy::large_enum_variant,
    reason = "the law is Copy and evaluated in place every tick; boxing the sheave model would add an indirection"
)]
pub enum Cables {
    /// Point pulleys (Section II, Tables I–II): the paper's model.
    Point,
    /// Sheaves of finite radius: tangent spans and arcs.
    Sheave(SheaveModel),
}

/// The controller: a nominal model (Assumption 4: the controller's belief), the cable geometry it
/// evaluates (point pulleys unless set) and the gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controller {
    /// The nominal analytic model the control law uses (structure, actuation, point transitions).
    pub model: AnalyticModel,
    /// The gains.
    pub gains: Gains,
    /// Which cable geometry gives ℓ, ∂ℓ/∂θ (the sin ν of Eq. 36) and the configurations.
    pub cables: Cables,
}

impl Controller {
    /// The paper's controller (point pulleys) for a nominal model and gains.
    pub fn new(model: AnalyticModel, gains: Gains) -> Self {
        Controller {
            model,
            gains,
            cables: Cables::Point,
        }
    }

    /// The same law evaluated with the sheave model `sheave` (its structure and actuation are the
    /// nominal model's; its radii are the belief's).
    pub fn with_sheaves(model: AnalyticModel, sheave: SheaveModel, gains: Gains) -> Self {
        Controller {
            model,
            gains,
            cables: Cables::Sheave(sheave),
        }
    }

    /// Both cables at (θ1, θ2) in the geometry the controller believes (Tables I–II, Eq. 2, 36).
    #[inline]
    pub fn believed_cables(&self, theta1: f64, theta2: f64) -> CableState {
        match &self.cables {
            Cables::Point => self.model.cables(theta1, theta2),
            Cables::Sheave(m) => m.cables(theta1, theta2),
        }
    }

    /// The errors e_θ = θ − θ_d (Eq. 15) and the joint-rate commands u_i = θ̇_di − κ_i e_θi of
    /// Eq. (23)–(27), before the motor map: the part the augmented laws add to.
    #[inline]
    pub fn tracking(
        &self,
        theta: &[f64; 3],
        theta_d: &[f64; 3],
        theta_d_dot: &[f64; 3],
    ) -> ([f64; 3], [f64; 3]) {
        let k = self.gains.as_array();
        let e = [
            theta[0] - theta_d[0],
            theta[1] - theta_d[1],
            theta[2] - theta_d[2],
        ];
        let u = [
            theta_d_dot[0] - k[0] * e[0],
            theta_d_dot[1] - k[1] * e[1],
            theta_d_dot[2] - k[2] * e[2],
        ];
        (e, u)
    }

    /// The motor map of Eq. (23), (24), (27) at θ: ∂ω_c/∂u, row j the motor (ω0, ω_A, ω_B), column
    /// i the joint (lower triangular), in the geometry the controller believes.
    pub fn motor_jacobian(&self, theta: &[f64; 3]) -> [[f64; 3]; 3] {
        MotorMap::at(self, theta).jacobian()
    }

    /// Eq. (23), (24), (27): motor speed commands for sensed θ, desired θ_d and θ̇_d (rad, rad/s).
    ///
    /// With u_i := θ̇_di − κ_i e_θi ([`Controller::tracking`]), Eq. (24) is
    /// ω_Ac = d_AC sin ν_A u_1 / (i_A r_A) and Eq. (27) is ω_Bc = m u_1 + d_FG sin ν_F u_2 / (i_B r_B)
    /// with m = d_BC sin ν_B / (i_B r_B), where sin ν of Eq. (36) carries the d_CX sin α / ℓ factors
    /// of each configuration (for sheaves, d sin ν = −∂ℓ/∂θ, the moment arm of the tangent span).
    /// The motor map is the one the augmented laws share (`MotorMap`). No allocation.
    #[inline]
    pub fn command(
        &self,
        theta: &[f64; 3],
        theta_d: &[f64; 3],
        theta_d_dot: &[f64; 3],
    ) -> ControlOutput {
        let (e, u) = self.tracking(theta, theta_d, theta_d_dot);
        let map = MotorMap::at(self, theta);
        ControlOutput {
            omega_c: map.omega(&u),
            e,
            config_a: map.config_a,
            config_b: map.config_b,
        }
    }
}

/// A trajectory-tracking control law: the crane's [`Readings`] and the desired θ_d, θ̇_d in, motor speed commands
/// ω_c out, with the analytic model it believes in. The paper's law (Eq. 23, 24, 27) is
/// [`Controller`]; any user-written law flies the same plants through the same runner.
pub trait ControlLaw {
    /// The analytic model of the crane the law believes in (Assumption 4's nominal geometry).
    fn model(&self) -> &AnalyticModel;
    /// The paper's gains κ, when the law is the paper's (they enter the bounds of Theorems 1–2).
    fn gains(&self) -> Option<Gains> {
        None
    }
    /// The cable geometry the law evaluates (for the bounds of Theorem 2); point pulleys unless the
    /// law says otherwise.
    fn cables(&self) -> Cables {
        Cables::Point
    }
    /// Forget any internal state (integrators, adaptive estimates, their clocks) before a run
    /// starts; the runner calls it once per run. The paper's law has none.
    fn reset(&mut self) {}
    /// The law's name and parameters, for reports: `paper` for Eq. (23)–(27), `custom` unless the
    /// law says otherwise.
    fn describe(&self) -> String {
        "custom".into()
    }
    /// The law as the stability analysis linearizes it ([`crate::sampled`]), when it can: the
    /// paper's law and its augmentations; `None` for a law the analysis does not know.
    fn linearizable(&self) -> Option<&dyn Linearizable> {
        None
    }
    /// Motor speed commands for the crane's `readings` (only what it senses), desired θ_d and θ̇_d
    /// (rad, rad/s); the configurations in the output are the ones the law believes (for the switch
    /// log).
    fn command(
        &mut self,
        readings: &Readings,
        theta_d: &[f64; 3],
        theta_d_dot: &[f64; 3],
    ) -> ControlOutput;
}

impl ControlLaw for Controller {
    fn model(&self) -> &AnalyticModel {
        &self.model
    }
    fn linearizable(&self) -> Option<&dyn Linearizable> {
        Some(self)
    }
    fn describe(&self) -> String {
        "paper".into()
    }
    fn gains(&self) -> Option<Gains> {
        Some(self.gains)
    }
    fn cables(&self) -> Cables {
        self.cables
    }
    #[inline]
    fn command(
        &mut self,
        readings: &Readings,
        theta_d: &[f64; 3],
        theta_d_dot: &[f64; 3],
    ) -> ControlOutput {
        Controller::command(self, &readings.theta, theta_d, theta_d_dot)
    }
}

/// The linear map u ↦ ω_c of Eq. (23), (24), (27) at one pose: ω_0c = u0 / i0,
/// ω_Ac = d_AC sin ν_A u1 / (i_A r_A), ω_Bc = (d_BC sin ν_B u1 + d_FG sin ν_F u2) / (i_B r_B).
///
/// [`Controller::command`] evaluates its commands through it, and the augmented laws add to u
/// before the same map.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MotorMap {
    i0: f64,
    /// d_AC sin ν_A (m), Eq. (24)/(36).
    da: f64,
    /// d_BC sin ν_B (m), Eq. (27)/(36).
    db: f64,
    /// d_FG sin ν_F (m), Eq. (27)/(36).
    df: f64,
    ir_a: f64,
    ir_b: f64,
    /// Cable A configuration at the pose (Eq. 24's switch).
    pub config_a: CableAConfig,
    /// Cable B configuration at the pose (Eq. 27's switch).
    pub config_b: CableBConfig,
}

impl MotorMap {
    /// The map at θ in the geometry the controller believes (its cables: point or sheave).
    #[inline]
    pub fn at(ctl: &Controller, theta: &[f64; 3]) -> Self {
        let m = &ctl.model;
        let c = ctl.believed_cables(theta[1], theta[2]);
        MotorMap {
            i0: m.act.i0,
            da: m.s.d_ac * c.a.sin_nu_a,
            db: m.s.d_bc * c.b.sin_nu_b,
            df: m.s.d_fg * c.b.sin_nu_f,
            ir_a: m.act.i_a * m.act.r_a,
            ir_b: m.act.i_b * m.act.r_b,
            config_a: c.a.config,
            config_b: c.b.config,
        }
    }

    /// ω_c for the joint-rate command u (rad/s), the expressions of [`Controller::command`].
    #[inline]
    pub fn omega(&self, u: &[f64; 3]) -> [f64; 3] {
        [
            u[0] / self.i0,
            self.da * u[1] / self.ir_a,
            (self.db * u[1] + self.df * u[2]) / self.ir_b,
        ]
    }

    /// ∂ω_j/∂u_i as a matrix (row j = motor, column i = joint): lower triangular.
    #[inline]
    pub fn jacobian(&self) -> [[f64; 3]; 3] {
        [
            [1.0 / self.i0, 0.0, 0.0],
            [0.0, self.da / self.ir_a, 0.0],
            [0.0, self.db / self.ir_b, self.df / self.ir_b],
        ]
    }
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
