"""``sins world generate``, ``import`` and ``show``: make a world file, import one (a ROS
map, a BARN Gazebo world), draw one."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from sins.cli.support import check_kind, command, console, handle_errors, safe, sins_typer
from sins.config import ROBOT_RADIUS
from sins.errors import InputError

if TYPE_CHECKING:
    from sins.sim.world import World

world_app = sins_typer(help="Generate, import and draw worlds.", no_args_is_help=True)


@command(world_app, "generate")
@handle_errors
def world_generate(
    ctx: typer.Context,
    output: Annotated[Path, typer.Option("-o", "--output", help="World file to write (.yaml).")],
    kind: Annotated[
        str, typer.Option(help="clutter, traps, mixed, box-canyon or lab.")
    ] = "clutter",
    clutter: Annotated[
        float | None,
        typer.Option(help="Covered fraction, in (0, 0.6) [default: 0.15; traps: 0.05]."),
    ] = None,
    seed: Annotated[
        int, typer.Option(min=0, help="Random seed (clutter, traps and mixed).")
    ] = 0,
    width: Annotated[float | None, typer.Option(help="Arena width (m) [default: 30].")] = None,
    height: Annotated[
        float | None, typer.Option(help="Arena height (m) [default: 30; mixed: 40].")
    ] = None,
    r_min: Annotated[
        float | None,
        typer.Option(help="Smallest obstacle radius (m) [default: 0.4; mixed: 0.8]."),
    ] = None,
    r_max: Annotated[
        float | None,
        typer.Option(help="Largest obstacle radius (m) [default: 1.2; mixed: 1.6]."),
    ] = None,
    min_gap: Annotated[
        float, typer.Option(help="Smallest edge-to-edge gap between obstacles (m).")
    ] = 1.0,
    robot_radius: Annotated[
        float, typer.Option(help="Robot radius for the solvability check (m).")
    ] = ROBOT_RADIUS,
    traps: Annotated[
        int | None, typer.Option(help="Traps in a row (traps worlds) [default: 1-3, drawn].")
    ] = None,
    trap_kind: Annotated[
        str, typer.Option(help="canyon, cup, corridor or mixed (traps worlds).")
    ] = "mixed",
    trap_width: Annotated[
        float | None, typer.Option(help="Every trap's width, m [default: drawn].")
    ] = None,
    trap_depth: Annotated[
        float | None, typer.Option(help="Every trap's depth, m [default: drawn].")
    ] = None,
    sparse_clutter: Annotated[
        float | None,
        typer.Option(help="Cover of the sparse start, in [0, 0.6) (mixed) [default: 0.05]."),
    ] = None,
    band_clutter: Annotated[
        float | None,
        typer.Option(help="Cover of the dense band, in (0, 0.6) (mixed) [default: 0.25]."),
    ] = None,
    band_depth: Annotated[
        float | None, typer.Option(help="Depth of the dense band, m (mixed) [default: 6].")
    ] = None,
    canyon_width: Annotated[
        float | None, typer.Option(help="Width of the canyon, m (mixed) [default: 8].")
    ] = None,
    canyon_depth: Annotated[
        float | None, typer.Option(help="Depth of the canyon, m (mixed) [default: 6].")
    ] = None,
) -> None:
    """Generate a world: random clutter, traps in sparse clutter, a mixed world (sparse
    start, dense band, open field, canyon), a box canyon, or the paper's lab room."""
    from sins.sim.generate import (
        check_clutter_request,
        generate_box_canyon,
        generate_clutter,
        generate_lab,
    )
    from sins.sim.traps import check_trap_request, generate_traps
    from sins.sim.world import save_world

    if kind not in KINDS:
        raise InputError(f"unknown world kind '{kind}' (choose {', '.join(KINDS[:-1])} or lab)")
    refuse_other_kinds_options(
        ctx, kind, {"--traps": traps, "--trap-width": trap_width, "--trap-depth": trap_depth,
                    "--trap-kind": None if trap_kind == "mixed" else trap_kind},
        {"--sparse-clutter": sparse_clutter, "--band-clutter": band_clutter,
         "--band-depth": band_depth, "--canyon-width": canyon_width,
         "--canyon-depth": canyon_depth},
    )
    if kind == "mixed":
        world = _generate_mixed(
            seed, sparse_clutter, band_clutter, band_depth, canyon_width, canyon_depth,
            width, height, r_min, r_max, min_gap, robot_radius,
        )
    else:
        width = 30.0 if width is None else width
        height = 30.0 if height is None else height
        r_min = 0.4 if r_min is None else r_min
        r_max = 1.2 if r_max is None else r_max
        if clutter is None:
            clutter = 0.05 if kind == "traps" else 0.15
        # Every option is checked, whichever kind uses it: none is silently ignored as nan.
        # (A traps world may have no clutter: generate_traps checks its own request.)
        if kind != "traps":
            check_clutter_request(clutter, seed, width, height, r_min, r_max, min_gap, robot_radius)
        check_trap_request(traps, trap_kind, trap_width, trap_depth, width, height, robot_radius)
        if kind == "traps":
            world = generate_traps(
                seed,
                traps=traps,
                trap_kind=trap_kind,
                trap_width=trap_width,
                trap_depth=trap_depth,
                clutter=clutter,
                width=width,
                height=height,
                r_min=r_min,
                r_max=r_max,
                min_gap=min_gap,
                robot_radius=robot_radius,
            )
        elif kind == "clutter":
            world = generate_clutter(
                clutter,
                seed,
                width=width,
                height=height,
                start=(min(3.0, width / 10), min(3.0, height / 10)),
                goal=(width - min(3.0, width / 10), height - min(3.0, height / 10)),
                r_min=r_min,
                r_max=r_max,
                min_gap=min_gap,
                robot_radius=robot_radius,
            )
        elif kind == "box-canyon":
            world = generate_box_canyon(width=width, height=height)
        else:
            world = generate_lab()
    save_world(world, output)
    console.print(f"wrote {safe(output)} ({world.kind}: {world.contents()})")


