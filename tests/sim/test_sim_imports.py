"""The simulator core and the scenarios import nothing heavy (no torch, gymnasium or matplotlib)."""

import subprocess
import sys

CODE = """
import sys
import crowdplan.sim, crowdplan.scenarios, crowdplan.config, crowdplan.types
heavy = sorted({m.split(".")[0] for m in sys.modules} & {"torch", "gymnasium", "matplotlib"})
print(",".join(heavy))
"""


def test_sim_and_scenarios_pull_in_no_torch_gymnasium_or_matplotlib():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, check=True, timeout=60)
    assert out.stdout.strip() == ""
