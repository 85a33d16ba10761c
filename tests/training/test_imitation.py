"""Demonstrations and their arrays (crowdplan.training.imitation)."""

import numpy as np

from crowdplan.config import load_config
from crowdplan.policies.loading import load_policy
from crowdplan.training.common import stream_seed
from crowdplan.training.imitation import collect_demonstrations, demonstration_arrays


def _encode(robot, humans):
    return np.concatenate([robot, humans.reshape(len(humans), -1)], axis=1)


def test_the_regret_reuses_the_values_the_teacher_acted_on():
    cfg = load_config()
    teacher = load_policy("dvl").in_frame("goal")
    recs = collect_demonstrations(cfg, teacher, 4, stream_seed(0, "dvl_demos"), np.random.default_rng(0))
    calls = []

    def recompute(obs):
        calls.append(len(obs.robot))
        return teacher.action_values(obs)

    data = demonstration_arrays(recs, _encode, cfg, action_values=recompute)
    assert not calls  # every record carries the Q its decisions were made on
    regret = data["regret"]
    assert regret.shape == (len(data["state"]), 81) and regret.min() == 0.0
    # the demonstrated action is the argmax of that Q, so its regret is exactly zero
    assert np.all(regret[np.arange(len(regret)), data["action"]] == 0.0)
    for r in recs:  # a record without them (another kind of teacher) gets them computed: the same values
        r.extras.clear()
    again = demonstration_arrays(recs, _encode, cfg, action_values=recompute)
    assert sum(calls) == len(data["state"])
    np.testing.assert_allclose(again["regret"], regret, atol=1e-6)
    for k in ("state", "action", "value"):
        np.testing.assert_array_equal(again[k], data[k])


def test_demonstrations_are_the_same_records_on_several_processes():
    cfg = load_config()
    teacher = load_policy("dvl").in_frame("goal")
    seed = stream_seed(1, "dvl_demos")
    one = collect_demonstrations(cfg, teacher, 7, seed, np.random.default_rng(0), batch_size=3)
    two = collect_demonstrations(cfg, teacher, 7, seed, np.random.default_rng(0), batch_size=3, workers=2)
    assert len(one) == len(two) > 0
    for a, b in zip(one, two, strict=True):
        assert (a.case, a.outcome, a.steps) == (b.case, b.outcome, b.steps)
        for field in ("robot", "humans", "velocities", "rewards"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
        np.testing.assert_array_equal(a.extras["action_values"], b.extras["action_values"])