KINDS = ("clutter", "traps", "mixed", "box-canyon", "lab")
"""The kinds of world ``sins world generate`` makes."""

_UNUSED = {
    # kind: the shared options it does not use, and what it uses instead
    "lab": (("clutter", "seed", "width", "height", "r_min", "r_max", "min_gap",
             "robot_radius"), "no options"),
    "box-canyon": (("clutter", "seed", "r_min", "r_max", "min_gap", "robot_radius"),
                   "only --width and --height"),
    "mixed": (("clutter",), "--sparse-clutter and --band-clutter"),
}


def refuse_other_kinds_options(
    ctx: typer.Context,
    kind: str,
    trap_options: dict[str, object],
    mixed_options: dict[str, object],
) -> None:
    """Refuse, with one line, an option given for a kind of world that does not use it:
    the trap options but for traps worlds, the mixed options but for mixed worlds, and
    the shared options the lab room, a box canyon and a mixed world do not use. None is
    silently ignored."""
    for owner, options in (("traps", trap_options), ("mixed", mixed_options)):
        given = [name for name, value in options.items() if value is not None]
        if given and kind != owner:
            raise InputError(f"{', '.join(given)}: only for --kind {owner}, not {kind} worlds")
    unused, uses = _UNUSED.get(kind, ((), ""))
    ignored = [
        "--" + name.replace("_", "-")
        for name in unused
        if getattr(ctx.get_parameter_source(name), "name", None) == "COMMANDLINE"
    ]
    if ignored:
        raise InputError(f"{', '.join(ignored)}: not used by {kind} worlds ({kind} uses {uses})")


def _generate_mixed(
    seed: int,
    sparse_clutter: float | None,
    band_clutter: float | None,
    band_depth: float | None,
    canyon_width: float | None,
    canyon_depth: float | None,
    width: float | None,
    height: float | None,
    r_min: float | None,
    r_max: float | None,
    min_gap: float,
    robot_radius: float,
) -> World:
    """A mixed world, each option not given taken from :mod:`sins.sim.mixed`'s defaults."""
    from sins.sim import mixed

    def given(value: float | None, default: float) -> float:
        return default if value is None else value

    return mixed.generate_mixed(
        seed,
        sparse_clutter=given(sparse_clutter, mixed.SPARSE_CLUTTER),
        band_clutter=given(band_clutter, mixed.BAND_CLUTTER),
        band_depth=given(band_depth, mixed.BAND_DEPTH),
        canyon_width=given(canyon_width, mixed.CANYON_WIDTH),
        canyon_depth=given(canyon_depth, mixed.CANYON_DEPTH),
        width=given(width, mixed.WIDTH),
        height=given(height, mixed.HEIGHT),
        r_min=given(r_min, mixed.R_MIN),
        r_max=given(r_max, mixed.R_MAX),
        min_gap=min_gap,
        robot_radius=robot_radius,
    )


