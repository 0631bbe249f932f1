"""Runs through the run assembly the CLI uses: the suite, a Python law, the tick log."""

import json
import subprocess

import numpy as np
import pytest

import lsms


class JacobianPd:
    """The joint-space PD law of examples/custom_controller.rs, written in Python: joint-rate
    commands u = theta_d_dot - Kp e - Kd e_dot mapped to the motors through the cable Jacobian of
    the analytic model (Eq. 13, 18), with the same arithmetic in the same order."""

    def __init__(self, model, dt):
        self.m = model
        self.kp = [1.25, 3.5, 3.5]
        self.kd = [0.0, 0.05, 0.05]
        self.dt = dt
        self.last_e = None

    def reset(self):
        self.last_e = None

    def jacobian(self, t1, t2):
        h = 1e-6
        a_p, b_p1 = self.m.cables(t1 + h, t2)
        a_m, b_m1 = self.m.cables(t1 - h, t2)
        _, b_p2 = self.m.cables(t1, t2 + h)
        _, b_m2 = self.m.cables(t1, t2 - h)
        return (a_p - a_m) / (2.0 * h), ((b_p1 - b_m1) / (2.0 * h), (b_p2 - b_m2) / (2.0 * h))

    def __call__(self, readings, theta_d, theta_d_dot):
        theta = [float(x) for x in readings.theta]
        e = [theta[i] - float(theta_d[i]) for i in range(3)]
        if self.last_e is None:
            e_dot = [0.0, 0.0, 0.0]
        else:
            e_dot = [(e[i] - self.last_e[i]) / self.dt for i in range(3)]
        self.last_e = e
        u = [float(theta_d_dot[i]) - self.kp[i] * e[i] - self.kd[i] * e_dot[i] for i in range(3)]
        ja, jb = self.jacobian(theta[1], theta[2])
        m = self.m
        return (u[0] / m.i0, -(ja * u[1]) / (m.i_a * m.r_a),
                -(jb[0] * u[1] + jb[1] * u[2]) / (m.i_b * m.r_b))


@pytest.mark.parametrize("test", ["waist", "shoulder", "elbow", "all"])
def test_a_python_law_flies_as_the_rust_law(custom_controller, test):
    """The Python PD law and the Rust one, each on the same twin, on each of the suite's four
    tests: Table III figures to 1e-12."""
    rust = json.loads(subprocess.run([str(custom_controller), test, "--json"],
                                     check=True, capture_output=True, text=True).stdout)
    crane = lsms.Crane.load()
    law = JacobianPd(crane.analytic("hardware"), 1.0 / 400.0)
    flight = lsms.fly(law, test=test, supervise=False)
    for key in ("max_deg", "mean_deg", "std_deg"):
        np.testing.assert_allclose(flight.stats[key], rust["custom"][key], rtol=1e-12, atol=1e-12)
    # The paper's law by name on the same run: the Rust example's second row.
    paper = lsms.fly("paper", test=test, supervise=False)
    for key in ("max_deg", "mean_deg", "std_deg"):
        np.testing.assert_allclose(paper.stats[key], rust["paper"][key], rtol=1e-12, atol=1e-12)
    # The two laws differ (the comparison above would hold for two copies of one law only).
    assert flight.stats["max_deg"] != paper.stats["max_deg"]


def test_the_suite_is_the_clis(lsms_cli):
    """`lsms.suite` and `lsms suite --json` fly the same runs: the same report."""
    cli = subprocess.run([str(lsms_cli), "suite", "--test", "waist", "--time-scale", "0.5",
                          "--json"], check=True, capture_output=True, text=True)
    py = lsms.suite(tests=["waist"], time_scale=0.5)
    assert dict(py) == json.loads(cli.stdout)
    rows = py.table3()
    assert [r["test"] for r in rows] == ["waist"]
    assert 0.0 < rows[0]["max_deg"][0] < 1.0


