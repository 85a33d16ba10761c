"""What DVL's replay memory learns from epsilon-random steps (dvl.exploratory_target)."""

import numpy as np
import pytest

from crowdplan.config.loader import load_config
from crowdplan.training.dvl import exploratory_targets, truncated_returns


def _episode():
    # 4 steps ending at the goal; step 1 was epsilon-random.
    tr = {
        "state": np.arange(8, dtype=np.float32).reshape(4, 2),
        "next_state": np.arange(8, 16, dtype=np.float32).reshape(4, 2),
        "action": np.array([3, 7, 3, 3]),
        "reward": np.array([0.0, -0.01, 0.0, 1.0], dtype=np.float32),
        "done": np.array([0, 0, 0, 1], dtype=np.float32),
        "discount": np.full(4, 0.9, dtype=np.float32),
    }
    q = np.zeros((4, 81))
    q[:, 5] = [0.3, 0.5, 0.7, 0.9]  # greedy lookahead value of each state
    extras = {"explored": np.array([False, True, False, False]), "action_values": q}
    return tr, extras


def _dvl(target: str):
    return load_config(overrides=[f"dvl.exploratory_target={target}"]).dvl


def test_observed_targets_are_algorithm_1():
    tr, extras = _episode()
    out = exploratory_targets(tr, extras, _dvl("observed"))
    for k in tr:
        np.testing.assert_array_equal(out[k], tr[k])


def test_greedy_target_replaces_only_the_random_step_with_its_lookahead_value():
    tr, extras = _episode()
    out = exploratory_targets(tr, extras, _dvl("greedy"))
    np.testing.assert_allclose(out["reward"], [0.0, 0.5, 0.0, 1.0])
    np.testing.assert_array_equal(out["done"], [0, 1, 0, 1])  # y = stored value at the random step
    assert tr["reward"][1] == pytest.approx(-0.01)  # the caller's arrays are not modified


def test_truncated_returns_follow_greedy_segments_and_bootstrap_at_the_random_step():
    tr, extras = _episode()
    out = exploratory_targets(tr, extras, _dvl("truncated"))
    # t=3: 1; t=2: 0 + 0.9 * 1; t=1 (random): its greedy value 0.5; t=0: 0 + 0.9 * 0.5
    np.testing.assert_allclose(out["reward"], [0.45, 0.5, 0.9, 1.0], rtol=1e-6)
    np.testing.assert_array_equal(out["done"], 1.0)


def test_drop_keeps_only_greedy_steps():
    tr, extras = _episode()
    out = exploratory_targets(tr, extras, _dvl("drop"))
    np.testing.assert_array_equal(out["action"], [3, 3, 3])


def test_truncated_returns_refuse_an_episode_that_did_not_end():
    with pytest.raises(ValueError, match="ends at the goal"):
        truncated_returns(np.zeros(2), np.ones(2), np.zeros(2, bool), np.zeros(2), terminal=False)


def test_unknown_exploratory_target_is_a_config_error():
    from crowdplan.config.loader import ConfigError

    with pytest.raises(ConfigError, match="exploratory_target.*not one of"):
        load_config(overrides=["dvl.exploratory_target=optimistic"])
