"""One training run of DVL or A2CMP into a run folder: the library call behind ``crowdplan train``."""

from __future__ import annotations

from pathlib import Path

from crowdplan.config import Config


def train(
    algo: str,
    cfg: Config,
    run_dir: str | Path,
    resume: bool = False,
    overwrite: bool = False,
    teacher: str | Path | None = None,
    progress: bool = True,
) -> Path:
    """Train ``algo`` (``dvl`` or ``a2cmp``) and return the best checkpoint's path.

    Args:
        teacher: A2CMP with imitation: the DVL run folder or checkpoint that demonstrates
            (the shipped DVL when None); unused for DVL, A2CMP without imitation or a warm start.
    """
    if algo == "dvl":
        from crowdplan.training.dvl import DVLTrainer

        return DVLTrainer(cfg, run_dir, resume=resume, overwrite=overwrite, progress=progress).train()
    from crowdplan.policies.registry import make_policy
    from crowdplan.training.a2cmp import A2CMPTrainer

    needs_teacher = cfg.a2cmp.imitation and not cfg.a2cmp.init_from
    teacher_policy = make_policy("dvl", cfg, teacher) if needs_teacher else None
    return A2CMPTrainer(
        cfg, run_dir, teacher=teacher_policy, resume=resume, overwrite=overwrite, progress=progress
    ).train()
