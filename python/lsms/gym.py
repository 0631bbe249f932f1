"""A Gymnasium environment of the LSMS twin tracking one of the paper's tests.

``CraneEnv`` flies the twin at the control rate:

* action: the motor speed commands omega_c = (omega_0, omega_A, omega_B) in rad/s, within the motors'
  top speeds from the URDF;
* observation: what the crane senses and what it is asked to do, ``[theta_sensed (3), omega (3),
  theta_d (3), theta_d_dot (3)]`` (rad, rad/s);
* reward: minus the tracking error, ``-|theta - theta_d|`` (rad, the true angles);
* the episode is truncated at the test's end, and terminated (with reward -pi) if the twin stops (a
  non-finite state).

A seed given to ``reset`` seeds the twin's sensor noise and motor speed errors: the same seed gives
the same episode for the same actions.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from . import Crane, Reference, TwinModel, step_n


class CraneEnv(gym.Env):
    """The twin tracking test ``test`` (``waist``, ``shoulder``, ``elbow``, ``all``) on ``profile``."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        test: str = "shoulder",
        *,
        profile: str = "hardware",
        crane: Crane | None = None,
        time_scale: float = 1.0,
        control_hz: float = 400.0,
        payload_kg: float = 35.0,
        gravity: float = 1.62,
    ) -> None:
        if not (np.isfinite(control_hz) and control_hz > 0):
            raise ValueError(f"control_hz = {control_hz}: must be finite and positive")
        self.crane = crane if crane is not None else Crane.load()
        self.reference = Reference(test, crane=self.crane, time_scale=time_scale)
        self._spec = dict(profile=profile, payload_kg=payload_kg, gravity=gravity)
        self._seed = 0
        self.model = self._model(0)
        steps = round(1.0 / (control_hz * self.model.dt))
        if steps < 1:
            raise ValueError(
                f"control_hz = {control_hz}: faster than the physics rate {1.0 / self.model.dt} Hz"
            )
        self.steps_per_action = steps
        top = np.asarray(self.crane.motor_max_speeds, dtype=np.float64)
        self.action_space = gym.spaces.Box(-top, top, dtype=np.float64)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(12,), dtype=np.float64)
        self.data = self.model.make_data()

    def _model(self, seed: int) -> TwinModel:
        theta0, _ = self.reference.sample(self.reference.start_time)
        return TwinModel(self.crane, initial_theta=theta0, seed=seed, **self._spec)

    def _time(self) -> float:
        return self.reference.start_time + self.data.t

    def _obs(self) -> np.ndarray:
        theta_d, theta_d_dot = self.reference.sample(self._time())
        return np.concatenate(
            [self.data.theta_sensed, self.data.omega, np.asarray(theta_d), np.asarray(theta_d_dot)]
        )

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None and seed != self._seed:
            self._seed = int(seed)
            self.model = self._model(self._seed)
        self.data = self.model.make_data()
        return self._obs(), {"t": self._time()}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        omega_c = np.clip(
            np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high
        )
        try:
            step_n(self.model, self.data, omega_c, self.steps_per_action)
        except RuntimeError as e:
            # The worst tracking error a joint can have: the episode ends there.
            return self._obs(), -np.pi, True, False, {"t": self._time(), "error": str(e)}
        t = self._time()
        theta_d, _ = self.reference.sample(t)
        reward = -float(np.linalg.norm(self.data.theta - np.asarray(theta_d)))
        truncated = t >= self.reference.end_time
        return self._obs(), reward, False, truncated, {"t": t}
