"""Every reward case of paper Eq. 20, both discomfort forms on hand-computed numbers, and precedence."""

import numpy as np
import pytest

from crowdplan.config import RewardConfig
from crowdplan.envs.rewards import TERMS, reward_terms, step_discount, total_reward

DT, DISCOMFORT = 0.25, 0.2
CADRL = RewardConfig(discomfort_form="cadrl")


def rewards(cfg, d, collision=False, reached=False, timeout=False):
    terms = reward_terms(
        cfg, np.array([d]), np.array([collision]), np.array([reached]), np.array([timeout]), DISCOMFORT, DT
    )
    assert set(terms) == set(TERMS)
    return {k: float(v[0]) for k, v in terms.items()}, float(total_reward(terms)[0])


@pytest.mark.parametrize("form", ["cadrl", "crowdnav", "none"])
def test_collision_is_minus_quarter(form):
    terms, total = rewards(RewardConfig(discomfort_form=form), -0.1, collision=True)
    assert total == -0.25 and terms["collision"] == -0.25 and terms["discomfort"] == 0.0


def test_default_discomfort_form_is_crowdnavs():
    assert RewardConfig().discomfort_form == "crowdnav"
    assert rewards(RewardConfig(), 0.1)[1] == pytest.approx((0.1 - 0.2) * 0.5 * DT)


def test_goal_is_plus_one():
    terms, total = rewards(RewardConfig(), 0.5, reached=True)
    assert total == 1.0 and terms["success"] == 1.0


@pytest.mark.parametrize(("d", "expected"), [(0.1, -0.05), (0.0, -0.1), (0.15, -0.025), (0.199, -0.0005)])
def test_cadrl_discomfort_is_minus_0_1_plus_half_d(d, expected):
    terms, total = rewards(RewardConfig(discomfort_form="cadrl"), d)
    assert total == pytest.approx(expected, abs=1e-15) and terms["discomfort"] == total


@pytest.mark.parametrize(("d", "expected"), [(0.1, -0.0125), (0.0, -0.025), (0.15, -0.00625)])
def test_crowdnav_discomfort_is_d_minus_0_2_times_half_dt(d, expected):
    terms, total = rewards(RewardConfig(discomfort_form="crowdnav"), d)
    assert total == pytest.approx(expected, abs=1e-15)  # (d - 0.2) * 0.5 * 0.25


@pytest.mark.parametrize("form", ["cadrl", "crowdnav"])
def test_discomfort_penalty_shrinks_as_the_gap_grows(form):
    d = np.linspace(0.0, 0.199, 20)
    terms = reward_terms(
        RewardConfig(discomfort_form=form),
        d,
        np.zeros(20, bool),
        np.zeros(20, bool),
        np.zeros(20, bool),
        DISCOMFORT,
        DT,
    )
    r = total_reward(terms)
    assert np.all(r < 0) and np.all(np.diff(r) > 0)  # the paper's printed "-0.1 - d/2" would fall instead


def test_no_discomfort_form_gives_nothing_when_close():
    assert rewards(RewardConfig(discomfort_form="none"), 0.05)[1] == 0.0


@pytest.mark.parametrize("d", [0.2, 0.5, np.inf])
def test_nothing_otherwise(d):
    terms, total = rewards(RewardConfig(), d)
    assert total == 0.0 and all(v == 0.0 for v in terms.values())


def test_timeout_adds_the_timeout_term_default_zero():
    assert rewards(RewardConfig(), 1.0, timeout=True)[1] == 0.0
    terms, total = rewards(RewardConfig(timeout=-0.3), 1.0, timeout=True)
    assert total == -0.3 and terms["timeout"] == -0.3
    # A timeout step that is also uncomfortable pays both.
    assert rewards(RewardConfig(timeout=-0.3, discomfort_form="cadrl"), 0.1, timeout=True)[1] == pytest.approx(-0.35)
    assert rewards(RewardConfig(timeout=-0.3), 0.1, timeout=True)[1] == pytest.approx(-0.3 - 0.0125)


@pytest.mark.parametrize("cfg", [CADRL, RewardConfig()], ids=["cadrl", "crowdnav"])
def test_precedence_collision_then_goal_then_discomfort(cfg):
    terms, total = rewards(cfg, -0.05, collision=True, reached=True)
    assert total == -0.25 and terms["success"] == 0.0  # a collision on the goal is a collision
    terms, total = rewards(cfg, 0.1, reached=True)
    assert total == 1.0 and terms["discomfort"] == 0.0  # reaching the goal while close is a success


def test_each_term_is_configurable():
    cfg = RewardConfig(collision=-1.0, success=2.0)
    assert rewards(cfg, -0.1, collision=True)[1] == -1.0
    assert rewards(cfg, 0.5, reached=True)[1] == 2.0


def test_vectorised_over_a_batch():
    terms = reward_terms(
        CADRL,
        np.array([-0.1, 0.5, 0.1, 1.0]),
        np.array([True, False, False, False]),
        np.array([False, True, False, False]),
        np.array([False, False, False, True]),
        DISCOMFORT,
        DT,
    )
    np.testing.assert_allclose(total_reward(terms), [-0.25, 1.0, -0.05, 0.0])


def test_step_discount_is_gamma_to_the_dt_v_pref():
    assert step_discount(RewardConfig(discount=0.9), 0.25, 1.0) == pytest.approx(0.9**0.25)
    np.testing.assert_allclose(
        step_discount(RewardConfig(discount=0.9), 0.25, np.array([1.0, 2.0])), [0.9**0.25, 0.9**0.5]
    )
