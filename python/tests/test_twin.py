"""The model/data API: steps, branches, and the checks at the boundary."""

import numpy as np
import pytest

import lsms


@pytest.fixture(scope="module")
def crane():
    return lsms.Crane.load()


@pytest.fixture(scope="module")
def model(crane):
    return lsms.TwinModel(crane, profile="hardware", initial_theta=[0.0, 0.3, 0.6], seed=7)


def state(d):
    return (d.t, *d.theta, *d.theta_dot, *d.theta_sensed, *d.omega, *d.tension, *d.rest_length,
            *d.path_length, *d.contact)


def test_step_n_is_bit_identical_to_n_steps(model):
    w = np.array([0.4, -20.0, 15.0])
    a, b = model.make_data(), model.make_data()
    for _ in range(1500):
        lsms.step(model, a, w)
    lsms.step_n(model, b, w, 1500)
    assert state(a) == state(b)
    assert a.t == pytest.approx(1500 * model.dt, rel=1e-12)
    # The commands moved the crane (a run that did nothing would pass the comparison too).
    assert np.abs(a.theta - np.array([0.0, 0.3, 0.6])).max() > 1e-3


def test_copy_branches_a_run(model):
    d = model.make_data()
    lsms.step_n(model, d, [0.0, 10.0, 0.0], 200)
    branch = d.copy()
    before = state(d)
    lsms.step_n(model, branch, [0.0, -30.0, 0.0], 400)
    assert state(d) == before
    assert state(branch) != before
    # Both branches go on from the same state: the same commands give the same states.
    twin = d.copy()
    lsms.step_n(model, d, [0.1, 5.0, 5.0], 300)
    lsms.step_n(model, twin, [0.1, 5.0, 5.0], 300)
    assert state(d) == state(twin)


def test_the_data_start_at_rest_at_static_tension(model):
    d = model.make_data()
    assert d.t == 0.0
    np.testing.assert_array_equal(d.theta, [0.0, 0.3, 0.6])
    np.testing.assert_array_equal(d.theta_dot, [0.0, 0.0, 0.0])
    assert (d.tension > 0).all()


def test_bad_arguments_raise_value_error_with_the_twins_message(crane, model):
    d = model.make_data()
    with pytest.raises(ValueError, match=r"omega_c\[1\] = NaN is not finite"):
        lsms.step(model, d, [0.0, float("nan"), 0.0])
    other = lsms.TwinModel(crane)
    with pytest.raises(ValueError, match="made by another TwinModel"):
        lsms.step(other, d, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="at most"):
        lsms.step_n(model, d, [0.0, 0.0, 0.0], lsms.MAX_STEPS_PER_CALL + 1)
    with pytest.raises(ValueError, match='profile "bogus"'):
        lsms.TwinModel(crane, profile="bogus")
    with pytest.raises(ValueError, match="nope.urdf"):
        lsms.Crane.load("/nonexistent/nope.urdf")
    with pytest.raises(ValueError, match="physics_hz|physics rate"):
        lsms.TwinModel(crane, physics_hz=-5.0)
    # A refused step leaves the data as they were.
    assert d.t == 0.0


def test_scenario_errors_are_the_run_specifications():
    """A bad scenario is refused before any work, with the run specification's own message."""
    with pytest.raises(ValueError, match=r"^payload -1 kg must be a mass in \[0, \d+\] kg$"):
        lsms.suite(tests=["waist"], payload_kg=-1.0)
    with pytest.raises(ValueError, match=r"^gravity inf m/s² must be in \[0, \d+\] m/s²$"):
        lsms.fly(test="waist", gravity=float("inf"))
    with pytest.raises(ValueError, match=r"^time scale 7 must be in"):
        lsms.fly(test="waist", time_scale=7.0)


def test_the_controller_is_the_papers_law(crane):
    """Eq. (23): with the crane on its reference, the waist command is theta_d_dot / i0 (e = 0)."""
    c = lsms.Controller(crane, profile="ideal")
    m = crane.analytic("ideal")
    theta = [0.2, 0.4, 0.9]
    w = c.command(theta, theta, [0.05, 0.0, 0.0])
    assert w[0] == pytest.approx(0.05 / m.i0, rel=1e-12)
    # An error in the waist alone commands kappa0 * e0 against it (Eq. 23, kappa0 = 1.25).
    w_e = c.command([0.21, 0.4, 0.9], theta, [0.0, 0.0, 0.0])
    assert w_e[0] == pytest.approx(-1.25 * 0.01 / m.i0, rel=1e-9)
    with pytest.raises(ValueError, match=r"gains\[1\]"):
        lsms.Controller(crane, gains=[1.0, -2.0, 1.0])
