"""CI runs the README's own commands: the two must not drift apart."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_ci_runs_the_readme_install_and_test_commands() -> None:
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    blocks = re.findall(r"```bash\n(.*?)\n```", readme, re.S)
    setup, tests = blocks[0], blocks[1]
    install = setup.split("&& ", 2)[2]  # after creating and activating the venv
    assert "python -m venv" in setup and "python3 -m venv" in ci
    assert install.strip() in ci.replace(" --quiet", "")
    assert tests.strip() in ci


def test_the_readme_grid_table_is_the_one_the_committed_rows_give() -> None:
    import subprocess
    import sys

    script = Path(__file__).resolve().parent.parent / "scripts" / "readme_tables.py"
    r = subprocess.run([sys.executable, str(script), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, "README's grid table is stale: run python scripts/readme_tables.py"
