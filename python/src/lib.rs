//! The LSMS twin from Python (`lsms._lsms`, wrapped by the `lsms` package in `python/lsms`).
//!
//! The model/data split of the twin is kept as it is in Rust: a [`PyCrane`] (a checked URDF), a
//! [`PyTwinModel`] built once from it, [`PyTwinData`] that [`step`] and [`step_n`] advance and that
//! `copy()` branches. The paper's law (Eq. 23, 24, 27) is [`PyController`]; any Python callable flies
//! as a law through [`fly`] and [`suite_json`], which assemble their runs through `lsms_sim`'s `RunSpec`
//! and `run_suite`, as the CLI does. Every argument is checked where it enters: a bad one raises
//! `ValueError` with the Rust message; a run the twin stops raises `RuntimeError`.

use lsms_control::{AnalyticModel, ControlLaw, ControlOutput, Gains, Readings};
use lsms_model::belief::{nominal_model, CableGeometry};
use lsms_model::CraneModel;
use lsms_record::{RecordOptions, Recorder, Session};
use lsms_sim::estimation::{EstimationSpec, EstimatorKind};
use lsms_sim::profile::ProfileKind;
use lsms_sim::reference::{Reference, SuiteTest};
use lsms_sim::report::{RunSummary, SuiteSummary, ValidateSummary};
use lsms_sim::runner::{end_effector_error, error_stats, Observer, Run, Tick};
use lsms_sim::spec::{Belief, CableKind, LawSpec, PlantKind, ReferenceSpec, RunSpec, Scenario};
use lsms_sim::suite::{run_suite, SuiteError, SuiteHooks, SuiteOptions};
use lsms_sim::validate::{run_validation, ValidateOptions};
use lsms_twin::{TwinData, TwinModel};
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// Most physics steps one `step_n` call takes: work of bounded size (about 14 simulated hours at
/// 2 kHz).
pub const MAX_STEPS_PER_CALL: u64 = 100_000_000;

fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn runtime_error(e: impl std::fmt::Display) -> PyErr {
    PyRuntimeError::new_err(e.to_string())
}

/// `ideal` or `hardware` (the CLI's `--profile`).
fn profile_of(s: &str) -> PyResult<ProfileKind> {
    match s {
        "ideal" => Ok(ProfileKind::Ideal),
        "hardware" => Ok(ProfileKind::Hardware),
        _ => Err(value_error(format!(
            "profile {:?}: expected \"ideal\" or \"hardware\"",
            lsms_control::quote_input(s)
        ))),
    }
}

/// `analytic`, or `twin` with `wrap` or `beads` cables (the CLI's `--plant`, `--cable`).
fn plant_of(plant: &str, cable: &str) -> PyResult<PlantKind> {
    match (plant, cable) {
        ("analytic", _) => Ok(PlantKind::Analytic),
        ("twin", "wrap") => Ok(PlantKind::Twin(CableKind::Wrap)),
        ("twin", "beads") => Ok(PlantKind::Twin(CableKind::Beads)),
        ("twin", c) => Err(value_error(format!(
            "cable {:?}: expected \"wrap\" or \"beads\"",
            lsms_control::quote_input(c)
        ))),
        (p, _) => Err(value_error(format!(
            "plant {:?}: expected \"twin\" or \"analytic\"",
            lsms_control::quote_input(p)
        ))),
    }
}

/// One of the paper's tests by its key (`waist`, `shoulder`, `elbow`, `all`).
fn test_of(s: &str) -> PyResult<SuiteTest> {
    SuiteTest::from_key(s).ok_or_else(|| {
        value_error(format!(
            "test {:?}: expected \"waist\", \"shoulder\", \"elbow\" or \"all\"",
            lsms_control::quote_input(s)
        ))
    })
}

/// The cable geometry a law believes in: `point` (the paper's) or `sheave` (the CLI's `--model`).
fn cables_of(model: &str) -> PyResult<CableGeometry> {
    match model {
        "point" => Ok(CableGeometry::Point),
        "sheave" => Ok(CableGeometry::Sheave),
        m => Err(value_error(format!(
            "model {:?}: expected \"point\" or \"sheave\"",
            lsms_control::quote_input(m)
        ))),
    }
}

/// The crane of a `crane` argument: the built-in LSMS-L35 when None.
fn crane_or_builtin(crane: Option<&PyCrane>) -> Arc<CraneModel> {
    crane.map_or_else(|| Arc::new(CraneModel::builtin()), |c| Arc::clone(&c.inner))
}

/// A finite 3-vector from Python, named in the error.
fn finite3(name: &str, v: [f64; 3]) -> PyResult<[f64; 3]> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(v),
        Some(i) => Err(value_error(format!("{name}[{i}] = {} is not finite", v[i]))),
    }
}

/// A crane loaded from URDF and checked: the built-in LSMS-L35 unless a path is given.
#[pyclass(frozen, name = "Crane", module = "lsms._lsms")]
pub struct PyCrane {
    inner: Arc<CraneModel>,
    /// The URDF text it was read from (its identity in a study's metadata).
    urdf: Arc<str>,
}

#[pymethods]
impl PyCrane {
    /// Load the crane of the URDF at `path`, or the built-in LSMS-L35 (carried in the package).
    #[staticmethod]
    #[pyo3(signature = (path = None))]
    fn load(path: Option<PathBuf>) -> PyResult<Self> {
        let (crane, urdf) = match path {
            None => (
                CraneModel::builtin(),
                lsms_model::urdf::BUILTIN_URDF.to_string(),
            ),
            Some(p) => {
                let at = |e: &dyn std::fmt::Display| value_error(format!("{}: {e}", p.display()));
                let text = lsms_model::files::read_input(&p).map_err(|e| at(&e))?;
                let mut crane = CraneModel::from_urdf_str(&text).map_err(|e| at(&e))?;
                crane.source = Some(p.clone());
                (crane, text)
            }
        };
        Ok(PyCrane {
            inner: Arc::new(crane),
            urdf: urdf.into(),
        })
    }

