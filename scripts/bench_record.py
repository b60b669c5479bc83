"""The record a bench script writes with ``--record``: what it measured and under what.

Each ``scripts/bench_*.py`` that ``docs/performance.md``'s tables come from takes
``--record [FILE]`` (no FILE: ``docs/performance/records/NAME.json``, the script's default
name) and ``--note TEXT`` (what the machine was doing: which jobs were paused, which ran). The
record holds the script's results beside the command, the commit (and whether the package or
the scripts differed from it), the date, the machine (CPU count, platform), the package
versions, the load average before and after, and the CPU the machine's other processes used
while it measured (from ``/proc/stat``, in cores): a shared 2-core VM's figures mean little
without it. ``scripts/doc_tables.py`` makes the tables from these files.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import platform
import resource
import shlex
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from neatnc_mj.core.io import write_json
from neatnc_mj.runs.provenance import versions

ROOT = Path(__file__).resolve().parent.parent
RECORDS = ROOT / "docs" / "performance" / "records"


def add_flags(p: argparse.ArgumentParser, default: str) -> None:
    """``--record [FILE]`` (no FILE: ``docs/performance/records/DEFAULT.json``, where the
    script names DEFAULT when it makes its ``Recorder``) and ``--note``."""
    p.add_argument(
        "--record",
        nargs="?",
        const="",
        metavar="FILE",
        help=f"write what was measured as JSON (no FILE: docs/performance/records/{default}.json)",
    )
    p.add_argument(
        "--note", default="", help="what the machine was doing while it measured (in the record)"
    )


def _busy() -> tuple[float, float] | None:
    """The machine's busy CPU seconds (all cores, all processes) and this process's own
    (itself and its waited-for children), or None where ``/proc/stat`` is missing."""
    try:
        fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    except OSError:
        return None
    ticks = [int(x) for x in fields]
    idle = ticks[3] + (ticks[4] if len(ticks) > 4 else 0)  # idle, iowait
    busy = (sum(ticks[:8]) - idle) / os.sysconf("SC_CLK_TCK")  # guest time is within user
    own = sum(
        r.ru_utime + r.ru_stime
        for r in (
            resource.getrusage(resource.RUSAGE_SELF),
            resource.getrusage(resource.RUSAGE_CHILDREN),
        )
    )
    return busy, own


class Recorder:
    """Started before the measurement; ``write`` after it, when ``--record`` was given."""

    def __init__(self, args: argparse.Namespace, script: str, name: str) -> None:
        self.args, self.script = args, script
        self.path = None if args.record is None else Path(args.record or RECORDS / f"{name}.json")
        self.t0, self.busy0 = time.monotonic(), _busy()
        self.load0 = os.getloadavg()

    def _code(self) -> list[str]:
        """What the measurement ran: the package, the script and this module."""
        return ["neatnc_mj", f"scripts/{self.script}", "scripts/bench_record.py"]

    def write(self, results: dict[str, Any]) -> Path | None:
        if self.path is None:
            return None
        elapsed = time.monotonic() - self.t0
        busy1 = _busy()
        others = None
        if self.busy0 and busy1 and elapsed > 0:
            d_busy, d_own = busy1[0] - self.busy0[0], busy1[1] - self.busy0[1]
            others = round(max(0.0, d_busy - d_own) / elapsed, 2)
        rec = {
            "script": f"scripts/{self.script}",
            "command": shlex.join(["python", f"scripts/{self.script}", *_argv()]),
            "args": {k: v for k, v in vars(self.args).items() if k not in ("record", "note")},
            "commit": _git("rev-parse", "HEAD"),
            "changed_since_commit": bool(_git("status", "--porcelain", "--", *self._code())),
            "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
            "machine": {
                "cpus": os.cpu_count(),
                "platform": platform.platform(),
                "processor": platform.processor() or platform.machine(),
            },
            "versions": versions(),
            "load": {
                "before": [round(x, 2) for x in self.load0],
                "after": [round(x, 2) for x in os.getloadavg()],
                "others_cpu_cores": others,
                "note": self.args.note,
            },
            "elapsed_s": round(elapsed, 1),
            "results": results,
        }
        write_json(self.path, rec)
        print(f"record: {self.path}")
        return self.path


def _argv() -> list[str]:
    """The script's arguments without ``--note`` (the record holds it apart)."""
    out, it = [], iter(sys.argv[1:])
    for arg in it:
        if arg == "--note":
            next(it, None)
        elif not arg.startswith("--note="):
            out.append(arg)
    return out


def _git(*args: str) -> str:
    r = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 else ""
