"""A resumed run trained on to more RL episodes than it was started with (``train --resume R --rl-episodes N``).

Why: a schedule that was still improving at its end (validation rising) is worth
continuing rather than retraining. Nothing in either trainer reads ``rl_episodes``
before the end (DVL's exploration follows ``epsilon_decay_episodes``), so the
continued run is the run the longer schedule makes from the start. DVL acts one
episode at a time; A2CMP acts in batches that end at ``a2cmp.sync_every_episodes``
and ``checkpoint_every``, so for A2CMP this holds when the old length is a multiple
of either, or ``act_batch`` is 1 (tested); otherwise the resume says so on stderr and
in run.json. The run's config.toml is rewritten with the new length and run.json's
``command`` gains the resume, so the folder says how it was made.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

from crowdplan.config import Config, ConfigError, apply_overrides, config_from_dict, config_to_dict
from crowdplan.config.legacy import load_stored_config
from crowdplan.config.loader import to_toml
from crowdplan.errors import CrowdplanError
from crowdplan.training.logs import write_atomic


class ScheduleError(CrowdplanError):
    """A resume asked for a schedule the run cannot take."""


def with_rl_episodes(cfg: Config, algo: str, episodes: int) -> Config:
    """``cfg`` with ``<algo>.rl_episodes = episodes`` (validated as any setting is)."""
    return config_from_dict(apply_overrides(config_to_dict(cfg), [f"{algo}.rl_episodes={episodes}"]))


def record_longer_schedule(run_dir: Path, cfg: Config, algo: str) -> None:
    """On resume: if ``cfg`` asks for more RL episodes than the run's config.toml, record it there.

    ``cfg`` may differ from the stored settings in ``rl_episodes`` only; a shorter schedule is
    refused (the run may already be past it).
    """
    try:
        stored = load_stored_config(run_dir / "config.toml")
    except ConfigError:
        return  # the resume itself reports a missing or damaged config.toml
    old, new = getattr(stored, algo).rl_episodes, getattr(cfg, algo).rl_episodes
    if new == old:
        return
    if new < old:
        raise ScheduleError(
            f"{str(run_dir)!r} runs {old} RL episodes; a resume can lengthen the schedule, not shorten it "
            f"(pass more than {old}, or keep the run's own)"
        )
    if dataclasses.replace(stored, **{algo: dataclasses.replace(getattr(stored, algo), rl_episodes=new)}) != cfg:
        raise ScheduleError(
            f"the settings differ from {str(run_dir)!r}'s config.toml in more than {algo}.rl_episodes; "
            "resume with the run's own settings"
        )
    then = f"resumed with {algo}.rl_episodes raised from {old} to {new}: {' '.join(sys.argv)}"
    ac = stored.a2cmp
    if algo == "a2cmp" and ac.act_batch > 1 and old % ac.checkpoint_every and old % ac.sync_every_episodes:
        then += f" (not the run of {new} from the start: its acting batches ended at episode {old})"
        print(
            f"note: {old} is a multiple of neither a2cmp.checkpoint_every nor a2cmp.sync_every_episodes, so the "
            f"continued run acts in other batches than a run of {new} from the start would",
            file=sys.stderr,
        )
    info_path = run_dir / "run.json"
    try:
        info = json.loads(info_path.read_text())
    except (OSError, ValueError):
        info = None  # the schedule goes to config.toml all the same
    try:
        write_atomic(run_dir / "config.toml", to_toml(cfg))
        if isinstance(info, dict):
            info["command"] = f"{info.get('command', '')}; {then}".lstrip("; ")
            write_atomic(info_path, json.dumps(info, indent=2) + "\n")
    except OSError as err:
        raise ScheduleError(f"cannot record the longer schedule in {str(run_dir)!r}: {err.strerror}") from None