    /// The robot's name in its URDF.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The analytic model (Tables I–II, Eq. 2–21) the law believes on `profile`: the URDF's
    /// geometry, perturbed by the tolerance ε of Assumption 4 on the hardware profile.
    #[pyo3(signature = (profile = "hardware"))]
    fn analytic(&self, profile: &str) -> PyResult<PyAnalyticModel> {
        let kind = profile_of(profile)?;
        let inner = nominal_model(&self.inner, kind.epsilon()).map_err(value_error)?;
        Ok(PyAnalyticModel { inner })
    }

    /// The motors' top speeds (rad/s; waist, A, B), from the URDF's joint velocity limits.
    #[getter]
    fn motor_max_speeds(&self) -> [f64; 3] {
        self.inner.motor_max_speeds()
    }

    fn __repr__(&self) -> String {
        format!("Crane({:?})", self.inner.name)
    }
}

/// The analytic model of a crane: cable lengths and configurations (Tables I–II), actuation
/// (Eq. 13, 18).
#[pyclass(frozen, name = "AnalyticModel", module = "lsms._lsms")]
pub struct PyAnalyticModel {
    inner: AnalyticModel,
}

#[pymethods]
impl PyAnalyticModel {
    /// Cable lengths (ℓ_A, ℓ_B) in metres at (θ1, θ2) in radians, each in the configuration Tables
    /// I–II assign it (Eq. 2).
    fn cables(&self, theta1: f64, theta2: f64) -> (f64, f64) {
        let c = self.inner.cables(theta1, theta2);
        (c.a.length, c.b.length)
    }

    /// The configurations of cables A and B at (θ1, θ2), as the paper names them (`a`, `b`; `a`..`d`).
    fn configs(&self, theta1: f64, theta2: f64) -> (String, String) {
        let (a, b) = self.inner.configs(theta1, theta2);
        (a.to_string(), b.to_string())
    }

    /// Waist gear ratio i0 (Eq. 18).
    #[getter]
    fn i0(&self) -> f64 {
        self.inner.act.i0
    }
    /// Cable A's spool gear ratio i_A (Eq. 13).
    #[getter]
    fn i_a(&self) -> f64 {
        self.inner.act.i_a
    }
    /// Cable A's spool radius r_A (m, Eq. 13).
    #[getter]
    fn r_a(&self) -> f64 {
        self.inner.act.r_a
    }
    /// Cable B's spool gear ratio i_B (Eq. 13).
    #[getter]
    fn i_b(&self) -> f64 {
        self.inner.act.i_b
    }
    /// Cable B's spool radius r_B (m, Eq. 13).
    #[getter]
    fn r_b(&self) -> f64 {
        self.inner.act.r_b
    }
}

/// The twin's model: what is fixed for a crane and its options, built once (Rapier bodies and joints
/// from the URDF, the cable routes over the pulley colliders).
#[pyclass(frozen, name = "TwinModel", module = "lsms._lsms")]
pub struct PyTwinModel {
    inner: Arc<TwinModel>,
}

#[pymethods]
impl PyTwinModel {
    /// The twin of `crane` on `profile` (`ideal` or `hardware`, as the CLI's), with payload (kg) at
    /// K, gravity (m/s²), physics rate (Hz; the profile's when None), a start at rest at
    /// `initial_theta` (rad; 0 when None), and the seed of the sensor noise and speed errors.
    #[new]
    #[pyo3(signature = (crane, *, physics_hz = None, payload_kg = 35.0, gravity = 1.62, profile = "ideal", initial_theta = None, seed = 0))]
    fn new(
        crane: &PyCrane,
        physics_hz: Option<f64>,
        payload_kg: f64,
        gravity: f64,
        profile: &str,
        initial_theta: Option<[f64; 3]>,
        seed: u64,
    ) -> PyResult<Self> {
        let kind = profile_of(profile)?;
        let scenario = Scenario::new(payload_kg, gravity, physics_hz).map_err(value_error)?;
        let theta0 = finite3("initial_theta", initial_theta.unwrap_or([0.0; 3]))?;
        // The options a run of this profile and scenario flies (the crane's declared encoders on the
        // hardware profile), started at `theta0`.
        let spec = RunSpec::builder(
            Arc::clone(&crane.inner),
            ReferenceSpec::Test {
                test: SuiteTest::Waist,
                time_scale: 1.0,
            },
        )
        .profile(kind)
        .scenario(scenario)
        .seed(seed)
        .force(true)
        .build()
        .map_err(value_error)?;
        let mut opts = spec.twin_options();
        opts.initial_theta = theta0;
        let inner = TwinModel::new(&crane.inner, opts).map_err(value_error)?;
        Ok(PyTwinModel {
            inner: Arc::new(inner),
        })
    }

    /// The data at the model's start: at rest at its initial pose, the cables at static tension.
    fn make_data(&self) -> PyTwinData {
        PyTwinData {
            inner: self.inner.make_data(),
            model: Arc::as_ptr(&self.inner) as usize,
        }
    }

    /// The physics step (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt()
    }
}

/// What a twin step changes: time, joint state, motors, cables and contacts; cheap to copy.
#[pyclass(name = "TwinData", module = "lsms._lsms")]
pub struct PyTwinData {
    inner: TwinData,
    /// The model that made it (its address), checked by every step.
    model: usize,
}

impl PyTwinData {
    fn check_model(&self, m: &PyTwinModel) -> PyResult<()> {
        if self.model == Arc::as_ptr(&m.inner) as usize {
            Ok(())
        } else {
            Err(value_error(
                "this TwinData was made by another TwinModel (use model.make_data())",
            ))
        }
    }
}

