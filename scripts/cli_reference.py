"""The CLI reference in Markdown, generated from the argparse parser of the ``neatnc`` command.

The parser is found through the ``neatnc`` console script (``[project.scripts]`` of this
checkout's pyproject.toml, else the installed metadata): the module of its entry point must
hold ``build_parser()``, so the reference follows the command wherever its code lives. Every
subcommand (nested ones too) becomes a section: its description, its usage line and a table of
its arguments (names, default, help).
The site's build inserts it into docs/cli.md (``scripts/docs_hooks.py``); alone it prints:

    python scripts/cli_reference.py [--out FILE]
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from importlib import metadata
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parent.parent
COMMAND = "neatnc"
WIDTH = "100"
"""The terminal width argparse formats usage lines for, fixed so the output does not depend on
the terminal that builds it."""


def entry_point(command: str = COMMAND) -> str:
    """``module:function`` of the console script ``command``: from this checkout's
    pyproject.toml, or from the installed package's metadata when there is none."""
    pyproject = ROOT / "pyproject.toml"
    if pyproject.is_file():
        return tomllib.loads(pyproject.read_text())["project"]["scripts"][command]
    found = [ep for ep in metadata.entry_points(group="console_scripts") if ep.name == command]
    if not found:
        raise SystemExit(f"no console script {command!r} in pyproject.toml or installed")
    return found[0].value


def build_parser(command: str = COMMAND) -> argparse.ArgumentParser:
    """The parser that ``command`` builds: ``build_parser()`` of its entry point's module."""
    module = importlib.import_module(entry_point(command).split(":")[0])
    builder = getattr(module, "build_parser", None)
    if builder is None:
        raise SystemExit(f"{module.__name__} (the {command} entry point) has no build_parser()")
    return builder()


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, argparse.ArgumentParser]]:
    out = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            out += list(action.choices.items())
    return out


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _argument(action: argparse.Action) -> list[str] | None:
    if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
        return None
    if action.help == argparse.SUPPRESS:
        return None
    if action.option_strings:
        names = ", ".join(f"`{s}`" for s in action.option_strings)
        if action.nargs != 0:
            names += f" `{action.metavar or action.dest.upper()}`"
    else:
        names = f"`{action.metavar or action.dest}`"
    if action.choices is not None and not isinstance(action, argparse._SubParsersAction):
        names += " (" + ", ".join(f"`{c}`" for c in action.choices) + ")"
    default = action.default
    shown = (
        "—"
        if default in (None, argparse.SUPPRESS) or action.nargs == 0 or action.required
        else f"`{default}`"
    )
    if action.required and action.option_strings:
        shown = "required"
    return [names, shown, _cell((action.help or "") % {"default": default, "prog": ""})]


def section(name: str, parser: argparse.ArgumentParser, level: int) -> list[str]:
    """The Markdown of one (sub)command and, after it, of its subcommands."""
    out = [f"{'#' * level} `{name}`", ""]
    if parser.description:
        out += [parser.description.strip(), ""]
    usage = parser.format_usage().strip().removeprefix("usage: ")
    out += ["```text", usage, "```", ""]
    rows = [r for a in parser._actions if (r := _argument(a)) is not None]
    if rows:
        out += ["| argument | default | what it does |", "|---|---|---|"]
        out += ["| " + " | ".join(r) + " |" for r in rows]
        out.append("")
    for sub, p in _subcommands(parser):
        out += section(f"{name} {sub}", p, min(level + 1, 6))
    return out


def markdown(command: str = COMMAND, level: int = 3) -> str:
    """The reference of ``command`` and all its subcommands."""
    os.environ["COLUMNS"] = WIDTH
    parser = build_parser(command)
    parser.prog = command
    out = []
    if parser.description:
        out += [parser.description.strip(), ""]
    for sub, p in _subcommands(parser):
        out += section(f"{command} {sub}", p, level)
    return "\n".join(out).rstrip() + "\n"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, help="write the Markdown here instead of printing it")
    a = p.parse_args()
    text = markdown()
    if a.out:
        a.out.write_text(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
