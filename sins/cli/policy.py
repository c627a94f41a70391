"""``sins policy train|show``: find a policy offline (:func:`sins.policy.search.train_policy`)
and look at one (:mod:`sins.policy.file`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from sins.cli.support import (
    StopSignals,
    check_kind,
    command,
    compile_kernels_once,
    console,
    handle_errors,
    progress,
    safe,
    sins_typer,
)
from sins.config import preset_list
from sins.errors import InputError
from sins.filekind import FileKind

policy_app = sins_typer(
    help="Find gains offline on development worlds (CMA-ES over the vector env): a "
    "situation-dependent policy (--learner policy) or fixed gains (--learner tuned).",
    no_args_is_help=True,
)


@command(policy_app, "train")
@handle_errors
def policy_train(
    ctx: typer.Context,
    world_files: Annotated[list[Path], typer.Argument(help="Development worlds (.yaml).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Policy file to write (.npz).")],
    kind: Annotated[
        str,
        typer.Option(help="linear: gains = σ(W·x + b) on the SINS inputs (--learner policy); "
                     "fixed: σ(b), fixed gains (--learner tuned)."),
    ] = "linear",
    generations: Annotated[int, typer.Option(help="CMA-ES generations.")] = 100,
    population: Annotated[int, typer.Option(help="Candidates per generation.")] = 16,
    episodes: Annotated[
        int, typer.Option(help="Episodes per candidate and world, each generation.")
    ] = 8,
    sigma: Annotated[
        float, typer.Option(help="CMA-ES' initial step size (in σ's argument).")
    ] = 1.0,
    seed: Annotated[int, typer.Option(help="Root random seed.")] = 0,
    config: Annotated[
        Path | None,
        typer.Option(help=f"Configuration file (.yaml), or a shipped one: {preset_list()}: "
                     "the robot, navigator, time limit, ranges and starting params."),
    ] = None,
    time_limit: Annotated[
        float | None, typer.Option(help="Seconds per episode (overrides config).")
    ] = None,
) -> None:
    """Search gains offline by CMA-ES over episodes of the vector env on the development
    worlds, starting from the configuration's params; write the policy file. The same seed
    writes the same file."""
    from sins.config import TrialConfig, check_field, load_config, parse_model
    from sins.fileio import check_writable_directory
    from sins.policy.file import save_policy
    from sins.policy.search import Generation, SearchBudget, train_policy

    for world in world_files:
        check_kind(world, FileKind.WORLD)
    if config is not None:
        check_kind(config, FileKind.CONFIG)
    if output.suffix != ".npz":
        raise InputError(f"--output {output}: a policy file must end in .npz")
    if output.is_dir():
        raise InputError(f"--output {output}: is a directory, expected a .npz file")
    check_writable_directory(output.parent, "--output")
    run_config = load_config(config)
    if time_limit is not None:
        check_field(TrialConfig, "time_limit", time_limit, "--time-limit", unit="s")
        data = run_config.model_dump()
        data["trial"]["time_limit"] = time_limit
        run_config = parse_model(type(run_config), data, "--time-limit")
    budget = SearchBudget(generations, population, episodes, sigma)
    budget.check(len(world_files))
    compile_kernels_once()
    signals = StopSignals()
    with progress() as bar, signals:
        task = bar.add_task("generations", total=generations, status="")

        def on_generation(done: Generation) -> None:
            status = f"best {done.best:.1f} s, median {done.median:.1f} s"
            if done.index == generations:
                status += "; evaluating"
            bar.update(task, advance=1, status=status)
            signals.check()

        trained = train_policy(world_files, kind=kind, budget=budget, seed=seed,
                               config=run_config, on_generation=on_generation)
    save_policy(trained.policy, output)
    learner = trained.policy.learner
    what = "fixed gains" if kind == "fixed" else "a situation-dependent policy"
    console.print(
        f"wrote {safe(output)} ({what}; {budget.episodes_total(len(world_files)):,} episodes "
        f"in {trained.cpu_seconds:.0f} CPU s): sins run WORLD --learner {learner} --policy "
        f"{safe(output)}",
        highlight=False,
    )
    console.print(
        f"development worlds, {budget.evaluation} fresh episodes each: the starting params "
        f"{trained.start_time:.1f} s, the {learner} {trained.policy_time:.1f} s (mean time)",
        highlight=False,
    )


@command(policy_app, "show")
@handle_errors
def policy_show(
    ctx: typer.Context,
    policy_file: Annotated[Path, typer.Argument(help="Policy file (.npz).")],
) -> None:
    """Show a policy file: its kind and task, the gains it sets, and how it was found."""
    from sins.policy.summary import policy_summary

    head, weights = policy_summary(Path(policy_file))
    for line in head:
        console.print(safe(line), highlight=False)
    table = Table(title="gains = low + σ(b + Σ W·x) · (high − low)")
    for column in weights[0]:
        table.add_column(column, justify="right")
    for row in weights[1:]:
        table.add_row(*(safe(cell) for cell in row))
    console.print(table)
