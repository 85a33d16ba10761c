"""A sweep on a simulated two-node cluster (ray.cluster_utils.Cluster) gives the serial run's weights and tables."""

import json

import pytest

from crowdplan.distributed.spec import load_sweep
from crowdplan.distributed.sweep import run_sweep

from .helpers import assert_same_checkpoints, assert_same_results

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def two_node_cluster():
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    cluster.add_node(num_cpus=1)
    ray.init(address=cluster.address, log_to_driver=False, logging_level="WARNING")
    yield cluster
    ray.shutdown()
    cluster.shutdown()


@pytest.mark.slow
def test_two_node_cluster_gives_the_serial_results(two_node_cluster, serial_sweep, tmp_path):
    spec_file, serial_out = serial_sweep
    out = tmp_path / "cluster"
    run_sweep(load_sweep(spec_file), out)
    assert len(ray.nodes()) == 2
    assert_same_checkpoints(serial_out, out)
    assert_same_results(serial_out, out)
    state = json.loads((out / "sweep.json").read_text())
    assert all(t["status"] == "done" for t in state["tasks"].values())
    ran_on = {t["provenance"]["ray_node"] for t in state["tasks"].values()}
    assert ran_on == {n["NodeID"] for n in ray.nodes()}  # both nodes' workers took tasks
