"""The discrete action set: 81 distinct velocities, exact speeds and headings, bad indices rejected."""

import math

import numpy as np
import pytest

from crowdplan.config import ActionConfig
from crowdplan.envs.actions import ActionSet
from crowdplan.sim.world import ActionError


def test_81_distinct_velocities_with_stop_first():
    actions = ActionSet()
    assert actions.n == 81
    unit = actions.unit_velocities
    assert unit.shape == (81, 2)
    assert len({tuple(np.round(v, 12)) for v in unit}) == 81
    np.testing.assert_array_equal(unit[0], [0.0, 0.0])
    np.testing.assert_array_equal(actions.to_velocity(0, 1.3), [0.0, 0.0])
    with pytest.raises(ValueError):
        unit[1, 0] = 5.0  # read-only: the mapping lives in one place


def test_linear_speeds_are_i_over_5_v_pref_on_16_headings():
    actions = ActionSet()
    v_pref = 1.3
    for h in range(16):
        for s in range(5):
            vel = actions.to_velocity(1 + h * 5 + s, v_pref)
            assert np.hypot(*vel) == pytest.approx((s + 1) / 5 * v_pref, abs=1e-12)
            heading = h * 2 * math.pi / 16
            np.testing.assert_allclose(
                vel, [(s + 1) / 5 * v_pref * math.cos(heading), (s + 1) / 5 * v_pref * math.sin(heading)], atol=1e-12
            )
    np.testing.assert_allclose(actions.speed_fractions, [0.2, 0.4, 0.6, 0.8, 1.0])
    np.testing.assert_allclose(actions.headings, np.arange(16) * math.pi / 8)
    np.testing.assert_allclose(actions.to_velocity(5, 1.0), [1.0, 0.0], atol=1e-15)  # full speed east
    np.testing.assert_allclose(actions.to_velocity(1 + 4 * 5 + 4, 1.0), [0.0, 1.0], atol=1e-15)  # full speed north


def test_exponential_spacing_is_crowdnavs():
    actions = ActionSet(ActionConfig(speed_spacing="exponential"))
    expected = [(math.exp((i + 1) / 5) - 1) / (math.e - 1) for i in range(5)]
    np.testing.assert_allclose(actions.speed_fractions, expected, rtol=1e-12)
    assert actions.speed_fractions[-1] == pytest.approx(1.0)
    speeds = np.hypot(*actions.velocities(2.0)[1:6].T)
    np.testing.assert_allclose(speeds, 2.0 * np.array(expected), rtol=1e-12)
    assert actions.n == 81


def test_other_sizes():
    actions = ActionSet(ActionConfig(n_headings=8, n_speeds=3))
    assert actions.n == 25
    np.testing.assert_allclose(np.hypot(*actions.unit_velocities[1:4].T), [1 / 3, 2 / 3, 1.0])


def test_batched_lookup_and_per_episode_v_pref():
    actions = ActionSet()
    vel = actions.to_velocity(np.array([0, 5, 25]), np.array([1.0, 2.0, 0.5]))
    np.testing.assert_allclose(vel, [[0.0, 0.0], [2.0, 0.0], [0.0, 0.5]], atol=1e-15)
    assert actions.velocities(np.array([1.0, 2.0])).shape == (2, 81, 2)
    np.testing.assert_allclose(actions.velocities(2.0), 2.0 * actions.unit_velocities)
    np.testing.assert_array_equal(actions.to_velocity(np.float64(5.0)), actions.to_velocity(5))  # integral float


@pytest.mark.parametrize("bad", [81, -1, 1000, np.array([3, 81])])
def test_indices_outside_the_set_are_rejected(bad):
    with pytest.raises(ActionError, match=r"outside the action set \[0, 80\]"):
        ActionSet().to_velocity(bad)


@pytest.mark.parametrize("bad", [np.nan, np.inf, 2.5, "3", None, np.array([1.0, np.nan])])
def test_non_integer_indices_are_rejected(bad):
    with pytest.raises(ActionError, match="is not an integer index into the 81-action set") as err:
        ActionSet().to_velocity(bad)
    assert "\n" not in str(err.value)


def test_nearest_maps_each_action_velocity_to_its_index_and_rounds_others():
    actions = ActionSet()
    idx = np.arange(actions.n)
    np.testing.assert_array_equal(actions.nearest(actions.to_velocity(idx, 2.0), 2.0), idx)
    assert actions.nearest(np.array([0.03, -0.02])) == 0  # almost still: stop
    assert actions.nearest(np.array([0.97, 0.05])) == 1 + 4  # nearly full speed east


def test_unicycle_set_is_turns_from_the_heading():
    from crowdplan.config import SimConfig

    actions = ActionSet(ActionConfig(), SimConfig(kinematics="unicycle"))
    assert actions.relative and actions.kinematics == "unicycle" and actions.n == 81
    np.testing.assert_allclose(actions.headings, np.linspace(-math.pi / 4, math.pi / 4, 16))  # CrowdNav's set
    theta = np.array([math.pi / 2])
    # heading index 15 is the largest left turn: from north, north-west
    vel = actions.world_velocity(np.array([1 + 15 * 5 + 4]), np.array([1.0]), theta)
    np.testing.assert_allclose(vel, [[-math.sqrt(0.5), math.sqrt(0.5)]], atol=1e-12)
    np.testing.assert_allclose(actions.frame_angle(theta, other=3.0), theta)
    holo = ActionSet()
    assert not holo.relative and holo.kinematics == "holonomic"
    np.testing.assert_allclose(holo.frame_angle(theta, other=0.5), [0.5])