@command(world_app, "show")
@handle_errors
def world_show(
    ctx: typer.Context,
    world_file: Annotated[Path, typer.Argument(help="World file (.yaml).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")],
) -> None:
    """Draw a world to a PNG."""
    from sins.filekind import FileKind
    from sins.sim.world import load_world
    from sins.viz.plots import plot_world

    check_kind(world_file, FileKind.WORLD)
    world = load_world(world_file)
    if world.map is not None:  # an imported map: drawn over its image
        from sins.maps.plot import plot_imported_world

        if not plot_imported_world(world, world_file, output):
            console.print(
                f"(the map image of {safe(world_file)} could not be read: drawn without it)"
            )
    else:
        plot_world(world, output)
    console.print(f"wrote {safe(output)} ({safe(world.name)}, {world.kind}: {world.contents()})")


def parse_point(text: str, option: str) -> tuple[float, float]:
    """``X,Y`` (metres) as a pair of finite floats; anything else is one line naming
    ``option``."""
    parts = [p.strip() for p in text.split(",")]
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise InputError(f"{option}: expected X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"{option}: coordinates must be finite, got {text!r}")
    return x, y


GAZEBO_SUFFIXES = (".world", ".sdf")
"""A file ``sins world import`` reads as a Gazebo world (BARN); any other is a ROS map."""


def barn_note(world: World) -> str:
    """What an imported BARN world's protocol is, as a clause of the import's line."""
    ot = world.generator.get("optimal_time")
    return (
        f"; BARN protocol: goal within {world.generator['goal_tolerance']:g} m in "
        f"{world.generator['time_limit']:g} s, optimal time "
        + ("none (BARN's grid, start and goal only)" if ot is None else f"{ot:.2f} s")
    )


@command(world_app, "import")
@handle_errors
def world_import(
    ctx: typer.Context,
    source: Annotated[
        Path,
        typer.Argument(
            help="ROS map_server map (.yaml, naming its image) or BARN Gazebo world (.world)."
        ),
    ],
    output: Annotated[Path, typer.Option("-o", "--output", help="World file to write (.yaml).")],
    start: Annotated[
        str | None,
        typer.Option(
            help="Start X,Y in the map's (or Gazebo world's) frame (m) [BARN default: -2,3]."
        ),
    ] = None,
    goal: Annotated[
        str | None,
        typer.Option(help="Goal X,Y in the same frame (m) [BARN default: -2,13]."),
    ] = None,
    unknown: Annotated[
        str, typer.Option(help="Unknown cells are 'occupied' (obstacles) or 'free' (maps).")
    ] = "occupied",
    robot_radius: Annotated[
        float, typer.Option(help="Robot radius for the start, goal and path checks (m).")
    ] = ROBOT_RADIUS,
) -> None:
    """Import an occupancy-grid map (ROS map_server: YAML + PGM/PNG) or a BARN Challenge
    world (Gazebo .world of static cylinders) as a world."""
    from sins.api import import_barn, import_map
    from sins.filekind import FileKind, sniff

    start_xy = None if start is None else parse_point(start, "--start")
    goal_xy = None if goal is None else parse_point(goal, "--goal")
    if source.suffix.lower() in GAZEBO_SUFFIXES or sniff(source) is FileKind.GAZEBO:
        check_kind(source, FileKind.GAZEBO)
        if getattr(ctx.get_parameter_source("unknown"), "name", None) == "COMMANDLINE":
            raise InputError("--unknown: only for ROS maps (a Gazebo world has no unknown cells)")
        world = import_barn(source, start_xy, goal_xy, robot_radius=robot_radius, output=output)
        note = barn_note(world)
    else:
        check_kind(source, FileKind.MAP)
        if start_xy is None or goal_xy is None:
            raise InputError(
                f"{source}: a ROS map needs --start X,Y and --goal X,Y (in the map's frame)"
            )
        world = import_map(
            source, start_xy, goal_xy, unknown=unknown, robot_radius=robot_radius,
            output=output,
        )
        note = ""
    console.print(
        f"wrote {safe(output)} ({world.width:g} x {world.height:g} m, "
        f"{world.kind}: {world.contents()}{note})"
    )