#[pymethods]
impl PyTwinData {
    /// An independent copy: a branch of the run.
    fn copy(&self) -> PyTwinData {
        PyTwinData {
            inner: self.inner.clone(),
            model: self.model,
        }
    }
    fn __copy__(&self) -> PyTwinData {
        self.copy()
    }
    /// Simulated time (s).
    #[getter]
    fn t(&self) -> f64 {
        self.inner.state().t
    }
    /// Joint angles θ (rad).
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state().theta)
    }
    /// Joint rates θ̇ (rad/s).
    #[getter]
    fn theta_dot<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state().theta_dot)
    }
    /// Sensed joint angles (the encoders' noise and quantum) (rad).
    #[getter]
    fn theta_sensed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state().theta_sensed)
    }
    /// Motor speeds ω = (ω0, ω_A, ω_B) (rad/s).
    #[getter]
    fn omega<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state().omega)
    }
    /// Tensions of cables A and B (N).
    #[getter]
    fn tension<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state().tension)
    }
    /// Path lengths ℓ of cables A and B over the pulleys (m).
    #[getter]
    fn path_length<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state().path_length)
    }
    /// Paid-out rest lengths ℓ0 of cables A and B (m, Eq. 13).
    #[getter]
    fn rest_length<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state().rest_length)
    }
    /// Whether pulleys D, F, H, I carry their cable (emerged from the contact geometry).
    #[getter]
    fn contact(&self) -> [bool; 4] {
        self.inner.state().pulleys.map(|p| p.in_contact)
    }
    /// Wrap angles on pulleys D, F, H, I (rad).
    #[getter]
    fn wrap_angle<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.state().pulleys.map(|p| p.wrap_angle))
    }
    /// Payload mass at K (kg).
    #[getter]
    fn payload_kg(&self) -> f64 {
        self.inner.payload_kg()
    }
    fn __repr__(&self) -> String {
        let s = self.inner.state();
        format!("TwinData(t={}, theta={:?})", s.t, s.theta)
    }
}

/// One physics step of the twin's named stages with motor speed commands ω_c (rad/s).
#[pyfunction]
pub fn step(
    model: &Bound<'_, PyTwinModel>,
    data: &Bound<'_, PyTwinData>,
    omega_c: [f64; 3],
) -> PyResult<()> {
    let m = model.get();
    let mut d = data.borrow_mut();
    d.check_model(m)?;
    let w = finite3("omega_c", omega_c)?;
    lsms_twin::step(&m.inner, &mut d.inner, &w).map_err(runtime_error)
}

/// `n` physics steps with the same ω_c, in one call from Python (the same steps as `n` calls of
/// `step`, bit for bit), without the interpreter lock.
#[pyfunction]
pub fn step_n(
    py: Python<'_>,
    model: &Bound<'_, PyTwinModel>,
    data: &Bound<'_, PyTwinData>,
    omega_c: [f64; 3],
    n: u64,
) -> PyResult<()> {
    if n > MAX_STEPS_PER_CALL {
        return Err(value_error(format!(
            "n = {n} steps: at most {MAX_STEPS_PER_CALL} per call"
        )));
    }
    let m = model.get();
    let mut d = data.borrow_mut();
    d.check_model(m)?;
    let w = finite3("omega_c", omega_c)?;
    let (model, data) = (&*m.inner, &mut d.inner);
    py.detach(|| {
        for _ in 0..n {
            lsms_twin::step(model, data, &w)?;
        }
        Ok(())
    })
    .map_err(|e: lsms_twin::TwinError| runtime_error(e))
}

/// The gains κ (1/s) from Python: the paper's (Eq. 53) when None, else three positive numbers.
fn gains_of(g: Option<[f64; 3]>) -> PyResult<Gains> {
    match g {
        None => Ok(Gains::PAPER),
        Some(k) => {
            if let Some(i) = k.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(value_error(format!(
                    "gains[{i}] = {}: each gain κ must be finite and positive",
                    k[i]
                )));
            }
            Ok(Gains {
                kappa0: k[0],
                kappa1: k[1],
                kappa2: k[2],
            })
        }
    }
}

/// A built-in law (`paper`, `l1`, `integral`) on the belief of `profile`, within the motors' limits
/// of a run on `plant`.
fn builtin_law(
    crane: &CraneModel,
    law: &str,
    profile: ProfileKind,
    plant: PlantKind,
    gains: Gains,
) -> PyResult<Box<dyn ControlLaw + Send>> {
    let kind: LawSpec = law.parse().map_err(value_error)?;
    let belief =
        Belief::new(crane, profile.epsilon(), CableGeometry::Point, gains).map_err(value_error)?;
    let limits = lsms_sim::spec::motors_limited(profile, plant).then(|| crane.motor_max_speeds());
    Ok(kind.build(*belief.controller(), limits))
}

/// The paper's law (Eq. 23, 24, 27), or one of its augmentations, on the belief of a profile.
#[pyclass(frozen, name = "Controller", module = "lsms._lsms")]
pub struct PyController {
    law: Mutex<Box<dyn ControlLaw + Send>>,
    crane: Arc<CraneModel>,
    kind: String,
    gains: Gains,
    profile: ProfileKind,
}

impl PyController {
    /// The law, for one call.
    fn locked(&self) -> PyResult<std::sync::MutexGuard<'_, Box<dyn ControlLaw + Send>>> {
        self.law
            .lock()
            .map_err(|_| runtime_error("the law panicked earlier"))
    }
}

