"""CI runs the README's own commands: the two must not drift apart."""

from __future__ import annotations

import re
import subprocess
import sys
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


MODULE_TABLE = ROOT / "scripts" / "module_table.py"


def module_table(*args: str) -> subprocess.CompletedProcess[str]:
    """``scripts/module_table.py ARGS``, run."""
    cmd = [sys.executable, str(MODULE_TABLE), *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def test_the_readme_module_table_is_the_one_the_docstrings_give() -> None:
    r = module_table("--check")
    assert r.returncode == 0, "README's module table is stale: run python scripts/module_table.py"


def test_the_module_table_check_fails_on_a_stale_or_missing_table(tmp_path: Path) -> None:
    text = (ROOT / "README.md").read_text()
    stale = tmp_path / "stale.md"
    stale.write_text(text.replace("| `core/` | |", "| `core/` | `gone.py` |", 1))
    r = module_table("--check", "--readme", str(stale))
    assert r.returncode == 1 and "module table is out of date" in r.stderr
    assert module_table("--readme", str(stale)).returncode == 0  # written again
    assert stale.read_text() == text
    bare = tmp_path / "bare.md"
    bare.write_text("# no table\n")
    assert module_table("--check", "--readme", str(bare)).returncode == 2


def test_every_floor_says_what_it_holds_in_one_line() -> None:
    """Each package's ``__init__`` docstring opens with a one-line summary (the table's rows)."""
    import ast

    from neatnc_mj import FLOORS

    package = ROOT / "neatnc_mj"
    inits = [package / f / "__init__.py" for f in FLOORS]
    inits += [p for f in FLOORS for p in (package / f).glob("*/__init__.py")]
    for init in inits:
        doc = ast.get_docstring(ast.parse(init.read_text()))
        assert doc, f"{init} has no docstring"
        first = doc.split("\n\n")[0]
        assert "\n" not in first and first.endswith("."), f"{init}: {first!r}"
