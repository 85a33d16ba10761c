import numpy as np

from crowdplan.training.memory import ReplayMemory


def make(cap=5):
    return ReplayMemory(cap, {"x": ((2,), "float32"), "a": ((), "int64")})


def test_ring_buffer_overwrites_oldest_and_keeps_order():
    m = make()
    m.push(x=np.arange(8, dtype=np.float32).reshape(4, 2), a=np.arange(4))
    m.push(x=np.arange(8, 14, dtype=np.float32).reshape(3, 2), a=np.arange(4, 7))
    assert len(m) == 5
    np.testing.assert_array_equal(m.state_arrays()["a"], [2, 3, 4, 5, 6])


def test_round_trip_through_state_arrays():
    m = make()
    m.push(x=np.ones((7, 2), dtype=np.float32), a=np.arange(7))
    m2 = make()
    m2.load_arrays(m.state_arrays())
    rng1, rng2 = np.random.default_rng(3), np.random.default_rng(3)
    np.testing.assert_array_equal(m.sample(rng1, 10)["a"], m2.sample(rng2, 10)["a"])


def test_sample_draws_only_filled_rows():
    m = make(100)
    m.push(x=np.zeros((3, 2), dtype=np.float32), a=np.array([7, 8, 9]))
    assert set(m.sample(np.random.default_rng(0), 200)["a"]) <= {7, 8, 9}
