"""Freed memory stays in the process: a loop of same-sized arrays stops faulting in fresh pages."""

import subprocess
import sys

import pytest

from crowdplan import allocator

LOOP = """
import resource, sys
import numpy as np
from crowdplan import allocator
kept = allocator.keep_freed_memory() if sys.argv[1] == "keep" else None
def step():  # a training step's shape: a few arrays of several hundred kB, freed together
    a = np.ones((810, 150), np.float32); b = a @ np.ones((150, 200), np.float32); c = b * 2.0
    return float(c[0, 0])
step()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(50):
    step()
print(kept, (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 50)
"""


def _faults_per_step(mode: str) -> tuple[str, float]:
    out = subprocess.run([sys.executable, "-c", LOOP, mode], capture_output=True, text=True, check=True)
    kept, faults = out.stdout.split()
    return kept, float(faults)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_kept_memory_is_reused_without_page_faults():
    kept, faults = _faults_per_step("keep")
    assert kept == "True"
    assert faults < 5  # the 1.6 MB a step comes from pages the process already has
    assert allocator.keep_freed_memory() is True  # idempotent in this process too
    plain, faults = _faults_per_step("plain")
    assert plain == "None" and faults > 100  # glibc's defaults: each step maps fresh pages
