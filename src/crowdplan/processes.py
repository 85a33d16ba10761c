"""Process lifecycle helpers: a child that must not outlive its parent."""

from __future__ import annotations

import os
import signal
import sys
import time


def die_with_parent(parent_pid: int, poll_s: float = 0.5) -> None:
    """End this process as soon as ``parent_pid`` is gone, however it went (SIGTERM, SIGKILL, crash).

    Linux: the kernel sends SIGTERM at the parent's death (``PR_SET_PDEATHSIG``). Everywhere,
    a daemon thread also polls the parent pid, which changes when the parent dies (the
    child is re-parented), in case the signal is unavailable or the parent died first.
    """
    import threading

    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()
