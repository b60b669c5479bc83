"""The package's house rules: floors are folders, imports run down, each idea has one owner.

Each rule reads the source (``ast``), so it holds for imports inside functions too, and each can
fail: ``test_the_rules_can_fail`` feeds every checker a case that breaks it.
"""

from __future__ import annotations

import ast
from pathlib import Path

import neatnc_mj
from neatnc_mj import FLOORS  # the floors, lowest first: the package states them, this holds them

ROOT = Path(neatnc_mj.__file__).parent

MAX_LINES = 600
"""No module is longer than this."""
RUN_FILES = (
    "run.json", "maze.json", "mazes.json", "curriculum.json", "validation.json", "result.json",
    "stats.json", "winner.pkl", "winner.json", "checkpoint.pkl", "model.zip", "checkpoint.zip",
    "progress.json", "evaluate.json",
)  # fmt: skip
"""The files of a run folder, named only in ``neatnc_mj/runs/``."""
FAMILY_NAMES = ("neat", "ppo", "classical")


def modules() -> dict[str, Path]:
    out = {}
    for f in ROOT.rglob("*.py"):
        parts = f.relative_to(ROOT.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


def imports(tree: ast.AST, known: dict[str, Path]) -> set[str]:
    """The package modules a module imports anywhere (module level or inside functions)."""
    out = set()
    for n in ast.walk(tree):
        if isinstance(n, ast.ImportFrom) and n.module and n.module.startswith("neatnc_mj"):
            out.add(n.module)
            out |= {f"{n.module}.{a.name}" for a in n.names if f"{n.module}.{a.name}" in known}
        elif isinstance(n, ast.Import):
            out |= {a.name for a in n.names if a.name.startswith("neatnc_mj")}
    return {m for m in out if m in known and m != "neatnc_mj"}


def graph() -> dict[str, set[str]]:
    known = modules()
    return {m: imports(ast.parse(f.read_text()), known) - {m} for m, f in known.items()}


def floor(module: str) -> int | None:
    """The floor of a package module (None for the package's own ``__init__``/``__main__``)."""
    parts = module.split(".")
    return FLOORS.index(parts[1]) if len(parts) > 1 and parts[1] in FLOORS else None


def misplaced(names: list[str]) -> list[str]:
    """Modules that are not in a floor's folder."""
    top = {"neatnc_mj", "neatnc_mj.__main__"}
    return [m for m in names if m not in top and floor(m) is None]


def upward(g: dict[str, set[str]]) -> list[str]:
    """Imports that run from a floor to one above it (the package's root may import any)."""
    bad = []
    for m, deps in g.items():
        fm = floor(m)
        if fm is None:
            continue
        bad += [f"{m} -> {d}" for d in sorted(deps) if (floor(d) or 0) > fm]
    return bad


def family_dispatch(tree: ast.AST) -> list[int]:
    """Lines that compare something with an algorithm family's name, or read ``.family``."""
    lines = []
    for n in ast.walk(tree):
        if isinstance(n, ast.Attribute) and n.attr == "family":
            lines.append(n.lineno)
        elif isinstance(n, ast.Compare):
            sides = [n.left, *n.comparators]
            consts = [s.value for s in sides if isinstance(s, ast.Constant)]
            if any(c in FAMILY_NAMES for c in consts):
                lines.append(n.lineno)
    return lines


def run_file_names(tree: ast.AST) -> list[str]:
    """The run files a module names as a path: a string that is a run file's name, or that ends
    in ``/`` and one. Prose that mentions one (a docstring, a help text) is not a path."""
    out = []
    for n in ast.walk(tree):
        if isinstance(n, ast.Constant) and isinstance(n.value, str):
            out += [f for f in RUN_FILES if n.value == f or n.value.endswith("/" + f)]
    return out


def source(path: Path) -> ast.AST:
    return ast.parse(path.read_text())


def test_floors_are_folders() -> None:
    assert misplaced(sorted(modules())) == []


def test_no_import_runs_upward() -> None:
    assert upward(graph()) == []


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


def test_no_dispatch_on_a_family_outside_algos() -> None:
    bad = {
        m: lines
        for m, f in modules().items()
        if floor(m) != FLOORS.index("algos") and (lines := family_dispatch(source(f)))
    }
    assert bad == {}, "dispatch through the registry's drivers (algos.get(name)), not on family"


def test_no_module_is_over_the_line() -> None:
    long = {
        m: n for m, f in modules().items() if (n := len(f.read_text().splitlines())) > MAX_LINES
    }
    assert long == {}


def test_the_run_files_are_named_only_in_runs() -> None:
    bad = {
        m: names
        for m, f in modules().items()
        if floor(m) != FLOORS.index("runs") and (names := run_file_names(source(f)))
    }
    assert bad == {}, "name a run's files through neatnc_mj.runs.RunFolder"


def test_one_place_draws_the_phases() -> None:
    for f in ROOT.rglob("*.py"):
        text = f.read_text()
        if f.name != "maze.py":
            assert "uniform(0.0, 2 * np.pi" not in text, f"{f} draws mover phases itself"
            assert "np.sin(phase)" not in text, f"{f} writes the mover law itself"


def test_the_rules_can_fail() -> None:
    """Each checker finds the case that breaks its rule."""
    assert misplaced(["neatnc_mj.loose", "neatnc_mj.world.maze"]) == ["neatnc_mj.loose"]
    assert upward({"neatnc_mj.world.maze": {"neatnc_mj.algos.registry"}}) == [
        "neatnc_mj.world.maze -> neatnc_mj.algos.registry"
    ]
    assert upward({"neatnc_mj.algos.registry": {"neatnc_mj.world.maze"}}) == []
    branch = ast.parse("if algo.family == 'ppo':\n    pass\nif kind == 'classical':\n    pass\n")
    assert sorted(family_dispatch(branch)) == [1, 1, 3]
    assert family_dispatch(ast.parse("x = get(name).drive()")) == []
    assert run_file_names(ast.parse("p = out / 'winner.json'")) == ["winner.json"]
    assert run_file_names(ast.parse("p = f'{out}/stats.json'")) == ["stats.json"]
    assert run_file_names(ast.parse("p = out / 'notes.txt'")) == []
    assert run_file_names(ast.parse("def f():\n    'writes winner.json'\n")) == []


def test_an_old_pickle_finds_its_class_in_its_new_home() -> None:
    """A checkpoint written before the floors names ``neatnc_mj.evolve.RunSpec``: it loads."""
    import pickle

    from neatnc_mj.algos.neat.spec import RunSpec
    from neatnc_mj.core import moved

    spec = RunSpec("smaze", "neat-nc", seed=3)
    new = pickle.dumps(spec, protocol=2)
    old = new.replace(b"cneatnc_mj.algos.neat.spec\nRunSpec\n", b"cneatnc_mj.evolve\nRunSpec\n")
    assert old != new
    assert moved.loads(old) == spec
    assert moved.new_home("neatnc_mj.evolve", "RunSpec") == "neatnc_mj.algos.neat.spec"
    assert moved.new_home("neatnc_mj.sim", "Simulator") == "neatnc_mj.physics.simulator"
    assert moved.new_home("neat.genome", "DefaultGenome") == "neat.genome"  # not ours: as is
