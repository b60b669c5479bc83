"""Regenerate the MJCF of the three paper worlds in assets/mjcf/ (checked by a test)."""

from __future__ import annotations

from pathlib import Path

from neatnc_mj.world.maze import PAPER_MAZES, paper_maze
from neatnc_mj.world.mjcf import world_xml

ASSETS = Path(__file__).resolve().parent.parent / "assets" / "mjcf"


def main() -> None:
    for name in PAPER_MAZES:
        path = ASSETS / f"{name}.xml"
        path.write_text(world_xml(paper_maze(name)))
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
