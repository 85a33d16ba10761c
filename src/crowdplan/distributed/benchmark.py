"""``crowdplan benchmark [--workers N]``: the suite's cells in this process, or as Ray tasks N at a time.

A cell's row depends only on the cell, its test cases and the policy (a greedy policy
draws nothing from the policy generator), so the rows are those of one process running
the cells in order; only the seconds differ. Each task builds its own policy from a
:class:`~crowdplan.evaluation.shards.PolicySpec`, as sharded evaluation does.
"""

from __future__ import annotations

from crowdplan.config import Config
from crowdplan.distributed.ray_env import limit_threads, ray_session
from crowdplan.evaluation.benchmark import collect, run_benchmark, run_cell
from crowdplan.evaluation.shards import PolicySpec


def _cell(base: Config, spec: PolicySpec, cell: str, episodes: int, batch_size: int) -> dict:
    limit_threads()
    return run_cell(base, spec.build, cell, episodes, batch_size)


def benchmark_cells(base: Config, spec: PolicySpec, cells: list[str], episodes: int, batch_size: int, workers: int):
    """The results of ``cells``: in this process for one worker, else as Ray tasks on ``workers`` CPUs,
    rows in the suite's order either way."""
    if workers == 1:
        return run_benchmark(base, spec.build, cells, episodes, batch_size)
    spec.build(base)  # here first: a wrong policy or model is a one-line error before any task starts
    spec = spec.portable()  # tasks need not share this working directory
    with ray_session(num_cpus=min(workers, len(cells))) as ray:
        remote = ray.remote(_cell).options(num_cpus=1)
        rows = ray.get([remote.remote(base, spec, c, episodes, batch_size) for c in cells])
    return collect(base, dict(zip(cells, rows, strict=True)), episodes)
