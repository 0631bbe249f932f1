"""The Gymnasium environment."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from lsms.gym import CraneEnv  # noqa: E402


def test_check_env_passes():
    check_env(CraneEnv("waist", time_scale=0.5), skip_render_check=True)


def test_a_seed_makes_an_episode_deterministic():
    env = CraneEnv("shoulder", time_scale=0.5)

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        rewards = []
        for k in range(200):
            obs, r, term, trunc, _ = env.step(np.array([0.0, 20.0 * np.sin(0.05 * k), 0.0]))
            rewards.append(r)
            assert not term
        return obs, rewards

    a, b, c = episode(3), episode(3), episode(4)
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]
    # Another seed draws other sensor noise: the sensed angles differ.
    assert not np.array_equal(a[0][:3], c[0][:3])


def test_the_reward_is_the_tracking_error():
    env = CraneEnv("waist", time_scale=0.5)
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs[:3], obs[6:9], atol=1e-3)  # starts on the reference
    obs, r, *_ = env.step(np.zeros(3))
    theta_d, _ = env.reference.sample(env.reference.start_time + env.data.t)
    assert r == -np.linalg.norm(env.data.theta - np.asarray(theta_d))
    assert r <= 0.0
