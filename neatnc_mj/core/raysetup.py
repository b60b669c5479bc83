"""The one Ray setup of the project: sweeps (``experiment --backend ray``) and a generation's
evaluation (``evolve --backend ray``) start or join Ray the same way."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from neatnc_mj.core.errors import NeatncError


class RayMissing(NeatncError, ImportError):
    """The Ray backend asked for without the ``ray`` extra installed."""


@contextmanager
def ray_session(address: str | None, num_cpus: int) -> Iterator[Any]:
    """``ray``, initialised: joined at ``address``, or a local instance with ``num_cpus`` CPUs
    (no dashboard, workers' logs kept off the terminal); shut down at the end if started here."""
    try:
        import ray
    except ImportError:
        raise RayMissing(
            "the Ray backend needs the 'ray' extra: pip install -e \".[ray]\""
        ) from None
    started = not ray.is_initialized()
    if started:
        kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
        if address is None:
            kwargs["num_cpus"] = num_cpus
        ray.init(address=address, **kwargs)
    try:
        yield ray
    finally:
        if started:
            ray.shutdown()
