"""Time a DVL evaluation entered from Python (no thread environment variables), as a user's script would.

Run: python benchmarks/bench_library_threads.py [EPISODES]
Compare with the same count through the CLI: crowdplan evaluate --policy dvl --episodes EPISODES
"""

import sys
import time

from crowdplan.config import load_config
from crowdplan.evaluation.runner import evaluate
from crowdplan.policies.registry import make_policy

episodes = int(sys.argv[1]) if len(sys.argv) > 1 else 20
cfg = load_config()
policy = make_policy("dvl", cfg)
t0 = time.perf_counter()
result = evaluate(cfg, policy, episodes=episodes)
print(
    f"{episodes} DVL episodes from Python: {time.perf_counter() - t0:.1f} s "
    f"({result.summary['decision_time_ms']:.2f} ms per decision)"
)
