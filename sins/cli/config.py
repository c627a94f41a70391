"""``sins config upgrade|show|keys``: configurations of an earlier version, a resolved
configuration, and the table of every key (:mod:`sins.config`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from sins.cli.support import command, console, handle_errors, safe, sins_typer
from sins.config import preset_list

config_app = sins_typer(
    help="Configurations: upgrade an older one, show one resolved, list every key.",
    no_args_is_help=True,
)


@command(config_app, "upgrade")
@handle_errors
def config_upgrade(
    ctx: typer.Context,
    file: Annotated[Path, typer.Argument(help="A configuration or grid file (.yaml).")],
    out: Annotated[
        Path | None,
        typer.Option("-o", "--out", help="Write it here instead (default: in place, the "
                     "original kept as NAME.vN.yaml)."),
    ] = None,
) -> None:
    """Write a configuration of version 1-3 (or a grid of version 1) out as version 4:
    every value it meant spelled out, the learner named once (learner: {kind: ...}).
    A switch version 4 removed, set to anything but the behaviour that stayed, is refused
    (nothing is written)."""
    from sins.config import read_yaml
    from sins.config.upgrade import upgrade_file
    from sins.errors import InputError
    from sins.filekind import GRID_KEYS
    from sins.sweep.upgrade import upgrade_grid_file

    if not file.is_file():
        raise InputError(f"{file}: no such file" if not file.exists() else f"{file}: not a file")
    data = read_yaml(file)
    if isinstance(data, dict) and GRID_KEYS & set(data):
        target, done = upgrade_grid_file(file, out)
        what = "grid version 1" if done else None
        version = 1
    else:
        target, found = upgrade_file(file, out)
        what = None if found is None else f"configuration version {found}"
        version = found or 0
    if what is None:
        console.print(safe(f"{file}: already of this version: nothing to upgrade"),
                      highlight=False)
        return
    kept = "" if out is not None else f" (the original: {target.stem}.v{version}{target.suffix})"
    console.print(safe(f"upgraded {file} from {what}: wrote {target}{kept}"), highlight=False)


@command(config_app, "show")
@handle_errors
def config_show(
    ctx: typer.Context,
    name: Annotated[
        str, typer.Argument(help=f"A configuration file, or a shipped one: {preset_list()}.")
    ] = "default",
    learner: Annotated[
        str | None, typer.Option(help="With this learner instead (its defaults).")
    ] = None,
) -> None:
    """Print a configuration resolved (its preset applied, every value written) with its
    digest: what `sins run --config NAME` runs."""
    from sins.config import config_yaml, load_config
    from sins.errors import InputError
    from sins.learners import entry, with_learner

    config = load_config(name)
    if learner is not None:
        try:
            entry(learner)
        except InputError as err:
            raise InputError(f"--learner: {err}") from None
        config = with_learner(config, learner)
    _lines(config_yaml(config))


@command(config_app, "keys")
@handle_errors
def config_keys(
    ctx: typer.Context,
    markdown: Annotated[
        bool, typer.Option("--markdown", help="The Markdown table of docs/config.md.")
    ] = False,
) -> None:
    """List every settable key: its learner, default, allowed values and what it does."""
    from sins.config.keys import config_keys as keys
    from sins.config.keys import keys_markdown

    if markdown:
        _lines(keys_markdown())
        return
    rows = keys()
    width = max(len(k.path) for k in rows)
    for k in rows:
        default = str(k.default).replace("True", "true").replace("False", "false")
        line = f"{k.path:<{width}}  {k.learner or 'all':<9} {default:<12} {k.allowed}"
        console.print(safe(line), highlight=False, soft_wrap=True)
    console.print(f"{len(rows)} keys", highlight=False)


def _lines(text: str) -> None:
    """``text`` on stdout line by line, each made safe for the terminal."""
    for line in text.splitlines():
        console.print(safe(line), highlight=False, soft_wrap=True)
