"""The README's module table, generated from the package's docstrings (not copied by hand).

Walks ``neatnc_mj``'s floors, lowest first (``neatnc_mj.FLOORS``): each floor's folder with its
``__init__`` docstring, then its modules and sub-packages, each with its docstring's summary
(the first sentence, on one line). Writes the Markdown table between ``<!-- modules:start -->``
and ``<!-- modules:end -->`` in README.md (``--check``: exit 1 if the README's table is not the
one the docstrings give, 2 if the markers are missing):

    python scripts/module_table.py [--check] [--readme PATH]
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
BEGIN, END = "<!-- modules:start -->", "<!-- modules:end -->"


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


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="exit 1 if the README is out of date")
    p.add_argument("--readme", type=Path, default=ROOT / "README.md", help="default: README.md")
    a = p.parse_args()
    text = a.readme.read_text()
    if text.count(BEGIN) != 1 or text.count(END) != 1:
        print(f"{a.readme}: no single {BEGIN} ... {END} pair", file=sys.stderr)
        sys.exit(2)
    new = re.sub(
        re.escape(BEGIN) + ".*?" + re.escape(END),
        lambda _: f"{BEGIN}\n{module_table()}{END}",
        text,
        flags=re.S,
    )
    if a.check:
        if new != text:
            print(
                f"{a.readme}: the module table is out of date: run python scripts/module_table.py",
                file=sys.stderr,
            )
        sys.exit(0 if new == text else 1)
    a.readme.write_text(new)
    print(f"wrote the module table of {a.readme}")


if __name__ == "__main__":
    main()
