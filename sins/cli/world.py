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
    kind: Annotated[str, typer.Option(help="clutter, traps, box-canyon or lab.")] = "clutter",
    clutter: Annotated[
        float | None,
        typer.Option(help="Covered fraction, in (0, 0.6) [default: 0.15; traps: 0.05]."),
    ] = None,
    seed: Annotated[int, typer.Option(min=0, help="Random seed (clutter and traps).")] = 0,
    width: Annotated[float, typer.Option(help="Arena width (m).")] = 30.0,
    height: Annotated[float, typer.Option(help="Arena height (m).")] = 30.0,
    r_min: Annotated[float, typer.Option(help="Smallest obstacle radius (m).")] = 0.4,
    r_max: Annotated[float, typer.Option(help="Largest obstacle radius (m).")] = 1.2,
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
) -> None:
    """Generate a world: random clutter, traps in sparse clutter, a box canyon, or the
    paper's lab room."""
    from sins.sim.generate import (
        check_clutter_request,
        generate_box_canyon,
        generate_clutter,
        generate_lab,
    )
    from sins.sim.traps import check_trap_request, generate_traps
    from sins.sim.world import save_world

    if kind not in ("clutter", "traps", "box-canyon", "lab"):
        raise InputError(f"unknown world kind '{kind}' (choose clutter, traps, box-canyon or lab)")
    given = [name for name, value in (("--traps", traps), ("--trap-width", trap_width),
                                      ("--trap-depth", trap_depth)) if value is not None]
    given += ["--trap-kind"] if trap_kind != "mixed" else []
    if given and kind != "traps":
        raise InputError(f"{', '.join(given)}: only for --kind traps, not {kind} worlds")
    # The lab room is fixed and a box canyon drawn to the arena: options they do not use
    # are refused, not silently ignored.
    unused = {
        "lab": ("clutter", "seed", "width", "height", "r_min", "r_max", "min_gap",
                "robot_radius"),
        "box-canyon": ("clutter", "seed", "r_min", "r_max", "min_gap", "robot_radius"),
    }.get(kind, ())
    ignored = [
        "--" + name.replace("_", "-")
        for name in unused
        if getattr(ctx.get_parameter_source(name), "name", None) == "COMMANDLINE"
    ]
    if ignored:
        uses = "no options" if kind == "lab" else "only --width and --height"
        raise InputError(
            f"{', '.join(ignored)}: not used by {kind} worlds ({kind} uses {uses})"
        )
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
