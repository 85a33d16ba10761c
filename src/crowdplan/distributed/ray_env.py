"""Starting and stopping Ray, thread limits inside tasks, and the provenance every task records."""

from __future__ import annotations

import logging
import os
import platform
import socket
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path
from types import ModuleType

from crowdplan.errors import CrowdplanError

THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


class RayMissingError(CrowdplanError):
    """Ray is needed but not installed."""


def import_ray() -> ModuleType:
    """The ``ray`` module, or a one-line error that names the extra to install."""
    try:
        import ray
    except ImportError:
        raise RayMissingError(
            "this command runs on Ray, which is not installed; pip install 'crowdplan[ray]' (or use --serial)"
        ) from None
    return ray


@contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[ModuleType]:
    """Ray connected for the duration: a cluster at ``address``, else a local instance of ``num_cpus`` CPUs.

    Without ``address`` the cluster named by ``RAY_ADDRESS`` is used, as Ray itself would;
    with neither, a new local instance starts even when a ``ray start`` cluster runs on this
    machine (plain ``ray.init()`` would join that cluster and then refuse ``num_cpus``).
    An instance that is already running in this process (a test fixture, a notebook) is used
    as it is and left running.
    """
    ray = import_ray()
    if ray.is_initialized():
        yield ray
        return
    # Set before a worker imports numpy: one BLAS/OpenMP thread per one-CPU task.
    env = {"runtime_env": {"env_vars": dict.fromkeys(THREAD_VARS, "1")}, "logging_level": logging.WARNING}
    address = address or os.environ.get("RAY_ADDRESS") or None
    if address:
        check_reachable(address)
        ray.init(address=address, log_to_driver=False, **env)
    else:
        cpus = num_cpus or os.cpu_count() or 1
        ray.init(address="local", num_cpus=cpus, include_dashboard=False, log_to_driver=False, **env)
    try:
        yield ray
    finally:
        ray.shutdown()


def check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """A ``host:port`` head that does not answer is a one-line error (``ray.init`` would retry for minutes)."""
    host, sep, port = address.rpartition(":")
    if not sep or address == "auto" or "://" in address:
        return  # "auto" reads the local cluster's address; ray:// has its own timeout
    if not port.isdigit():
        raise CrowdplanError(f"--address {address!r} is not of the form HOST:PORT, auto or ray://HOST:PORT")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as err:
        raise CrowdplanError(
            f"no Ray head answers at {address!r} ({err.strerror or err}); start one with `ray start --head` "
            "or check --address"
        ) from None


def limit_threads() -> None:
    """Inside a task: one BLAS, OpenMP and torch thread, whatever the worker inherited."""
    for var in THREAD_VARS:
        os.environ[var] = "1"
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    import torch

    torch.set_num_threads(1)


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


def git_commit() -> str | None:
    """The commit of the crowdplan source tree when it is a git checkout, else None."""
    src = Path(__file__).resolve().parents[3]
    if not (src / ".git").exists():
        return None
    try:
        out = subprocess.run(
            ["git", "-C", str(src), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def ray_node_id() -> str | None:
    """The Ray node this process runs on, or None outside Ray (a serial sweep)."""
    ray = sys.modules.get("ray")
    if ray is None or not ray.is_initialized():
        return None
    return ray.get_runtime_context().get_node_id()


def provenance() -> dict:
    """Versions, commit and host of the process that calls it."""
    import crowdplan

    return {
        "crowdplan": crowdplan.__version__,
        "git_commit": git_commit(),
        "python": platform.python_version(),
        **{name: _version(name) for name in ("torch", "numpy", "pyrvo", "ray")},
        "host": socket.gethostname(),
        "ray_node": ray_node_id(),
    }
