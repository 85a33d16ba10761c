"""A tiny two-seed sweep run one task after another in this process: the reference every other way must equal."""

import pytest

from crowdplan.distributed.spec import load_sweep
from crowdplan.distributed.sweep import run_sweep

from .helpers import write_spec


@pytest.fixture(scope="session")
def serial_sweep(tmp_path_factory):
    """(sweep file, sweep folder) of TINY run with --serial."""
    base = tmp_path_factory.mktemp("serial")
    spec_file = write_spec(base)
    run_sweep(load_sweep(spec_file), base / "out", serial=True)
    return spec_file, base / "out"
