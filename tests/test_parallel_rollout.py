"""Episodes on worker processes (crowdplan.parallel_rollout)."""

import os

import pytest

from crowdplan.config import load_config
from crowdplan.errors import CrowdplanError
from crowdplan.parallel_rollout import run_chunks
from crowdplan.rollout import Case


class _DiesAtItsFirstDecision:
    """A policy whose worker process ends abruptly, as one killed for memory would."""

    name = "dies"

    def act(self, obs, rng=None):
        os._exit(3)


def test_a_worker_that_dies_is_a_one_line_error_not_a_hang():
    chunks = [[Case("train", i, 0)] for i in range(3)]
    with pytest.raises(CrowdplanError, match="a worker process died .*; rerun with --workers 1"):
        run_chunks(load_config(), _DiesAtItsFirstDecision(), chunks, 2)
