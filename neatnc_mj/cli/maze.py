"""``neatnc maze``: mazes beyond the paper's, generated (seeded) or imported, as maze files.

``maze generate`` writes a seeded maze in the paper's style, ``maze import`` a DeepMind Lab text
maze; each optionally with a picture.
"""

from __future__ import annotations

import argparse


def cmd_generate(args: argparse.Namespace) -> None:
    from neatnc_mj.cli.args import check_out_file
    from neatnc_mj.world.maze import save_maze
    from neatnc_mj.world.mazegen import Knobs, generate

    out = check_out_file(args.out, (".json", ".toml"), "--out")
    if args.png is not None:
        check_out_file(args.png, (".png",), "--png")
    knobs = Knobs(args.cols, args.rows, args.loops, args.movers, corridor=args.corridor)
    maze = generate(args.seed, knobs)
    save_maze(maze, out)
    print(
        f"wrote {out}: {maze.name}, {len(maze.walls) - 4} inner walls, {len(maze.movers)} "
        f"movers, start ({maze.start[0]:.2f}, {maze.start[1]:.2f}), goal "
        f"({maze.goal[0]:.2f}, {maze.goal[1]:.2f}); use it as --maze {out} or by name {maze.name}"
    )
    if args.png is not None:
        from neatnc_mj.viz.mazeplot import maze_png

        print(f"wrote {maze_png(maze, args.png)}")


def _size(text: str) -> tuple[float, float]:
    try:
        w, h = (float(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in metres, got {text!r}") from None
    return w, h


def cmd_import(args: argparse.Namespace) -> None:
    from neatnc_mj.cli.args import check_out_file
    from neatnc_mj.world.maze import save_maze
    from neatnc_mj.world.mazeimport import import_file

    out = check_out_file(args.out, (".json", ".toml"), "--out")
    if args.png is not None:
        check_out_file(args.png, (".png",), "--png")
    maze = import_file(args.file, args.size, args.min_corridor, args.thin_walls)
    save_maze(maze, out)
    w, h = maze.size
    cell = maze.see_zone[2] - maze.see_zone[0]  # the goal zone is one cell
    print(
        f"wrote {out}: {maze.name}, a {w:.2f} x {h:.2f} m arena of {len(maze.walls)} wall boxes "
        f"(cells of {cell:.2f} m), start ({maze.start[0]:.2f}, "
        f"{maze.start[1]:.2f}), goal ({maze.goal[0]:.2f}, {maze.goal[1]:.2f}); use it as "
        f"--maze {out}"
    )
    if args.png is not None:
        from neatnc_mj.viz.mazeplot import maze_png

        print(f"wrote {maze_png(maze, args.png)}")


def register(sub: argparse._SubParsersAction) -> None:
    from neatnc_mj.world.mazegen import Knobs

    d = Knobs()
    s = sub.add_parser(
        "maze",
        help="generate mazes in the paper's style, or import text mazes (DeepMind Lab)",
        description="Mazes beyond the paper's three. A generated maze is also known by its name "
        "(random@SEED[:cols=N:rows=N:loops=F:movers=N]) wherever a maze is taken, and "
        "random:N@SEED names N of them (seeds SEED, SEED+1, ...).",
    )
    msub = s.add_subparsers(dest="maze_command", metavar="COMMAND", required=True)
    g = msub.add_parser(
        "generate",
        help="write a seeded maze file and its picture",
        description="Write a generated maze: the 8 x 6 m arena, 0.2 m walls on a cols x rows "
        "grid (a random spanning tree, some walls removed again with --loops), corridors at "
        "least 1.0 m wide, start and goal at the ends of the longest way, optional movers. The "
        "same seed and knobs give the same maze on every machine.",
    )
    g.add_argument("--seed", type=int, required=True, help="the maze's seed (>= 0)")
    g.add_argument("--cols", type=int, default=d.cols, help=f"grid columns (default {d.cols})")
    g.add_argument("--rows", type=int, default=d.rows, help=f"grid rows (default {d.rows})")
    g.add_argument(
        "--loops", type=float, default=d.loops, help="fraction of walls removed again (0)"
    )
    g.add_argument("--movers", type=int, default=d.movers, help="moving cylinders (0)")
    g.add_argument(
        "--corridor",
        type=float,
        default=d.corridor,
        help="cells of this much floor (m, at least 0.4) plus a wall, the arena sized to the "
        "grid (default 0: the grid fills the paper's 8 x 6 m arena)",
    )
    g.add_argument("--out", required=True, help="maze file to write (.json or .toml)")
    g.add_argument("--png", help="also write a picture of the maze (.png)")
    g.set_defaults(func=cmd_generate)
    i = msub.add_parser(
        "import",
        help="turn a DeepMind Lab text maze (labmaze's output) into a maze file",
        description="Read a text maze in DeepMind Lab's format ('*' wall, ' ' or '.' floor, "
        "'P' spawn, 'G' goal; the first line is north) and write a maze file. Every character "
        "becomes a square cell: the largest that fits the grid in --size, or --min-corridor if "
        "that is larger (the arena then grows). The first P is the start, the G farthest from "
        "it along the maze the goal.",
    )
    i.add_argument("file", help="the text maze (e.g. str(labmaze.RandomMaze(...).entity_layer))")
    i.add_argument("--out", required=True, help="maze file to write (.json or .toml)")
    i.add_argument(
        "--size", type=_size, default=(8.0, 6.0), help="arena to fit, WxH in m (8x6, the paper's)"
    )
    i.add_argument(
        "--min-corridor", type=float, default=1.0, help="narrowest corridor (m, default 1.0)"
    )
    i.add_argument(
        "--thin-walls",
        action="store_true",
        help="labmaze's layout as thin walls: the even rows and columns 0.2 m wide (walls, "
        "doors), the odd ones corridor-wide (odd rows and columns needed)",
    )
    i.add_argument("--png", help="also write a picture of the maze (.png)")
    i.set_defaults(func=cmd_import)