def test_the_tick_log_is_the_runs(tmp_path):
    flight = lsms.fly(test="waist", profile="ideal", time_scale=0.5)
    ticks = flight.ticks
    n = ticks["t"].shape[0]
    assert n > 100
    for k in ("theta", "theta_d", "e", "omega_c", "omega", "theta_sensed", "theta_hat"):
        assert ticks[k].shape == (n, 3), k
    assert ticks["tension"].shape == (n, 2)
    assert np.all(np.diff(ticks["t"]) > 0)
    np.testing.assert_array_equal(ticks["e"], ticks["theta"] - ticks["theta_d"])
    # The report's Table III row is the log's: max |e_i| in degrees.
    np.testing.assert_allclose(flight.stats["max_deg"],
                               np.degrees(np.abs(ticks["e"]).max(axis=0)), rtol=1e-12)
    pd = pytest.importorskip("pandas")
    df = flight.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == n
    assert list(df.columns[:4]) == ["t", "theta0", "theta1", "theta2"]


def test_a_python_law_that_raises_stops_the_run():
    calls = []

    def law(readings, theta_d, theta_d_dot):
        calls.append(readings.t)
        if len(calls) > 10:
            raise KeyError("boom")
        return (0.0, 0.0, 0.0)

    with pytest.raises(KeyError, match="boom"):
        lsms.fly(law, test="waist", time_scale=0.5)
    assert len(calls) == 11
    with pytest.raises(ValueError, match="three motor speeds"):
        lsms.fly(lambda r, td, tdd: (1.0, 2.0), test="waist", time_scale=0.5)
    with pytest.raises(ValueError, match="law"):
        lsms.fly(42, test="waist")
    with pytest.raises(ValueError, match='test "nope"'):
        lsms.fly(test="nope")


def test_a_run_is_recorded_for_rerun(tmp_path):
    out = tmp_path / "waist.rrd"
    lsms.fly(test="waist", time_scale=0.5, record=str(out))
    data = out.read_bytes()
    assert len(data) > 10_000
    assert data[:4] == b"RRF2"  # Rerun's file magic
    # Nothing else is left beside it (the recording went to a temporary file, renamed whole).
    assert [p.name for p in tmp_path.iterdir()] == ["waist.rrd"]
    with pytest.raises(ValueError):
        lsms.fly(test="waist", time_scale=0.5, record=str(tmp_path))
    suite = tmp_path / "suite.rrd"
    lsms.suite(tests=["waist", "elbow"], time_scale=0.5, record=str(suite))
    assert suite.stat().st_size > len(data)


def test_validation_finds_the_analytic_transitions(lsms_cli):
    """With point pulleys, spreader contact emerges in the twin where Eq. (4)-(12) put it, and the
    report is the CLI's."""
    r = lsms.validate(pulley_radius=0.0)
    for spreader in ("D", "H", "I"):
        s = r[spreader]
        for d in (s["diff_down_deg"], s["diff_up_deg"]):
            if d is not None:
                assert abs(d) < 1e-6, (spreader, d)
        assert s["max_length_diff_m"] < 1e-9
    cli = subprocess.run([str(lsms_cli), "validate", "--pulley-radius", "0", "--json"],
                         check=True, capture_output=True, text=True)
    assert dict(r) == json.loads(cli.stdout)
    with pytest.raises(ValueError, match=r"^rate 0 must be in \[0.01, 100\] deg/s$"):
        lsms.validate(rate_deg_s=0.0)
    with pytest.raises(ValueError, match=r"^pulley_radius -1 must be a length"):
        lsms.validate(pulley_radius=-1.0)


def test_a_study_is_the_clis(lsms_cli, tmp_path):
    """`lsms.montecarlo` and `lsms montecarlo` make the same study: the same summary and rows; the
    rows do not depend on the threads."""
    args = dict(runs=6, seed=11, test="waist", time_scale=0.5)
    py = lsms.montecarlo(jobs=2, **args)
    out = tmp_path / "study"
    subprocess.run([str(lsms_cli), "montecarlo", "--runs", "6", "--seed", "11", "--test", "waist",
                    "--time-scale", "0.5", "--jobs", "1", "--out", str(out)],
                   check=True, capture_output=True, text=True)
    # Everything but the wall-clock times (the column `wall_s` and its sum).
    cli = json.loads((out / "summary.json").read_text())
    for doc in (py.summary, cli):
        assert doc["summary"].pop("wall_s_sum") > 0.0
    assert dict(py.summary) == cli
    pd = pytest.importorskip("pandas")
    rows = py.to_pandas()
    cli_rows = pd.read_csv(out / "runs.csv")
    assert list(rows.columns) == list(cli_rows.columns) and len(rows) == 6
    pd.testing.assert_frame_equal(rows.drop(columns="wall_s"), cli_rows.drop(columns="wall_s"),
                                  check_exact=True)
    assert py.summary.study["runs"] == 6
    with pytest.raises(ValueError, match=r"--runs 0 must be in"):
        lsms.montecarlo(runs=0)
    with pytest.raises(ValueError, match="dispersions"):
        lsms.montecarlo(runs=2, dispersions="payload_kg = 'heavy'")


