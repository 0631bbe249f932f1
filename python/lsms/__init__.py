"""The LSMS digital twin from Python.

The twin keeps MuJoCo's split of model and data::

    import lsms
    crane = lsms.Crane.load()                 # the built-in LSMS-L35
    model = lsms.TwinModel(crane, profile="hardware")
    data = model.make_data()
    lsms.step(model, data, [0.0, 5.0, 0.0])   # one physics step with motor speed commands
    lsms.step_n(model, data, [0.0, 5.0, 0.0], 2000)
    branch = data.copy()

and the paper's experiment is one call::

    report = lsms.suite()                     # Table III, position hold, Theorems 1-2
    flight = lsms.fly(my_law, test="shoulder")  # a Python law on the twin

A law is ``"paper"``, ``"l1"``, ``"integral"``, an :class:`lsms.Controller`, or any callable
``law(readings, theta_d, theta_d_dot) -> omega_c`` (rad, rad/s; ``readings`` has ``t``, ``theta``,
``omega`` and ``tension``); a ``reset()`` method, when the law has one, is called before each run.
Bad arguments raise ``ValueError`` with the twin's own message; a run the twin stops raises
``RuntimeError``.
"""

from __future__ import annotations

import json
from typing import Any, Callable, Mapping

import numpy as np

from ._lsms import (
    MAX_STEPS_PER_CALL,
    AnalyticModel,
    Controller,
    Crane,
    Readings,
    Reference,
    TwinData,
    TwinModel,
    step,
    step_n,
)
from ._lsms import fly as _fly
from ._lsms import suite_json as _suite_json
from ._lsms import montecarlo_csv as _montecarlo_csv
from ._lsms import validate_json as _validate_json
from ._lsms import mission_json as _mission_json
from ._lsms import stability_json as _stability_json

__all__ = [
    "MAX_STEPS_PER_CALL",
    "AnalyticModel",
    "Controller",
    "Crane",
    "Flight",
    "Readings",
    "Reference",
    "Report",
    "SuiteReport",
    "TwinData",
    "TwinModel",
    "fly",
    "mission",
    "montecarlo",
    "run",
    "stability",
    "Study",
    "step",
    "step_n",
    "suite",
    "validate",
]


class Report(dict):
    """A report of the twin (the JSON the CLI's ``--json`` prints), read as a dict or by attribute."""

    def __getattr__(self, name: str) -> Any:
        try:
            value = self[name]
        except KeyError:
            raise AttributeError(name) from None
        return _wrap(value)


def _wrap(value: Any) -> Any:
    if isinstance(value, dict) and not isinstance(value, Report):
        return Report(value)
    if isinstance(value, list):
        return [_wrap(v) for v in value]
    return value


TEST_KEYS = ("waist", "shoulder", "elbow", "all")


class SuiteReport(Report):
    """The suite's report (schema ``lsms.suite/1``): ``profile``, ``scenario``, and one entry per
    flown test under its key (``waist``, ``shoulder``, ``elbow``, ``all``)."""

    @property
    def tests(self) -> dict[str, Report]:
        """The flown tests by key, in the paper's order."""
        return {k: Report(self[k]) for k in TEST_KEYS if k in self}

    def table3(self) -> list[dict[str, Any]]:
        """Table III's rows: test, max and mean |e_i| (deg) for i = 0, 1, 2."""
        return [
            {"test": k, "max_deg": t["max_deg"], "mean_deg": t["mean_deg"]}
            for k, t in self.tests.items()
        ]


