"""MkDocs hooks (``hooks:`` in mkdocs.yml): the pages generated when the site is built.

- The API reference: one page per package of ``neatnc_mj`` (the package itself and every folder
  below it with an ``__init__.py``), found by walking the source tree, each holding a
  mkdocstrings ``::: module`` block per module of that package; the pages join the navigation
  under "API reference". A module moved into a new subpackage appears on that subpackage's page
  without editing anything.
- The CLI reference: docs/cli.md's ``<!-- cli-reference -->`` becomes the Markdown that
  ``scripts/cli_reference.py`` makes from the ``neatnc`` parser.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = "neatnc_mj"
API = "api"
CLI_MARK = "<!-- cli-reference -->"


def packages(root: Path = ROOT / PACKAGE) -> dict[str, list[str]]:
    """Dotted package name -> the dotted names of its modules (not subpackages), sorted; the
    packages in depth-first order. Private modules (``_x.py``) and ``__main__`` are left out."""
    out: dict[str, list[str]] = {}
    for init in sorted(root.rglob("__init__.py")):
        folder = init.parent
        rel = folder.relative_to(root.parent)
        if any(part.startswith((".", "_")) for part in rel.parts[1:]):
            continue
        name = ".".join(rel.parts)
        out[name] = [
            f"{name}.{p.stem}" for p in sorted(folder.glob("*.py")) if not p.stem.startswith("_")
        ]
    return out


def _page(package: str, modules: list[str]) -> str:
    lines = [
        f"# `{package}`",
        "",
        f"::: {package}",
        "    options:",
        "      members: false",
        "      show_root_heading: false",
        "",
    ]
    for m in modules:
        lines += [f"::: {m}", "    options:", "      heading_level: 2", ""]
    return "\n".join(lines)


def _index(pkgs: dict[str, list[str]]) -> str:
    lines = [
        "# API reference",
        "",
        "Generated from the docstrings of the package as it is, one page per package (made by",
        "`scripts/docs_hooks.py` when the site is built).",
        "",
    ]
    for name, modules in pkgs.items():
        lines.append(f"- [`{name}`]({name}.md): {len(modules)} modules")
    return "\n".join(lines) + "\n"


def on_config(config: Any) -> Any:
    """Add the API pages to the navigation."""
    pkgs = packages()
    entry = {"API reference": [{"Overview": f"{API}/index.md"}]}
    entry["API reference"] += [{name: f"{API}/{name}.md"} for name in pkgs]
    config["nav"] = [*(config["nav"] or []), entry]
    return config


def on_files(files: Files, config: Any) -> Files:
    """Write the API pages into the build (never into docs/)."""
    pkgs = packages()
    files.append(File.generated(config, f"{API}/index.md", content=_index(pkgs)))
    for name, modules in pkgs.items():
        files.append(File.generated(config, f"{API}/{name}.md", content=_page(name, modules)))
    return files


def on_page_markdown(markdown: str, page: Any, config: Any, files: Files) -> str:
    """Put the generated CLI reference into docs/cli.md."""
    if page.file.src_uri != "cli.md" or CLI_MARK not in markdown:
        return markdown
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import cli_reference
    finally:
        sys.path.pop(0)
    return markdown.replace(CLI_MARK, cli_reference.markdown())
