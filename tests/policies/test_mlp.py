import numpy as np
import torch

from crowdplan.policies.mlp import MLP


def test_numpy_sgd_matches_torch_sgd_with_momentum():
    rng = np.random.default_rng(0)
    m = MLP(7, (11, 5), rng)
    layers = [torch.nn.Linear(7, 11), torch.nn.ReLU(), torch.nn.Linear(11, 5), torch.nn.ReLU(), torch.nn.Linear(5, 1)]
    net = torch.nn.Sequential(*layers)
    with torch.no_grad():
        for i, j in enumerate((0, 2, 4)):
            net[j].weight.copy_(torch.from_numpy(m.weights[i].T))
            net[j].bias.copy_(torch.from_numpy(m.biases[i]))
    opt = torch.optim.SGD(net.parameters(), lr=0.05, momentum=0.9)
    x = rng.normal(size=(16, 7)).astype(np.float32)
    y = rng.normal(size=16).astype(np.float32)
    for _ in range(4):
        ours = m.sgd_mse_step(x, y, 0.05, 0.9)
        out = net(torch.from_numpy(x)).squeeze(-1)
        loss = ((out - torch.from_numpy(y)) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        assert abs(ours - loss.item()) < 1e-5
    np.testing.assert_allclose(m(x), net(torch.from_numpy(x)).squeeze(-1).detach().numpy(), atol=1e-5)


def test_state_round_trip_and_shape_check():
    m = MLP(4, (3,), np.random.default_rng(1))
    m2 = MLP(4, (3,), np.random.default_rng(2))
    m2.load_state_dict(m.state_dict())
    x = np.ones((2, 4), dtype=np.float32)
    np.testing.assert_array_equal(m(x), m2(x))
    bad = MLP(5, (3,), np.random.default_rng(0))
    try:
        bad.load_state_dict(m.state_dict())
    except KeyError:
        pass
    else:
        raise AssertionError("shape mismatch accepted")
