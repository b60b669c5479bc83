"""TensorBoard event files through a well-kept writer (``torch.utils.tensorboard``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from neatnc_mj.core.errors import NeatncError


class TensorBoardMissing(NeatncError, ImportError):
    """``--tensorboard`` was asked for without torch and tensorboard installed."""


def scalar_writer(log_dir: str | Path, purge_step: int | None = None) -> Any:
    """A ``SummaryWriter`` on ``log_dir``; ``purge_step`` drops events logged from that step on
    (what an interrupted run logged after its last checkpoint)."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        raise TensorBoardMissing(
            '--tensorboard needs torch and tensorboard: pip install -e ".[ppo]"'
        ) from None
    return SummaryWriter(log_dir=str(log_dir), purge_step=purge_step)