def test_a_trajectory_file_flies_as_the_clis_run(lsms_cli, tmp_path):
    traj = tmp_path / "move.csv"
    traj.write_text("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n2,0,0,0\n12,20,-10,15\n14,20,-10,15\n")
    py = lsms.fly(trajectory=str(traj))
    cli = json.loads(subprocess.run([str(lsms_cli), "run", "--trajectory", str(traj), "--json"],
                                    check=True, capture_output=True, text=True).stdout)
    assert dict(py.summary) == cli
    assert py.ticks["t"][-1] == pytest.approx(14.0)
    # lsms.run is the CLI's `run` by name: the same flight.
    assert dict(lsms.run(traj).summary) == cli
    with pytest.raises(ValueError, match="fly\\(test="):
        lsms.run(traj, test="waist")
    with pytest.raises(ValueError, match="not both"):
        lsms.fly(test="waist", trajectory=str(traj))
    bad = tmp_path / "bad.csv"
    bad.write_text("t,theta0_deg,theta1_deg,theta2_deg\n0,0,0,0\n1,0,170,0\n")
    with pytest.raises(ValueError, match="bad.csv"):
        lsms.fly(trajectory=str(bad))


def test_a_mission_from_python_matches_the_cli(lsms_cli):
    """`lsms.mission` flies the same assembly as `lsms mission --json`: the same report."""
    from conftest import ROOT

    path = ROOT / "examples" / "missions" / "surface_sample.toml"
    r = lsms.mission(path, profile="ideal", law="integral")
    assert r.schema == "lsms.mission/1" and r.completed
    assert r.branch == "minus" and r.law.startswith("integral")
    (place,) = r.places
    assert place["placement_error_mm"] < 1.0
    assert abs(place["payload_estimate_kg"] - place["payload_kg"]) < 0.02 * place["payload_kg"]
    out = subprocess.run(
        [str(lsms_cli), "mission", str(path), "--profile", "ideal", "--law", "integral", "--json"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    cli = json.loads(out)
    for key in ("wall_s",):
        cli.pop(key)
        r.pop(key)
    assert dict(r) == cli
    # The text works as well as the path; a bad mission raises with the CLI's line.
    text = path.read_text().replace("kg = 8.0", "kg = 80.0")
    with pytest.raises(ValueError, match="rated load of 35 kg"):
        lsms.mission(text)


@pytest.mark.parametrize("law,states", [("paper", 10), ("l1", 28), ("integral", 13)])
def test_stability_from_python_is_the_clis(lsms_cli, law, states):
    report = lsms.stability(law, test="shoulder")
    cli = json.loads(
        subprocess.run(
            [str(lsms_cli), "stability", "--law", law, "--test", "shoulder", "--json"],
            check=True, capture_output=True, text=True,
        ).stdout
    )
    assert dict(report) == cli
    assert report.states == states and report.law.startswith(law)
    assert report.unstable == 0 and report.worst["max_modulus"] < 1.0
    with pytest.raises(ValueError, match="grid 61"):
        lsms.stability(law, grid=61)


def test_a_law_with_parameters_from_python():
    """A law name takes parameters after a colon, as on the CLI: the L1 filter of first order at
    0.3 Hz is predicted unstable along the shoulder test (the default second order is not), and a
    bad parameter raises ValueError naming it."""
    report = lsms.stability("l1:order=1,cutoff_hz=0.3", test="shoulder")
    assert "C(s) 0.3 Hz" in report.law and report.unstable > 0
    assert lsms.stability("l1:cutoff_hz=0.3", test="shoulder").unstable == 0
    assert report.worst["growth_per_s"] > 0.0
    with pytest.raises(ValueError, match="cutoff_hz"):
        lsms.stability("l1:cutoff_hz=-1")
