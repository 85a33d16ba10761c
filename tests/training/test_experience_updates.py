"""The numpy per-experience updates against the torch path they replace (same maths, step by step)."""

import copy

import numpy as np
import pytest
import torch

from crowdplan.config import load_config
from crowdplan.policies.attention import AttentionActorCritic
from crowdplan.policies.networks import ActorCritic
from crowdplan.training.experience_updates import ExperienceSteps, supported, update_per_experience
from crowdplan.training.losses import a2cmp_losses


def _batch(rng, n=24, d=14, n_actions=81):
    return {
        "state": rng.normal(size=(n, d)).astype(np.float32),
        "action": rng.integers(0, n_actions, size=n).astype(np.int64),
        "target": rng.normal(scale=0.5, size=n).astype(np.float32),
        "behaviour_prob": rng.uniform(0.001, 0.05, size=n).astype(np.float32),
    }


def _torch_minibatch(net, opt, batch, ac):
    """The torch path of A2CMPTrainer.optimise for update_per = "experience", verbatim in effect."""
    b = {k: torch.from_numpy(v) for k, v in batch.items()}
    with torch.no_grad():
        adv = b["target"] - net(b["state"])[1]
    stats = (float(adv.mean()), float(adv.std()))
    ratio = ac.policy_loss == "ratio"
    for i in range(len(adv)):
        c = slice(i, i + 1)
        logits, values = net(b["state"][c])
        losses = a2cmp_losses(
            logits,
            values,
            b["action"][c],
            b["target"][c],
            ac.entropy_coef,
            ac.critic_coef,
            behaviour_probs=b["behaviour_prob"][c] if ratio else None,
            ratio_clip=ac.ratio_clip,
            normalize_advantage=ac.normalize_advantage,
            advantage_stats=stats,
        )
        opt.zero_grad()
        losses["total"].backward()
        opt.step()
    return {f"losses/{k}": float(v.item()) for k, v in losses.items()}


def _pair(optimizer, lr, seed=0, d=14):
    torch.manual_seed(seed)
    net = ActorCritic(d)
    twin = copy.deepcopy(net)
    make = {
        "adam": lambda m: torch.optim.Adam(m.parameters(), lr=lr),
        "sgd": lambda m: torch.optim.SGD(m.parameters(), lr=lr, momentum=0.9),
    }[optimizer]
    return net, make(net), twin, make(twin)


SETTINGS = {
    # the paper preset: log loss, beta = 0.01, raw advantages, Table 2's step
    "paper": ("adam", ["a2cmp.lr=0.001", "a2cmp.entropy_coef=0.01", "a2cmp.policy_loss=log",
                       "a2cmp.normalize_advantage=false"]),
    "ratio_normalised": ("adam", ["a2cmp.lr=0.0001", "a2cmp.policy_loss=ratio", "a2cmp.normalize_advantage=true",
                                  "a2cmp.ratio_clip=1.05", "a2cmp.entropy_coef=0.05"]),
    "sgd": ("sgd", ["a2cmp.lr=0.001", "a2cmp.entropy_coef=0.01", "a2cmp.policy_loss=log"]),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(SETTINGS))
def test_numpy_steps_follow_the_torch_steps(name):
    optimizer, overrides = SETTINGS[name]
    ac = load_config(overrides=[*overrides, f"a2cmp.rl_optimizer={optimizer}"]).a2cmp
    net, opt, twin, twin_opt = _pair(optimizer, ac.lr)
    rng = np.random.default_rng(3)
    for _ in range(3):  # three minibatches: the optimiser state carries over between them
        batch = _batch(rng)
        want = _torch_minibatch(net, opt, batch, ac)
        got = update_per_experience(twin, twin_opt, batch, ac)
        assert got.keys() == want.keys()
        for k in want:
            assert got[k] == pytest.approx(want[k], rel=1e-4, abs=1e-6), k
    for p, q in zip(net.parameters(), twin.parameters(), strict=True):
        np.testing.assert_allclose(q.detach().numpy(), p.detach().numpy(), rtol=1e-4, atol=1e-6)
    # the optimiser state written back is torch's own form, so checkpoints and resume read it
    for p, q in zip(net.parameters(), twin.parameters(), strict=True):
        a, b = opt.state[p], twin_opt.state[q]
        assert a.keys() == b.keys()
        for k in a:
            assert b[k].dtype == a[k].dtype and b[k].shape == a[k].shape
            np.testing.assert_allclose(b[k].numpy(), a[k].numpy(), rtol=1e-4, atol=1e-7)
    twin_opt.load_state_dict(copy.deepcopy(twin_opt.state_dict()))  # loads as torch's own state would


def test_one_step_on_a_batch_has_torchs_gradients():
    """Every term's gradient (policy, entropy, critic) on several rows at once: plain SGD, lr = 1."""
    torch.manual_seed(1)
    net = ActorCritic(14)
    twin = copy.deepcopy(net)
    opt, twin_opt = (torch.optim.SGD(m.parameters(), lr=1.0) for m in (net, twin))
    batch = _batch(np.random.default_rng(5), n=7)
    b = {k: torch.from_numpy(v) for k, v in batch.items()}
    before = [p.detach().clone() for p in net.parameters()]
    logits, values = net(b["state"])
    losses = a2cmp_losses(logits, values, b["action"], b["target"], 0.05, 0.5, b["behaviour_prob"], 1.05, True)
    opt.zero_grad()
    losses["total"].backward()
    grads = [p.grad.clone() for p in net.parameters()]
    assert any(float(g.abs().max()) > 1e-3 for g in grads)
    steps = ExperienceSteps(twin, twin_opt)
    got = steps.step(
        batch["state"], batch["action"], batch["target"], 0.05, 0.5, batch["behaviour_prob"], 1.05, True, None
    )
    steps.write_back()
    for k, v in losses.items():
        assert got[k] == pytest.approx(float(v.detach()), rel=1e-5, abs=1e-7), k
    for p0, g, q in zip(before, grads, twin.parameters(), strict=True):
        np.testing.assert_allclose((p0 - q.detach()).numpy(), g.numpy(), rtol=1e-4, atol=1e-6)
    assert twin_opt.state_dict()["state"] == {}  # no momentum: torch keeps no buffer, nor does this


def test_forward_is_the_modules_forward():
    net = ActorCritic(9)
    x = np.random.default_rng(0).normal(size=(5, 9)).astype(np.float32)
    logits, values, _, _ = ExperienceSteps(net, torch.optim.Adam(net.parameters())).forward(x)
    with torch.no_grad():
        want_logits, want_values = net(torch.from_numpy(x))
    np.testing.assert_allclose(logits, want_logits.numpy(), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(values, want_values.numpy(), rtol=1e-5, atol=1e-6)


def test_only_the_mlp_trunk_and_plain_optimisers_take_the_numpy_path():
    net = ActorCritic(9)
    assert supported(net, torch.optim.Adam(net.parameters(), lr=1e-3))
    assert supported(net, torch.optim.SGD(net.parameters(), lr=1e-3, momentum=0.9))
    assert not supported(net, torch.optim.Adam(net.parameters(), amsgrad=True))
    assert not supported(net, torch.optim.Adam(net.parameters(), weight_decay=1e-4))
    assert not supported(net, torch.optim.SGD(net.parameters(), lr=1e-3, momentum=0.9, nesterov=True))
    assert not supported(net, torch.optim.RMSprop(net.parameters()))
    assert not supported(net, torch.optim.Adam(ActorCritic(9).parameters()))  # another network's parameters
    att = AttentionActorCritic(81, (128, 256))
    assert not supported(att, torch.optim.Adam(att.parameters()))
