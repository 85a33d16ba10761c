"""Connecting to Ray (crowdplan.distributed.ray_env): which instance a sweep runs on."""

from crowdplan.distributed import ray_env
from crowdplan.distributed.ray_env import ray_session


class _FakeRay:
    """Records ray.init's arguments instead of starting anything."""

    def __init__(self) -> None:
        self.calls: list[dict] = []
        self.up = False

    def is_initialized(self) -> bool:
        return self.up

    def init(self, **kwargs) -> None:
        self.calls.append(kwargs)
        self.up = True

    def shutdown(self) -> None:
        self.up = False


def test_no_address_starts_a_new_local_instance_and_ray_address_names_a_cluster(monkeypatch):
    fake, checked = _FakeRay(), []
    monkeypatch.setattr(ray_env, "import_ray", lambda: fake)
    monkeypatch.setattr(ray_env, "check_reachable", checked.append)
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    with ray_session(num_cpus=3):
        assert fake.up
    assert not fake.up
    # "local": a new instance even when a `ray start` cluster runs here (plain init would join it)
    assert fake.calls[-1]["address"] == "local" and fake.calls[-1]["num_cpus"] == 3
    monkeypatch.setenv("RAY_ADDRESS", "10.0.0.5:6379")
    with ray_session(num_cpus=3):
        pass
    assert fake.calls[-1]["address"] == "10.0.0.5:6379" and "num_cpus" not in fake.calls[-1]
    with ray_session("10.0.0.7:6379", num_cpus=3):  # --address wins over the environment
        pass
    assert fake.calls[-1]["address"] == "10.0.0.7:6379"
    assert checked == ["10.0.0.5:6379", "10.0.0.7:6379"]
