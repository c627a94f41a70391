"""Helpers of the BARN tests: the shipped BARN worlds, synthetic Gazebo worlds, and a
BARN layout drawn from an occupancy grid."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
BARN_DIR = REPO / "worlds" / "barn"
BARN_1 = BARN_DIR / "world_1.world"
BARN_111 = BARN_DIR / "world_111.world"

GROUND = """    <model name='ground_plane'>
      <static>1</static>
      <link name='link'><collision name='collision'>
        <geometry><plane><normal>0 0 1</normal><size>100 100</size></plane></geometry>
      </collision></link>
    </model>
"""


def cylinder_model(
    name: str,
    x: object,
    y: object,
    r: object,
    *,
    static: str = "1",
    pose: str | None = None,
    geometry: str | None = None,
) -> str:
    """One BARN-like ``unit_cylinder`` model; ``pose``/``geometry`` replace its own."""
    pose = pose if pose is not None else f"<pose frame=''>{x} {y} 0 0 0 0</pose>"
    shape = geometry or f"<cylinder><radius>{r}</radius><length>1</length></cylinder>"
    return (
        f"    <model name='{name}'>\n      <static>{static}</static>\n      {pose}\n"
        f"      <link name='link'><collision name='collision'><geometry>{shape}</geometry>"
        "</collision></link>\n    </model>\n"
    )


def sdf_text(models: Iterable[str] = (), *, ground: bool = True, extra: str = "") -> str:
    """An SDF document of one world holding the ground plane, ``models`` and ``extra``."""
    body = (GROUND if ground else "") + "".join(models) + extra
    return f"<sdf version='1.6'>\n  <world name='default'>\n{body}  </world>\n</sdf>\n"


def write_sdf(path: Path, discs: Iterable[tuple[float, float, float]] = (), **kw: object) -> Path:
    """A Gazebo world of static unit cylinders at ``discs`` ``(x, y, r)``."""
    models = [cylinder_model(f"unit_cylinder_{k}", *d) for k, d in enumerate(discs)]
    path.write_text(sdf_text(models, **kw), encoding="utf-8")  # type: ignore[arg-type]
    return path


def barn_layout(grid: np.ndarray) -> np.ndarray:
    """``(N, 3)`` discs of a BARN world whose 30 × 30 grid is ``grid`` (``[r, c]``), its
    first and last rows filled as the generator fills them, with the containment walls
    around the start (back wall and sides) as BARN's ``WorldWriter`` places them."""
    grid = np.array(grid, dtype=bool)
    grid[0, :] = grid[-1, :] = True
    discs = [(-0.075 - 0.15 * k, 0.075, 0.075) for k in range(30)]  # back wall
    for k in range(1, 34):  # the sides, up to the grid
        discs += [(-0.075, 0.075 + 0.15 * k, 0.075), (-4.425, 0.075 + 0.15 * k, 0.075)]
    rr, cc = np.nonzero(grid)
    discs += [(-4.425 + 0.15 * r, 5.175 + 0.15 * c, 0.075) for r, c in zip(rr, cc, strict=True)]
    return np.round(np.array(discs), 6)