class Flight:
    """A flown run: ``summary`` (the ``run --json`` report) and ``ticks`` (arrays, one row per tick)."""

    def __init__(self, raw: Any) -> None:
        self.summary = Report(json.loads(raw.summary_json))
        self.ticks: Mapping[str, np.ndarray] = raw.ticks()

    @property
    def stats(self) -> Report:
        """Table III's statistics of the run: ``max_deg``, ``mean_deg``, ``std_deg``."""
        return Report({k: self.summary[k] for k in ("max_deg", "mean_deg", "std_deg")})

    def to_pandas(self):
        """The tick log as a pandas DataFrame, one column per component (``theta0`` ... ``tension1``)."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {"t": self.ticks["t"]}
        for name, a in self.ticks.items():
            if a.ndim == 2:
                for j in range(a.shape[1]):
                    cols[f"{name}{j}"] = a[:, j]
        return pd.DataFrame(cols)


def fly(law: Any = None, **spec: Any) -> Flight:
    """Fly one of the paper's tests (``test=``, default ``"shoulder"``), or a trajectory file
    (``trajectory=``, a CSV as ``lsms run --trajectory`` reads it), with ``law``.

    Keyword arguments: ``crane``, ``test`` or ``trajectory``, ``time_scale`` (a test's), ``profile`` (``"hardware"`` or
    ``"ideal"``), ``plant`` (``"twin"`` or ``"analytic"``), ``cable`` (``"wrap"`` or ``"beads"``),
    ``payload_kg``, ``gravity``, ``physics_hz``, ``estimator`` (``"none"``, ``"ukf"``,
    ``"hybrid"``), ``seed``, ``supervise`` (the fault supervisor, on the twin with wrap cables), ``force``
    (fly a loop the stability analysis finds unstable), ``record`` (a path: the run recorded for the
    Rerun viewer into that ``.rrd`` file, written whole at the end or not at all).
    """
    return Flight(_fly(law, **spec))


def run(trajectory: Any, law: Any = None, **spec: Any) -> Flight:
    """Fly a trajectory file as ``lsms run --trajectory FILE`` does (a CSV of ``t`` and
    ``theta0_deg`` ... ``theta2_deg``, optionally rates), with ``law`` (the paper's by default).
    Keyword arguments as :func:`fly`, without ``test`` and ``time_scale``; ``flight.summary`` is the
    ``run --json`` report."""
    import os

    if "test" in spec:
        raise ValueError("run flies a trajectory file; for one of the paper's tests use fly(test=...)")
    return fly(law, trajectory=os.fspath(trajectory), **spec)


def suite(law: Any = None, **spec: Any) -> SuiteReport:
    """Fly the paper's suite (Section IV) and return its report (Table III, position hold, switches,
    Theorems 1-2). Keyword arguments as :func:`fly`, with ``tests`` (a list of test names) in place
    of ``test`` and no ``seed``; with ``record``, one recording per test in the one ``.rrd``."""
    return SuiteReport(json.loads(_suite_json(law, **spec)))


def validate(**options: Any) -> Report:
    """Validate the analytic model against contact physics (``lsms validate --json``): where spreader
    contact emerged in the twin (wrap cables) against the transitions of Eq. (4)-(12), and the cable
    lengths against Tables I-II. Keyword arguments: ``crane``, ``pulley_radius`` (m; 0 gives point
    pulleys), ``ea_scale``, ``damping_scale``, ``rate_deg_s`` (the sweep's mean joint rate),
    ``payload_kg``, ``gravity``, ``physics_hz``, ``model`` (``"point"`` or ``"sheave"``)."""
    return Report(json.loads(_validate_json(**options)))


def mission(file_or_text: Any, **options: Any) -> Report:
    """Fly a pick-and-place mission (``lsms mission --json``): a path to its TOML file, or the TOML
    text itself. Keyword arguments: ``crane``, ``profile`` (``"hardware"`` or ``"ideal"``),
    ``gravity``, ``seed``, ``supervise``, ``law`` (``"paper"``, ``"l1"`` or ``"integral"``). The report gives each leg and each place
    (``placement_error_mm``, ``payload_kg``, ``payload_estimate_kg``); a mission refused before the
    flight raises ValueError."""
    import os

    text = str(file_or_text)
    if isinstance(file_or_text, os.PathLike) or (len(text) < 4096 and "\n" not in text and os.path.exists(text)):
        with open(file_or_text, encoding="utf-8") as f:
            text = f.read()
    return Report(json.loads(_mission_json(text, **options)))


def stability(law: str = "paper", **options: Any) -> Report:
    """Stability before flight (``lsms stability --json``): the linearized sampled closed loop of
    the crane and ``law`` (``"paper"``, ``"l1"`` or ``"integral"``, an augmentation's own states
    included). Keyword arguments: ``crane``, ``test`` (poses along it, ``"all"`` by default),
    ``grid`` (an N x N grid of Omega_s instead), ``poses``, ``profile``, ``model``, ``payload_kg``,
    ``gravity``. The report gives the worst pose (``worst``: its largest ``max_modulus``,
    ``growth_per_s``, the cable mode and the margins), ``unstable`` poses and ``states``."""
    return Report(json.loads(_stability_json(law, **options)))


class Study:
    """A Monte Carlo study's result: ``summary`` (its ``summary.json``: the study and the statistics
    of every column) and ``csv`` (its ``runs.csv``: one row per run)."""

    def __init__(self, csv: str, summary: str) -> None:
        self.csv = csv
        self.summary = Report(json.loads(summary))

    def to_pandas(self):
        """The runs as a pandas DataFrame, one row per run."""
        import io

        import pandas as pd

        return pd.read_csv(io.StringIO(self.csv))


def montecarlo(**options: Any) -> Study:
    """A Monte Carlo study (``lsms montecarlo``): ``runs`` runs of ``test`` on dispersed copies of
    the crane on the hardware twin. Keyword arguments: ``crane``, ``runs``, ``seed``, ``test``,
    ``time_scale``, ``dispersions`` (TOML text, as ``--dispersions`` reads from a file), ``model``,
    ``law``, ``estimator``, ``jobs`` (threads; all cores by default), ``force``. The rows depend on
    the study and each run's id only, not on ``jobs``."""
    return Study(*_montecarlo_csv(**options))


Law = Callable[[Readings, np.ndarray, np.ndarray], Any]
