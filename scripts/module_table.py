"""The layout tables, generated from the package's docstrings (not copied by hand).

Walks ``neatnc_mj``'s floors, lowest first (``neatnc_mj.FLOORS``). README.md gets the floors
(each folder, its ``__init__`` docstring and its modules' names) between ``<!-- floors:begin -->``
and ``<!-- floors:end -->``; docs/contributing.md gets every module and sub-package with its
docstring's summary (the first sentence, on one line) between ``<!-- modules:begin -->`` and
``<!-- modules:end -->``. ``--check``: exit 1 if a page's table is not the one the docstrings
give, 2 if its markers are missing:

    python scripts/module_table.py [--check] [--readme PATH] [--contributing PATH]
"""

from __future__ import annotations

import argparse
import ast
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # this tree's package, whichever one is installed

from neatnc_mj import FLOORS  # noqa: E402

PACKAGE = ROOT / "neatnc_mj"
BEGIN, END = "<!-- modules:begin -->", "<!-- modules:end -->"
FLOORS_BEGIN, FLOORS_END = "<!-- floors:begin -->", "<!-- floors:end -->"


def summary(path: Path) -> str:
    """The first sentence of a module's docstring, on one line, in Markdown (``x`` as `x`)."""
    doc = ast.get_docstring(ast.parse(path.read_text()))
    if not doc:
        raise SystemExit(f"{path}: no docstring; every module says what it is for")
    para = " ".join(doc.split("\n\n")[0].split())
    first = re.split(r"(?<=[.!?])\s+(?=[A-Z`])", para)[0]
    return first.replace("``", "`").replace("|", "\\|")


def rows(folder: Path, prefix: str = "") -> list[tuple[str, str]]:
    """(name, summary) of a folder's modules, then of each sub-package and its modules."""
    out = []
    for f in sorted(folder.glob("*.py")):
        if f.name != "__init__.py":
            out.append((f"{prefix}{f.name}", summary(f)))
    for sub in sorted(p for p in folder.iterdir() if (p / "__init__.py").is_file()):
        name = f"{prefix}{sub.name}/"
        out.append((name, summary(sub / "__init__.py")))
        out += rows(sub, name)
    return out


def module_table(package: Path = PACKAGE) -> str:
    """The Markdown table of the package's floors and modules."""
    out = ["| floor | module | what it is |", "|---|---|---|"]
    for floor in FLOORS:
        folder = package / floor
        out.append(f"| `{floor}/` | | {summary(folder / '__init__.py')} |")
        out += [f"| | `{name}` | {text} |" for name, text in rows(folder)]
    return "\n".join(out) + "\n"


def floor_table(package: Path = PACKAGE) -> str:
    """The Markdown table of the floors: each folder, what it holds, its modules' names."""
    out = ["| floor (lowest first) | what it holds | modules |", "|---|---|---|"]
    for floor in FLOORS:
        folder = package / floor
        names = ", ".join(f"`{name}`" for name, _ in rows(folder) if name.count("/") <= 1)
        out.append(f"| `{floor}/` | {summary(folder / '__init__.py')} | {names} |")
    return "\n".join(out) + "\n"


def update(path: Path, begin: str, end: str, table: str, check: bool) -> int:
    """Write ``table`` between the markers of ``path`` (or, with ``check``, compare): 0 when
    it is up to date or written, 1 when stale, 2 without the markers."""
    text = path.read_text()
    if text.count(begin) != 1 or text.count(end) != 1:
        print(f"{path}: no single {begin} ... {end} pair", file=sys.stderr)
        return 2
    new = re.sub(
        re.escape(begin) + ".*?" + re.escape(end),
        lambda _: f"{begin}\n{table}{end}",
        text,
        flags=re.S,
    )
    if check:
        if new != text:
            print(
                f"{path}: the module table is out of date: run python scripts/module_table.py",
                file=sys.stderr,
            )
        return 0 if new == text else 1
    path.write_text(new)
    print(f"wrote the module table of {path}")
    return 0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 if a page is out of date")
    p.add_argument("--readme", type=Path, default=ROOT / "README.md", help="default: README.md")
    p.add_argument(
        "--contributing",
        type=Path,
        default=ROOT / "docs" / "contributing.md",
        help="default: docs/contributing.md",
    )
    a = p.parse_args()
    codes = [
        update(a.readme, FLOORS_BEGIN, FLOORS_END, floor_table(), a.check),
        update(a.contributing, BEGIN, END, module_table(), a.check),
    ]
    sys.exit(max(codes))


if __name__ == "__main__":
    main()
