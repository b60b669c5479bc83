"""The heads-up panel of a frame, as in the paper's figures: the 3x3 border grid, the 3x3 place
grid, the head-direction arrow and the speed bar of the shown agent, with the step and fitness.

Pure numpy + Pillow drawing (no GL), so tests can check its pixels directly.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from neatnc_mj.physics.sensing.cells import BORDER, HEAD, PLACE, SPEED

PANEL_BG = (18, 18, 22)
UNLIT = (62, 62, 66)
LIT_BORDER = (255, 160, 40)
LIT_PLACE = (70, 230, 100)
SPEED_FILL = (230, 230, 230)
ARROW = (255, 255, 255)


@dataclass(frozen=True)
class PanelLayout:
    """Where things sit in a heads-up panel of cell size ``cell`` px (all boxes y0, y1, x0, x1).

    Left to right: the border grid, the place grid, the head-direction dial, the speed bar; the
    step and fitness above, labels below. Grids read like the robot's view from above with its
    heading pointing right: cell row 2 (left of the robot) on top, col 2 (ahead) at the right.
    """

    cell: int = 12

    @property
    def pad(self) -> int:
        return max(2, self.cell // 3)

    @property
    def text_px(self) -> int:
        """Font size (0: too small for text, none is drawn)."""
        return self.cell + 2 if self.cell >= 6 else 0

    @property
    def top(self) -> int:
        """y of the grids' top edge."""
        return self.pad + (self.text_px + self.pad if self.text_px else 0)

    def _x(self, block: int) -> int:
        c, p = self.cell, self.pad
        return p + block * (3 * c + p)

    def grid_box(self, grid: str) -> tuple[int, int, int, int]:
        """Box of the ``"border"`` or ``"place"`` grid."""
        x = self._x({"border": 0, "place": 1}[grid])
        return self.top, self.top + 3 * self.cell, x, x + 3 * self.cell

    def cell_box(self, grid: str, index: int) -> tuple[int, int, int, int]:
        """Box of cell ``index`` (row * 3 + col, see ``neatnc_mj.physics.sensing.cells``) of a
        grid."""
        if not 0 <= index < 9:
            raise ValueError(f"a grid has cells 0..8, got {index}")
        row, col = divmod(index, 3)
        y0, _, x0, _ = self.grid_box(grid)
        c = self.cell
        return y0 + (2 - row) * c, y0 + (3 - row) * c, x0 + col * c, x0 + (col + 1) * c

    @property
    def dial_box(self) -> tuple[int, int, int, int]:
        x = self._x(2)
        return self.top, self.top + 3 * self.cell, x, x + 3 * self.cell

    @property
    def speed_box(self) -> tuple[int, int, int, int]:
        x = self._x(3)
        return self.top, self.top + 3 * self.cell, x, x + self.cell

    @property
    def width(self) -> int:
        """Wide enough for the blocks and for ``step 1000   fitness -1000.0``."""
        blocks = self._x(3) + self.cell + self.pad
        if not self.text_px:
            return blocks
        text = _fonts(self.text_px).main.getlength("step 0000   fitness -0000.0")
        return max(blocks, int(np.ceil(text)) + 2 * self.pad)

    @property
    def height(self) -> int:
        below = self.text_px + self.pad if self.text_px else 0
        return self.top + 3 * self.cell + self.pad + below


def panel_cell_px(height: int) -> int:
    """The panel cell size that suits a frame ``height`` px high."""
    return max(3, round(height / 40))


@dataclass(frozen=True)
class _Fonts:
    main: ImageFont.ImageFont | ImageFont.FreeTypeFont
    small: ImageFont.ImageFont | ImageFont.FreeTypeFont


_FONTS: dict[int, _Fonts] = {}


def _fonts(px: int) -> _Fonts:
    if px not in _FONTS:
        try:
            f = _Fonts(ImageFont.load_default(size=px), ImageFont.load_default(size=px - 2))
        except TypeError:  # Pillow < 10.1: one bitmap font
            f = _Fonts(ImageFont.load_default(), ImageFont.load_default())
        _FONTS[px] = f
    return _FONTS[px]


_BACKGROUNDS: dict[int, np.ndarray] = {}


