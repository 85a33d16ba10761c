"""One BLAS/OpenMP/torch thread while crowdplan computes, however it is entered.

Why: crowdplan's matrices are tiny (81 candidate states x a few hundred units),
so extra BLAS or torch threads only add start-up and contention; on a busy
machine a DVL evaluation from Python ran 15-30x slower than the same one from
the CLI, which sets ``OPENBLAS_NUM_THREADS=1`` before numpy loads. Environment
variables cannot help once numpy is imported, so the library entry points limit
the already-loaded thread pools at run time, for the duration of the call only.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager


@contextmanager
def single_threaded() -> Iterator[None]:
    """Limit BLAS/OpenMP pools (threadpoolctl) and torch's intra-op pool to one thread; restore them after."""
    from threadpoolctl import threadpool_limits

    torch = sys.modules.get("torch")  # only if loaded: the simulator never imports torch
    before = torch.get_num_threads() if torch is not None else None
    with threadpool_limits(limits=1):
        if torch is not None:
            torch.set_num_threads(1)
        try:
            yield
        finally:
            if torch is not None and before is not None:
                torch.set_num_threads(before)