#[pymethods]
impl PyController {
    /// `law` (`paper`, `l1` or `integral`) on the belief of `crane` for `profile`, with gains κ
    /// (the paper's, Eq. 53, when None).
    #[new]
    #[pyo3(signature = (crane, *, profile = "hardware", law = "paper", gains = None))]
    fn new(crane: &PyCrane, profile: &str, law: &str, gains: Option<[f64; 3]>) -> PyResult<Self> {
        let kind = profile_of(profile)?;
        let g = gains_of(gains)?;
        let plant = PlantKind::Twin(CableKind::Wrap);
        Ok(PyController {
            law: Mutex::new(builtin_law(&crane.inner, law, kind, plant, g)?),
            crane: Arc::clone(&crane.inner),
            kind: law.to_string(),
            gains: g,
            profile: kind,
        })
    }

    /// Motor speed commands ω_c (rad/s) for sensed θ (and motor speeds ω), desired θ_d and θ̇_d.
    #[pyo3(signature = (theta, theta_d, theta_d_dot, omega = None, t = 0.0))]
    fn command<'py>(
        &self,
        py: Python<'py>,
        theta: [f64; 3],
        theta_d: [f64; 3],
        theta_d_dot: [f64; 3],
        omega: Option<[f64; 3]>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let readings = Readings {
            t,
            theta: finite3("theta", theta)?,
            omega: finite3("omega", omega.unwrap_or([0.0; 3]))?,
            tension: [f64::NAN; 2],
        };
        let (td, tdd) = (
            finite3("theta_d", theta_d)?,
            finite3("theta_d_dot", theta_d_dot)?,
        );
        let out = self.locked()?.command(&readings, &td, &tdd);
        Ok(PyArray1::from_slice(py, &out.omega_c))
    }

    /// Forget the law's internal state (integrators, adaptive estimates).
    fn reset(&self) -> PyResult<()> {
        self.locked()?.reset();
        Ok(())
    }

    /// The law and its parameters, as reports name them.
    fn describe(&self) -> PyResult<String> {
        Ok(self.locked()?.describe())
    }
}

/// What a Python law reads at a tick: time, sensed θ (or the estimator's θ̂), motor speeds, tensions.
#[pyclass(frozen, name = "Readings", module = "lsms._lsms")]
pub struct PyReadings {
    inner: Readings,
}

#[pymethods]
impl PyReadings {
    /// Time (s).
    #[getter]
    fn t(&self) -> f64 {
        self.inner.t
    }
    /// Joint angles θ the law acts on (rad).
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.theta)
    }
    /// Motor speed readings ω (rad/s).
    #[getter]
    fn omega<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.omega)
    }
    /// Tension readings of A and B (N); NaN where the crane has no load cell.
    #[getter]
    fn tension<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.tension)
    }
}

/// A Python callable `law(readings, theta_d, theta_d_dot) -> omega_c` as a [`ControlLaw`]: its
/// believed model is the crane's on the run's profile; the error e and the configurations in its
/// output are formed from the readings, as the paper's law forms them (Eq. 15, Tables I–II). The
/// first exception it raises stops the run (a non-finite command) and is raised again by the caller.
struct PyLaw {
    model: AnalyticModel,
    callable: Py<PyAny>,
    error: Option<PyErr>,
}

impl PyLaw {
    fn call(
        &self,
        py: Python<'_>,
        r: &Readings,
        td: &[f64; 3],
        tdd: &[f64; 3],
    ) -> PyResult<[f64; 3]> {
        let readings = Py::new(py, PyReadings { inner: *r })?;
        let out = self.callable.bind(py).call1((
            readings,
            PyArray1::from_slice(py, td),
            PyArray1::from_slice(py, tdd),
        ))?;
        out.extract::<[f64; 3]>()
            .map_err(|e| value_error(format!("the law must return three motor speeds: {e}")))
    }
}

impl ControlLaw for PyLaw {
    fn model(&self) -> &AnalyticModel {
        &self.model
    }

    fn reset(&mut self) {
        if self.error.is_some() {
            return;
        }
        Python::attach(|py| {
            let c = self.callable.bind(py);
            if let Ok(true) = c.hasattr("reset") {
                if let Err(e) = c.call_method0("reset") {
                    self.error = Some(e);
                }
            }
        });
    }

    fn describe(&self) -> String {
        "python".into()
    }

    fn command(&mut self, r: &Readings, td: &[f64; 3], tdd: &[f64; 3]) -> ControlOutput {
        let omega_c = if self.error.is_some() {
            [f64::NAN; 3]
        } else {
            match Python::attach(|py| self.call(py, r, td, tdd)) {
                Ok(w) => w,
                Err(e) => {
                    self.error = Some(e);
                    [f64::NAN; 3]
                }
            }
        };
        let (config_a, config_b) = self.model.configs(r.theta[1], r.theta[2]);
        ControlOutput {
            omega_c,
            e: [0, 1, 2].map(|i| r.theta[i] - td[i]),
            config_a,
            config_b,
        }
    }
}

/// A law from Python: a [`PyController`] (its law, copied fresh) or a callable.
enum Law {
    Builtin(Box<dyn ControlLaw + Send>),
    Python(Box<PyLaw>),
}

impl Law {
    fn as_dyn(&mut self) -> &mut dyn ControlLaw {
        match self {
            Law::Builtin(l) => &mut **l,
            Law::Python(l) => &mut **l,
        }
    }

    /// The exception a Python law raised, if any.
    fn take_error(&mut self) -> Option<PyErr> {
        match self {
            Law::Builtin(_) => None,
            Law::Python(l) => l.error.take(),
        }
    }
}