def _background(cell: int) -> np.ndarray:
    """What every panel of cell size ``cell`` shares: the ground, the dial, the labels, the empty
    speed bar (drawn once, copied per frame)."""
    if cell in _BACKGROUNDS:
        return _BACKGROUNDS[cell]
    lay = PanelLayout(cell)
    img = np.empty((lay.height, lay.width, 3), dtype=np.uint8)
    img[:] = PANEL_BG
    y0, y1, x0, x1 = lay.speed_box
    img[y0:y1, x0:x1] = UNLIT
    pil = Image.fromarray(img)
    draw = ImageDraw.Draw(pil)
    cx, cy, rad = _dial(lay)
    draw.ellipse([cx - rad, cy - rad, cx + rad, cy + rad], outline=UNLIT, width=max(1, cell // 6))
    draw.line([cx + rad * 0.75, cy, cx + rad, cy], fill=UNLIT, width=max(1, cell // 6))  # heading
    if lay.text_px:
        f = _fonts(lay.text_px)
        ty = lay.top + 3 * cell + lay.pad - 1
        for label, box in (
            ("walls", lay.grid_box("border")),
            ("goal", lay.grid_box("place")),
            ("to goal", lay.dial_box),
        ):
            draw.text((box[2], ty), label, fill=(170, 170, 170), font=f.small)
    bg = np.asarray(pil).copy()
    bg.flags.writeable = False
    _BACKGROUNDS[cell] = bg
    return bg


def _dial(lay: PanelLayout) -> tuple[float, float, float]:
    y0, y1, x0, x1 = lay.dial_box
    return (x0 + x1 - 1) / 2, (y0 + y1 - 1) / 2, (x1 - x0) / 2 - 1


def draw_panel(
    cells: Sequence[float] | np.ndarray,
    *,
    step: int | None = None,
    fitness: float | None = None,
    cell: int = 12,
) -> np.ndarray:
    """The heads-up panel of one 21-cell vector as a (h, w, 3) uint8 image (see PanelLayout)."""
    v = np.asarray(cells, dtype=np.float64).reshape(-1)
    if v.shape != (21,) or not np.isfinite(v).all():
        raise ValueError(f"cells must be 21 finite numbers, got shape {v.shape}")
    lay = PanelLayout(cell)
    img = _background(cell).copy()
    inset = 1 if cell >= 4 else 0
    for grid, sl, lit in (("border", BORDER, LIT_BORDER), ("place", PLACE, LIT_PLACE)):
        for i, on in enumerate(v[sl] > 0.5):
            y0, y1, x0, x1 = lay.cell_box(grid, i)
            img[y0 + inset : y1 - inset, x0 + inset : x1 - inset] = lit if on else UNLIT
    y0, y1, x0, x1 = lay.speed_box
    fill = round(float(np.clip(v[SPEED], 0.0, 1.0)) * (y1 - y0 - 2 * inset))
    if fill:
        img[y1 - inset - fill : y1 - inset, x0 + inset : x1 - inset] = SPEED_FILL
    s, c = v[HEAD]
    norm = float(np.hypot(s, c))
    parts = []
    if lay.text_px and step is not None:
        parts.append(f"step {step}")
    if lay.text_px and fitness is not None:
        parts.append(f"fitness {fitness:.1f}")
    if norm == 0 and not parts:
        return img
    pil = Image.fromarray(img)
    draw = ImageDraw.Draw(pil)
    if norm > 0:
        cx, cy, rad = _dial(lay)
        ux, uy = c / norm, -s / norm  # bearing a: cos a to the right (ahead), sin a up (left)
        tip = (cx + ux * rad * 0.85, cy + uy * rad * 0.85)
        base = (cx - ux * rad * 0.55, cy - uy * rad * 0.55)
        draw.line([base, tip], fill=ARROW, width=max(1, cell // 4))
        h = max(2.0, rad * 0.45)
        left = (tip[0] - ux * h - uy * h * 0.6, tip[1] - uy * h + ux * h * 0.6)
        right = (tip[0] - ux * h + uy * h * 0.6, tip[1] - uy * h - ux * h * 0.6)
        draw.polygon([tip, left, right], fill=ARROW)
    if parts:
        f = _fonts(lay.text_px)
        draw.text((lay.pad, lay.pad - 1), "   ".join(parts), fill=(235, 235, 235), font=f.main)
    return np.asarray(pil)


CORNERS = ("top-left", "top-right", "bottom-left", "bottom-right")


def panel_origin(frame_hw: tuple[int, int], panel_hw: tuple[int, int], corner: str) -> tuple:
    """(y, x) of a panel's top-left pixel in ``corner`` of a frame, with a small margin."""
    if corner not in CORNERS:
        raise ValueError(f"corner must be one of {CORNERS}, got {corner!r}")
    (fh, fw), (ph, pw) = frame_hw, panel_hw
    m = max(2, fh // 80)
    y = m if corner.startswith("top") else max(0, fh - m - ph)
    x = m if corner.endswith("left") else max(0, fw - m - pw)
    return y, x


def overlay(
    frame: np.ndarray, panel: np.ndarray, *, corner: str = "top-left", alpha: float = 0.85
) -> np.ndarray:
    """``frame`` with ``panel`` blended into one of its corners (in place; returns it)."""
    y, x = panel_origin(frame.shape[:2], panel.shape[:2], corner)
    h = min(panel.shape[0], frame.shape[0] - y)
    w = min(panel.shape[1], frame.shape[1] - x)
    if h <= 0 or w <= 0:
        return frame
    region = frame[y : y + h, x : x + w].astype(np.float32)
    region += alpha * (panel[:h, :w].astype(np.float32) - region)
    frame[y : y + h, x : x + w] = np.round(region).astype(np.uint8)
    return frame
