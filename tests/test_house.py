"""The package's structure: no import circle, nothing below the command line imports it, and one
place each that lists the algorithms, draws mover phases and reads and writes run.json."""

from __future__ import annotations

import ast
from pathlib import Path

import neatnc_mj

ROOT = Path(neatnc_mj.__file__).parent


def modules() -> dict[str, Path]:
    out = {}
    for f in ROOT.rglob("*.py"):
        parts = f.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


def imports(f: Path, known: dict[str, Path]) -> set[str]:
    """The package modules ``f`` imports anywhere (module level or inside functions)."""
    out = set()
    for n in ast.walk(ast.parse(f.read_text())):
        if isinstance(n, ast.ImportFrom) and n.module and n.module.startswith("neatnc_mj"):
            out.add(n.module)
            out |= {f"{n.module}.{a.name}" for a in n.names if f"{n.module}.{a.name}" in known}
        elif isinstance(n, ast.Import):
            out |= {a.name for a in n.names if a.name.startswith("neatnc_mj")}
    return {m for m in out if m in known and m != "neatnc_mj"}


def graph() -> dict[str, set[str]]:
    known = modules()
    return {m: imports(f, known) - {m} for m, f in known.items()}


def test_no_import_circle() -> None:
    g = graph()
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for n in sorted(g[m]):
            assert state.get(n) != 1, "import circle: " + " -> ".join([*path, m, n])
            if n not in state:
                visit(n, [*path, m])
        state[m] = 2

    for m in sorted(g):
        if m not in state:
            visit(m, [])


def test_nothing_below_the_command_line_imports_it() -> None:
    def is_cli(m: str) -> bool:
        return m.split(".")[-1] == "cli" or m.split(".")[-1].startswith("cli_")

    for m, deps in graph().items():
        if not is_cli(m) and m != "neatnc_mj.__main__":
            assert not {d for d in deps if is_cli(d)}, f"{m} imports the command line"


def test_one_place_lists_the_algorithms_and_draws_the_phases() -> None:
    for f in ROOT.rglob("*.py"):
        text = f.read_text()
        if f.name != "algorithms.py":
            assert '"neat-nc", "neat", "ppo"' not in text, f"{f} lists the algorithms"
        if f.name != "maze.py":
            assert "uniform(0.0, 2 * np.pi" not in text, f"{f} draws mover phases itself"
            assert "np.sin(phase)" not in text, f"{f} writes the mover law itself"
        if f.name != "runjson.py":
            assert '"run.json", {' not in text, f"{f} writes run.json itself"
            assert '"run.json").read' not in text, f"{f} parses run.json itself"