/// The law of the `law` argument: a law name, a [`PyController`], or a callable; the paper's law
/// when None.
fn law_of(
    law: Option<&Bound<'_, PyAny>>,
    crane: &CraneModel,
    profile: ProfileKind,
    plant: PlantKind,
) -> PyResult<Law> {
    let Some(law) = law else {
        return Ok(Law::Builtin(builtin_law(
            crane,
            "paper",
            profile,
            plant,
            Gains::PAPER,
        )?));
    };
    if let Ok(name) = law.extract::<String>() {
        return Ok(Law::Builtin(builtin_law(
            crane,
            &name,
            profile,
            plant,
            Gains::PAPER,
        )?));
    }
    if let Ok(c) = law.cast::<PyController>() {
        let c = c.get();
        let law = builtin_law(&c.crane, &c.kind, c.profile, plant, c.gains)?;
        return Ok(Law::Builtin(law));
    }
    if law.is_callable() {
        let model = nominal_model(crane, profile.epsilon()).map_err(value_error)?;
        return Ok(Law::Python(Box::new(PyLaw {
            model,
            callable: law.clone().unbind(),
            error: None,
        })));
    }
    Err(value_error(
        "law: expected \"paper\", \"l1\", \"integral\", a Controller or a callable law(readings, theta_d, theta_d_dot)",
    ))
}

/// The estimator the law acts through: `none`, `ukf` or `hybrid` (the CLI's `--estimator`).
fn estimation_of(s: &str) -> PyResult<EstimationSpec> {
    let kind: EstimatorKind = s.parse().map_err(value_error)?;
    Ok(EstimationSpec {
        kind,
        ..EstimationSpec::default()
    })
}

/// A flown run: its summary (the `run --json` report) and its tick log.
#[pyclass(frozen, name = "Flight", module = "lsms._lsms")]
pub struct PyFlight {
    summary: String,
    ticks: Vec<Tick>,
}

/// Stack `f` of every tick as an (n, k) array.
fn column<'py, const K: usize>(
    py: Python<'py>,
    ticks: &[Tick],
    f: impl Fn(&Tick) -> [f64; K],
) -> Bound<'py, PyArray2<f64>> {
    let v: Vec<f64> = ticks.iter().flat_map(f).collect();
    let a = Array2::from_shape_vec((ticks.len(), K), v).expect("n rows of K values");
    PyArray2::from_owned_array(py, a)
}

#[pymethods]
impl PyFlight {
    /// The run's report as JSON (schema `lsms.run`: Table III statistics, events, rates, law).
    #[getter]
    fn summary_json(&self) -> &str {
        &self.summary
    }

    /// The tick log, one row per control tick: a dict of arrays `t` (n,), and `theta`, `theta_d`,
    /// `theta_d_dot`, `theta_sensed`, `theta_hat`, `e`, `omega_c`, `omega` (n, 3), `tension` (n, 2).
    fn ticks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let d = pyo3::types::PyDict::new(py);
        let t: Vec<f64> = self.ticks.iter().map(|k| k.t).collect();
        d.set_item("t", PyArray1::from_vec(py, t))?;
        d.set_item("theta", column(py, &self.ticks, |k| k.theta))?;
        d.set_item("theta_d", column(py, &self.ticks, |k| k.theta_d))?;
        d.set_item("theta_d_dot", column(py, &self.ticks, |k| k.theta_d_dot))?;
        d.set_item("theta_sensed", column(py, &self.ticks, |k| k.theta_sensed))?;
        d.set_item("theta_hat", column(py, &self.ticks, |k| k.theta_hat))?;
        d.set_item("e", column(py, &self.ticks, |k| k.e))?;
        d.set_item("omega_c", column(py, &self.ticks, |k| k.omega_c))?;
        d.set_item("omega", column(py, &self.ticks, |k| k.omega))?;
        d.set_item("tension", column(py, &self.ticks, |k| k.tension))?;
        Ok(d)
    }
}

/// Fly one of the paper's tests (`test`, the shoulder test by default) or a trajectory file
/// (`trajectory`, as the CLI's `run --trajectory` reads it) with `law` (a law name, a Controller or
/// a Python callable) on `plant` and `profile`, through the run assembly the CLI's `run` uses; `force` flies a loop the
/// stability analysis finds unstable.
#[pyfunction]
#[pyo3(signature = (law = None, *, crane = None, test = None, trajectory = None, time_scale = 1.0, profile = "hardware", plant = "twin", cable = "wrap", payload_kg = 35.0, gravity = 1.62, physics_hz = None, estimator = "none", seed = 0, supervise = true, force = false, record = None))]
#[allow(clippy::too_many_arguments)] // the run specification as keyword arguments, as the issue asks
pub fn fly(
    law: Option<&Bound<'_, PyAny>>,
    crane: Option<&PyCrane>,
    test: Option<&str>,
    trajectory: Option<PathBuf>,
    time_scale: f64,
    profile: &str,
    plant: &str,
    cable: &str,
    payload_kg: f64,
    gravity: f64,
    physics_hz: Option<f64>,
    estimator: &str,
    seed: u64,
    supervise: bool,
    force: bool,
    record: Option<PathBuf>,
) -> PyResult<PyFlight> {
    let crane = crane_or_builtin(crane);
    let kind = profile_of(profile)?;
    let plant = plant_of(plant, cable)?;
    let (reference, label) =
        match (test, trajectory) {
            (Some(_), Some(_)) => return Err(value_error(
                "test and trajectory: fly one of the paper's tests or a trajectory file, not both",
            )),
            (_, Some(p)) => {
                if time_scale != 1.0 {
                    return Err(value_error("time_scale applies to a test only"));
                }
                let at = |e: &dyn std::fmt::Display| value_error(format!("{}: {e}", p.display()));
                let text = lsms_model::files::read_input(&p).map_err(|e| at(&e))?;
                let traj =
                    lsms_sim::reference::trajectory_from_text(&text, &crane).map_err(|e| at(&e))?;
                let name = p.display().to_string();
                let reference = ReferenceSpec::Trajectory {
                    name,
                    trajectory: Arc::new(traj),
                };
                (reference, "run".to_string())
            }
            (t, None) => {
                let test = test_of(t.unwrap_or("shoulder"))?;
                (
                    ReferenceSpec::Test { test, time_scale },
                    test.key().to_string(),
                )
            }
        };
    let scenario = Scenario::new(payload_kg, gravity, physics_hz).map_err(value_error)?;
    let mut law = law_of(law, &crane, kind, plant)?;
    let spec = RunSpec::builder(Arc::clone(&crane), reference)
        .belief(Belief::of_law(law.as_dyn(), kind))
        .profile(kind)
        .plant(plant)
        .scenario(scenario)
        .seed(seed)
        .estimation(estimation_of(estimator)?)
        .supervise(supervise && plant == PlantKind::Twin(CableKind::Wrap))
        .force(force)
        .build()
        .map_err(value_error)?;
    // The recording's file is checked when the session opens, before the run; it is put in place
    // whole when the session closes, or not at all.
    let session = open_session(record)?;
    let mut recorder = match &session {
        Some(s) => Some(s.recorder(&label, &crane).map_err(runtime_error)?),
        None => None,
    };
    let mut unwatched = ();
    let observer: &mut dyn Observer = match recorder.as_mut() {
        Some(r) => r,
        None => &mut unwatched,
    };
    let flight = spec.fly(law.as_dyn(), observer).map_err(runtime_error)?;
    if let Some(r) = recorder {
        r.finish(Some(&flight.run)).map_err(runtime_error)?;
    }
    if let Some(e) = law.take_error() {
        return Err(e);
    }
    if let Some(e) = &flight.run.error {
        return Err(runtime_error(format!("{label}: {e}")));
    }
    if let Some(s) = session {
        s.close().map_err(runtime_error)?;
    }
    let from = spec.path().start_time();
    let stats = error_stats(&flight.run.ticks, from);
    let ee = end_effector_error(&crane.geometry.points, &flight.run.ticks, from);
    let summary =
        serde_json::to_string(&RunSummary::of(&flight, stats, ee)).map_err(runtime_error)?;
    Ok(PyFlight {
        summary,
        ticks: flight.run.ticks,
    })
}

