"""A training stream that never repeats a maze: every generation draws its mazes fresh from a
distribution over the generator's families (``neatnc evolve --train-stream SPEC``).

A stream spec is ``KEY=VALUES`` parts joined by ``:``, one per knob of ``mazegen.Knobs``
(``cols``, ``rows``, ``loops``, ``movers``, ``on_route``, ``mover_speed``, and any knob the
generator adds), each with one of:

* ``V``: that value always (``on_route=0``);
* ``A-B``: uniform between A and B, whole numbers inclusive for whole knobs (``cols=2-6``), reals
  rounded to 0.01 for real knobs (``mover_speed=0.7-1.5``);
* ``A|B|C``: one of these, each as likely (``loops=0|0|0.15|0.3``: no loops half the time).

Knobs not named keep the generator's defaults; ``default`` (or an empty spec) is ``DEFAULT``, and
parts after it change it (``default:movers=1``). A drawn ``movers`` above what the grid holds
(cells other than the start's and the goal's) is clipped to it. Grids the paper's 8 x 6 m arena
cannot hold at 1 m corridors are refused when the spec is read (at most 6 x 4).

Maze ``k`` of generation ``g`` (K a generation) is the generator's maze of seed
``SEED_BASE + g * K + k`` with knobs drawn from ``np.random.default_rng(SeedSequence([run seed,
0x7374, g]))``: a pure function of the spec, the run's seed and the generation, so a run is
reproducible and a resumed run draws exactly what an uninterrupted one does, and no maze repeats
within a run (each its own seed). ``SEED_BASE`` (10**6) puts every stream maze above the seeds
of the held-out, validation and suite sets (all below 10**6), so no stream maze is ever one of
them; a validation set with a seed at or above it is refused (``check_disjoint``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from neatnc_mj.world.maze import Maze, MazeError
from neatnc_mj.world.mazegen import Knobs, generate, is_generated, set_names

SEED_BASE = 10**6
"""The first maze seed of a stream; every held-out, validation and suite seed lies below it."""
DEFAULT = "cols=2-6:rows=2-4:loops=0|0|0.15|0.3:movers=0-3:mover_speed=0.7-2.0"
"""The stream of ``--train-stream default``: grids 2 x 2 to 6 x 4, loops half the time, 0-3
movers at 0.7-2.0 times the paper's speeds (the suite's fast movers are 2.0)."""


@dataclass(frozen=True)
class Choice:
    """How one knob is drawn: ``low``-``high`` uniform, or one of ``values``."""

    key: str
    values: tuple[float, ...] = ()
    low: float | None = None
    high: float | None = None
    whole: bool = True

    def draw(self, rng: np.random.Generator) -> float | int:
        if self.low is not None:
            if self.whole:
                return int(rng.integers(int(self.low), int(self.high) + 1))
            return round(float(rng.uniform(self.low, self.high)), 2)
        v = self.values[int(rng.integers(len(self.values)))]
        return int(v) if self.whole else float(v)


@dataclass(frozen=True)
class Stream:
    """A distribution over maze families (``parse_stream``)."""

    spec: str
    """The canonical spec (what ``run.json`` stores)."""
    choices: tuple[Choice, ...]

    def knobs(self, rng: np.random.Generator) -> Knobs:
        """One draw of the knobs (movers clipped to what the grid holds)."""
        kw = {c.key: c.draw(rng) for c in self.choices}
        k = Knobs(**kw)
        cap = k.cols * k.rows - 2
        if k.movers > cap:
            kw["movers"] = cap
        return Knobs(**kw).check()

    def draw(self, seed: int, generation: int, k: int) -> list[Maze]:
        """The ``k`` mazes of ``generation`` of a run with ``seed``."""
        if generation < 0 or k < 1:
            raise ValueError(
                f"a stream draw needs generation >= 0 and k >= 1, got {generation}, {k}"
            )
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x7374, int(generation)]))
        return [generate(SEED_BASE + generation * k + i, self.knobs(rng)) for i in range(k)]


def _number(text: str, whole: bool, part: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise MazeError(f"bad value {text!r} in stream part {part!r}") from None
    if whole and v != int(v):
        raise MazeError(f"{part!r}: a whole number knob takes whole numbers")
    return v


def _choice(part: str, kinds: dict[str, type]) -> Choice:
    key, eq, value = part.partition("=")
    if not eq or key not in kinds:
        raise MazeError(
            f"bad stream part {part!r}: use KNOB=V, KNOB=A-B or KNOB=A|B|C with KNOB one of "
            f"{', '.join(kinds)}, e.g. {DEFAULT}"
        )
    whole = kinds[key] is int
    if "|" in value:
        vals = tuple(_number(v, whole, part) for v in value.split("|"))
        return Choice(key, values=vals, whole=whole)
    lo, dash, hi = value.partition("-")
    if dash and lo:
        a, b = _number(lo, whole, part), _number(hi, whole, part)
        if a > b:
            raise MazeError(f"{part!r}: the range's low end is above its high end")
        return Choice(key, low=a, high=b, whole=whole)
    return Choice(key, values=(_number(value, whole, part),), whole=whole)


def parse_stream(text: str) -> Stream:
    """The stream a spec names (module docstring); a one-line ``MazeError`` for a bad part,
    an unknown knob, or a family the generator refuses (every extreme of the ranges is checked)."""
    kinds = {f.name: type(f.default) for f in fields(Knobs)}
    parts = [p.strip() for p in str(text).split(":") if p.strip()]
    if not parts or parts[0] == "default":
        parts = DEFAULT.split(":") + parts[1:]
    by_key: dict[str, Choice] = {}
    for p in parts:
        c = _choice(p, kinds)
        by_key[c.key] = c  # a later part overrides an earlier one
    choices = tuple(by_key[k] for k in kinds if k in by_key)
    for c in choices:  # every end must make a maze the generator takes (a grid's
        # columns and rows are checked apart: each bounds its own corridor width)
        ends = (c.low, c.high) if c.low is not None else c.values
        for v in ends:
            kw = {c.key: int(v) if c.whole else float(v)}
            if c.key == "movers":
                kw |= {"cols": 6, "rows": 4}  # checked against the largest grid; clipped later
            try:
                Knobs(**kw).check()
            except MazeError as e:
                raise MazeError(f"stream {text!r}: {c.key}={v} is refused: {e}") from None
    spec = ":".join(_spell(c) for c in choices)
    return Stream(spec, choices)


def _spell(c: Choice) -> str:
    def num(v: float) -> str:
        return str(int(v)) if c.whole else repr(float(v))

    if c.low is not None:
        return f"{c.key}={num(c.low)}-{num(c.high)}"
    return f"{c.key}=" + "|".join(num(v) for v in c.values)


def check_disjoint(validation: str) -> None:
    """Refuse a validation set with a generated maze at or above ``SEED_BASE`` (a stream's)."""
    for name in set_names(validation):
        if is_generated(name):
            seed = int(name.split(":")[0].partition("@")[2])
            if seed >= SEED_BASE:
                raise MazeError(
                    f"--validation-mazes: {name} has a seed at or above {SEED_BASE}, the training "
                    "stream's range; give validation seeds below it"
                )