/// A recording session writing the `.rrd` file `path`, checked now by the rules of every output
/// (`lsms_record::Session::open`), or none.
fn open_session(path: Option<PathBuf>) -> PyResult<Option<Session>> {
    if path.is_none() {
        return Ok(None);
    }
    let opts = RecordOptions {
        rrd: path,
        ..RecordOptions::default()
    };
    Session::open(&opts).map_err(value_error)
}

/// The suite's hooks from Python: each test recorded into the session (one recording per test in
/// the one `.rrd`), when there is one.
struct RecordingHooks<'a> {
    crane: &'a CraneModel,
    session: Option<&'a Session>,
    recorder: Option<Recorder>,
    /// The observer of a test without a recording.
    unwatched: (),
}

impl SuiteHooks for RecordingHooks<'_> {
    fn begin(&mut self, test: SuiteTest, _t_end: f64) -> Result<(), String> {
        if let Some(s) = self.session {
            self.recorder = Some(
                s.recorder(test.key(), self.crane)
                    .map_err(|e| e.to_string())?,
            );
        }
        Ok(())
    }
    fn observer(&mut self) -> &mut dyn Observer {
        match self.recorder.as_mut() {
            Some(r) => r,
            None => &mut self.unwatched,
        }
    }
    fn end(&mut self, _test: SuiteTest, run: &Run) -> Result<(), String> {
        if let Some(r) = self.recorder.take() {
            r.finish(Some(run)).map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// Fly the paper's suite (Section IV) with `law` and return its report as JSON (the schema `suite
/// --json` prints): Table III, position hold, switches, Theorems 1–2.
#[pyfunction]
#[pyo3(signature = (law = None, *, crane = None, tests = None, time_scale = 1.0, profile = "hardware", plant = "twin", cable = "wrap", payload_kg = 35.0, gravity = 1.62, physics_hz = None, estimator = "none", supervise = true, force = false, record = None))]
#[allow(clippy::too_many_arguments)] // the run specification as keyword arguments, as the issue asks
pub fn suite_json(
    law: Option<&Bound<'_, PyAny>>,
    crane: Option<&PyCrane>,
    tests: Option<Vec<String>>,
    time_scale: f64,
    profile: &str,
    plant: &str,
    cable: &str,
    payload_kg: f64,
    gravity: f64,
    physics_hz: Option<f64>,
    estimator: &str,
    supervise: bool,
    force: bool,
    record: Option<PathBuf>,
) -> PyResult<String> {
    let crane = crane_or_builtin(crane);
    let kind = profile_of(profile)?;
    let plant = plant_of(plant, cable)?;
    let tests = match tests {
        None => SuiteTest::ALL.to_vec(),
        Some(v) => v.iter().map(|s| test_of(s)).collect::<PyResult<_>>()?,
    };
    let mut law = law_of(law, &crane, kind, plant)?;
    let opts = SuiteOptions {
        profile: kind,
        plant,
        scenario: Scenario::new(payload_kg, gravity, physics_hz).map_err(value_error)?,
        tests,
        time_scale,
        estimation: estimation_of(estimator)?,
        supervise: supervise && plant == PlantKind::Twin(CableKind::Wrap),
        force,
        ..SuiteOptions::default()
    };
    let session = open_session(record)?;
    let mut hooks = RecordingHooks {
        crane: &crane,
        session: session.as_ref(),
        recorder: None,
        unwatched: (),
    };
    let report = run_suite(&crane, &opts, law.as_dyn(), &mut hooks);
    if let Some(e) = law.take_error() {
        return Err(e);
    }
    let report = report.map_err(|e| match e {
        // A run the plant stopped, or its recording that failed.
        e @ (SuiteError::Run { .. } | SuiteError::Plant(..) | SuiteError::Hook(..)) => {
            runtime_error(e)
        }
        e => value_error(e),
    })?;
    if let Some(s) = session {
        s.close().map_err(runtime_error)?;
    }
    let summary = SuiteSummary::of(&report, CableGeometry::Point);
    serde_json::to_string(&summary).map_err(runtime_error)
}

/// Validate the analytic model against contact physics (the CLI's `validate --json`, wrap cables):
/// the paper's law drives shoulder and elbow slowly across Ω_s in the twin, and the angles where
/// spreader contact emerged are compared with the transitions θ1*, θ2*, θ2** of Eq. (4)–(12).
#[pyfunction]
#[pyo3(signature = (*, crane = None, pulley_radius = None, ea_scale = 100.0, damping_scale = 1.0, rate_deg_s = 2.0, payload_kg = 35.0, gravity = 1.62, physics_hz = None, model = "point"))]
#[allow(clippy::too_many_arguments)] // the validation's options as keyword arguments
pub fn validate_json(
    py: Python<'_>,
    crane: Option<&PyCrane>,
    pulley_radius: Option<f64>,
    ea_scale: f64,
    damping_scale: f64,
    rate_deg_s: f64,
    payload_kg: f64,
    gravity: f64,
    physics_hz: Option<f64>,
    model: &str,
) -> PyResult<String> {
    let crane = crane_or_builtin(crane);
    let scenario = Scenario::new(payload_kg, gravity, physics_hz).map_err(value_error)?;
    let geometry = cables_of(model)?;
    let opts = ValidateOptions {
        // `+ 0.0`: a radius of -0 is 0.
        pulley_radius: pulley_radius.map(|r| r + 0.0),
        ea_scale,
        damping_scale,
        rate_deg_s,
        payload_kg: scenario.payload_kg(),
        gravity: scenario.gravity(),
        physics_hz,
        model: geometry,
        ..ValidateOptions::default()
    };
    opts.check().map_err(|e| {
        value_error(format!(
            "{} {} {}",
            e.name.replace('-', "_"),
            lsms_control::short_num(e.value),
            e.reason
        ))
    })?;
    let report = py
        .detach(|| run_validation(&crane, &opts, &mut |_| {}))
        .map_err(runtime_error)?;
    let summary = ValidateSummary::of(&report, "wrap", ea_scale, damping_scale);
    serde_json::to_string(&summary).map_err(runtime_error)
}

/// Fly a pick-and-place mission (the CLI's `mission --json`): the mission's TOML text, on the
/// profile, with the supervisor (and its overload guard) unless `supervise` is false. A mission
/// refused before the flight raises ValueError with the CLI's one line.
#[pyfunction]
#[pyo3(signature = (text, *, crane = None, profile = "hardware", gravity = 1.62, seed = 0, supervise = true, law = "paper"))]
#[allow(clippy::too_many_arguments)] // the mission command's options as keyword arguments
pub fn mission_json(
    py: Python<'_>,
    text: &str,
    crane: Option<&PyCrane>,
    profile: &str,
    gravity: f64,
    seed: u64,
    supervise: bool,
    law: &str,
) -> PyResult<String> {
    use lsms_sim::mission::{fly, Mission, MissionError};
    let crane = crane_or_builtin(crane);
    let profile = profile_of(profile)?;
    let law: LawSpec = law.parse().map_err(value_error)?;
    let refused = |e: MissionError| match e {
        MissionError::Twin(e) => runtime_error(e),
        e => value_error(e.to_string()),
    };
    let control_hz = lsms_sim::runner::LoopOptions::default().control_hz;
    let plan = Mission::from_toml(text)
        .and_then(|m| m.plan(&crane, gravity, control_hz))
        .map_err(refused)?;
    let (spec, branch) = plan
        .spec(&crane, profile, seed, supervise, law)
        .map_err(refused)?;
    let run = py
        .detach(|| fly(&plan, &spec, branch, &mut (), false))
        .map_err(refused)?;
    serde_json::to_string(&run.report).map_err(runtime_error)
}

/// Stability before flight (the CLI's `stability --json`): the linearized sampled closed loop of
/// the crane and `law` (`paper`, `l1`, `integral`: an augmentation's states included) at `poses`
/// poses along a test, or over a `grid` × `grid` grid of Ω_s.
#[pyfunction]
#[pyo3(signature = (law = "paper", *, crane = None, test = None, grid = None, poses = 25, profile = "hardware", model = "point", payload_kg = 35.0, gravity = 1.62))]
#[allow(clippy::too_many_arguments)] // the stability command's options as keyword arguments
pub fn stability_json(
    py: Python<'_>,
    law: &str,
    crane: Option<&PyCrane>,
    test: Option<&str>,
    grid: Option<usize>,
    poses: usize,
    profile: &str,
    model: &str,
    payload_kg: f64,
    gravity: f64,
) -> PyResult<String> {
    use lsms_sim::stability::StudyPoses;
    let crane = crane_or_builtin(crane);
    let kind = profile_of(profile)?;
    let law: LawSpec = law.parse().map_err(value_error)?;
    if grid.is_some() && test.is_some() {
        return Err(value_error(
            "test and grid: analyse along a test or over a grid, not both",
        ));
    }
    let at = match grid {
        Some(n) => StudyPoses::Grid(n),
        None => StudyPoses::Along(poses),
    }
    .check()
    .map_err(|e| value_error(e.replace("--", "")))?;
    let test = test_of(test.unwrap_or("all"))?;
    let scenario = Scenario::new(payload_kg, gravity, None).map_err(value_error)?;
    let belief = Belief::new(&crane, kind.epsilon(), cables_of(model)?, Gains::PAPER)
        .map_err(value_error)?;
    let spec = RunSpec::builder(
        Arc::clone(&crane),
        ReferenceSpec::Test {
            test,
            time_scale: 1.0,
        },
    )
    .belief(belief)
    .profile(kind)
    .scenario(scenario)
    .law(law)
    .force(true)
    .build()
    .map_err(value_error)?;
    let study = py
        .detach(|| spec.stability_study(at))
        .ok_or_else(|| value_error("the analysis models the twin with wrap cables"))?
        .map_err(|e| runtime_error(format!("the analysis: {e}")))?;
    serde_json::to_string(&study).map_err(runtime_error)
}

/// A Monte Carlo study (the CLI's `montecarlo`): `runs` runs of a test on dispersed copies of the
/// crane (hardware twin, the law believing the nominal crane), on `jobs` threads. Returns the rows as
/// CSV (the study's `runs.csv`) and the summary as JSON (its `summary.json`).
#[pyfunction]
#[pyo3(signature = (*, crane = None, runs = 100, seed = 1, test = "all", time_scale = 1.0, dispersions = None, model = "point", law = "paper", estimator = "none", jobs = None, force = false))]
#[allow(clippy::too_many_arguments)] // the study's inputs as keyword arguments
pub fn montecarlo_csv(
    py: Python<'_>,
    crane: Option<&PyCrane>,
    runs: u64,
    seed: u64,
    test: &str,
    time_scale: f64,
    dispersions: Option<&str>,
    model: &str,
    law: &str,
    estimator: &str,
    jobs: Option<usize>,
    force: bool,
) -> PyResult<(String, String)> {
    use lsms_montecarlo::{run_many, summarize, Study, StudyReference};
    let (crane, urdf) = match crane {
        Some(c) => ((*c.inner).clone(), c.urdf.to_string()),
        None => (
            CraneModel::builtin(),
            lsms_model::urdf::BUILTIN_URDF.to_string(),
        ),
    };
    let test = test_of(test)?;
    let dispersions = match dispersions {
        None => lsms_montecarlo::dispersion::Dispersions::default(),
        Some(t) => lsms_montecarlo::dispersion::Dispersions::from_toml(t)
            .map_err(|e| value_error(format!("dispersions: {e}")))?,
    };
    let law: LawSpec = law.parse().map_err(value_error)?;
    let estimation = estimation_of(estimator)?;
    let trajectory = test
        .trajectory(time_scale, &crane.envelope, &crane.limits)
        .map_err(|e| value_error(format!("{}: {e}", test.key())))?;
    let jobs = match jobs {
        Some(0) => return Err(value_error("jobs = 0: at least one thread")),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let study = Study::new(
        crane,
        trajectory,
        StudyReference::Test { test, time_scale },
        dispersions,
        seed,
        runs,
        cables_of(model)?,
        force,
    )
    .and_then(|s| s.with_loop(law, estimation))
    .map_err(value_error)?;
    let meta = lsms_montecarlo::StudyMeta::of(&study, &urdf);
    let rows = py
        .detach(|| run_many(&study, 0..runs, jobs, &|_| {}))
        .map_err(runtime_error)?;
    let summary = summarize(&rows);
    let doc = lsms_montecarlo::summary::StudyReport::new(&meta, &summary);
    let json = serde_json::to_string(&doc).map_err(runtime_error)?;
    Ok((lsms_montecarlo::table::csv(&rows), json))
}

/// One of the paper's tests as a reference θ_d(t) (Section IV), checked against the crane's safe
/// envelope and rate limits.
#[pyclass(frozen, name = "Reference", module = "lsms._lsms")]
pub struct PyReference {
    inner: lsms_control::trajectory::Trajectory,
}

#[pymethods]
impl PyReference {
    /// Test `test` of `crane` (the built-in L35 when None), time-compressed by `time_scale`.
    #[new]
    #[pyo3(signature = (test = "shoulder", *, crane = None, time_scale = 1.0))]
    fn new(test: &str, crane: Option<&PyCrane>, time_scale: f64) -> PyResult<Self> {
        let crane = crane_or_builtin(crane);
        let t = test_of(test)?;
        let inner = t
            .trajectory(time_scale, &crane.envelope, &crane.limits)
            .map_err(value_error)?;
        Ok(PyReference { inner })
    }
    /// First time (s).
    #[getter]
    fn start_time(&self) -> f64 {
        Reference::start_time(&self.inner)
    }
    /// Last time (s).
    #[getter]
    fn end_time(&self) -> f64 {
        Reference::end_time(&self.inner)
    }
    /// (θ_d, θ̇_d) at `t` (rad, rad/s).
    fn sample(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let s = Reference::sample(&self.inner, t);
        (s.theta, s.theta_dot)
    }
}

/// The extension module.
#[pymodule]
fn _lsms(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCrane>()?;
    m.add_class::<PyAnalyticModel>()?;
    m.add_class::<PyTwinModel>()?;
    m.add_class::<PyTwinData>()?;
    m.add_class::<PyController>()?;
    m.add_class::<PyReadings>()?;
    m.add_class::<PyFlight>()?;
    m.add_class::<PyReference>()?;
    m.add_function(wrap_pyfunction!(step, m)?)?;
    m.add_function(wrap_pyfunction!(step_n, m)?)?;
    m.add_function(wrap_pyfunction!(fly, m)?)?;
    m.add_function(wrap_pyfunction!(suite_json, m)?)?;
    m.add_function(wrap_pyfunction!(validate_json, m)?)?;
    m.add_function(wrap_pyfunction!(mission_json, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_csv, m)?)?;
    m.add_function(wrap_pyfunction!(stability_json, m)?)?;
    m.add("MAX_STEPS_PER_CALL", MAX_STEPS_PER_CALL)?;
    Ok(())
}
