"""The ``sins`` CLI through typer's test runner.

click >= 8.2's ``CliRunner`` always keeps stderr apart: ``result.stdout`` and
``result.stderr`` are separate, ``result.output`` interleaves both.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from typer.testing import CliRunner

from sins.cli import app
from sins.sim.world import load_world

PNG = b"\x89PNG\r\n\x1a\n"
GIF = b"GIF89a"
REQUIRED_COLUMNS = (
    "trial",
    "seed",
    "time",
    "reached",
    "collisions",
    "virtual_collisions",
    "path_length",
    "steps",
)

FIXED = ("--learner", "fixed")
"""The fixed-gain navigator (``--static`` before version 4)."""

runner = CliRunner()


def invoke(*args: object):
    return runner.invoke(app, [str(a) for a in args])


def assert_ok(result) -> None:
    assert result.exit_code == 0, (result.stdout, result.stderr, result.exception)


def assert_input_error(result, *fragments: str) -> str:
    """Exit 2, the problem on stderr (not stdout), no traceback."""
    assert result.exit_code == 2, (result.exit_code, result.stdout, result.stderr)
    err = result.stderr
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    for fragment in fragments:
        assert fragment in err, (fragment, err)
    return err


def assert_one_line(err: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}: {lines}"


def read_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture
def run_world(tmp_path: Path) -> Path:
    """A tiny generated clutter world (8 x 8 m)."""
    path = tmp_path / "small.yaml"
    assert_ok(
        invoke(
            "world",
            "generate",
            "--clutter",
            "0.1",
            "--seed",
            "3",
            "--width",
            8,
            "--height",
            8,
            "-o",
            path,
        )
    )
    return path


# ---------------------------------------------------------------- help and version


@pytest.mark.parametrize(
    "args", [["--help"], ["world", "--help"], ["world", "generate", "--help"], ["run", "--help"]]
)
def test_help_exits_zero(args):
    result = invoke(*args)
    assert_ok(result)
    assert "Usage" in result.stdout


def test_version():
    result = invoke("--version")
    assert_ok(result)
    assert result.stdout.startswith("sins ")


# ---------------------------------------------------------------- world generate / show


@pytest.mark.parametrize("kind", ["clutter", "box-canyon", "lab"])
def test_world_generate_each_kind(tmp_path, kind):
    out = tmp_path / f"{kind}.yaml"
    seed = ("--seed", 2) if kind == "clutter" else ()
    result = invoke("world", "generate", "--kind", kind, *seed, "-o", out)
    assert_ok(result)
    assert f"wrote {out}" in result.stdout.replace("\n", "")
    world = load_world(out)
    assert world.kind == kind
    if kind == "clutter":
        assert abs(world.covered_fraction - 0.15) <= 0.005
    if kind == "box-canyon":
        assert len(world.walls) == 1
    if kind == "lab":
        assert world.circles.shape == (3, 3)


def test_world_generate_same_seed_is_byte_identical(tmp_path):
    a, b, c = tmp_path / "a.yaml", tmp_path / "b.yaml", tmp_path / "c.yaml"
    for path, seed in ((a, 5), (b, 5), (c, 6)):
        assert_ok(invoke("world", "generate", "--clutter", "0.15", "--seed", seed, "-o", path))
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()


@pytest.mark.parametrize("clutter", ["0.7", "0", "-0.1", "0.6"])
def test_world_generate_clutter_out_of_range(tmp_path, clutter):
    out = tmp_path / "w.yaml"
    err = assert_input_error(
        invoke("world", "generate", "--clutter", clutter, "-o", out),
        "clutter must be a finite number in (0, 0.6)",
    )
    assert_one_line(err)
    assert not out.exists()


def test_world_generate_unknown_kind(tmp_path):
    err = assert_input_error(
        invoke("world", "generate", "--kind", "maze", "-o", tmp_path / "w.yaml"),
        "unknown world kind 'maze'",
    )
    assert_one_line(err)


def test_world_show_writes_a_png(tmp_path, tiny_world_file):
    png = tmp_path / "w.png"
    result = invoke("world", "show", tiny_world_file, "-o", png)
    assert_ok(result)
    assert png.read_bytes()[:8] == PNG


# ---------------------------------------------------------------- bad world files


def bad_world_cases(
    write_yaml, tiny_world_dict, tmp_path
) -> dict[str, tuple[Path, tuple[str, ...]]]:
    import copy

    def variant(name, edit):
        d = copy.deepcopy(tiny_world_dict)
        edit(d)
        return write_yaml(name, d)

    return {
        "missing": (tmp_path / "nope.yaml", ("nope.yaml", "no such file")),
        "malformed": (
            write_yaml("mal.yaml", "arena: {width: 8\nstart: [1, 1]\n"),
            ("mal.yaml", "malformed YAML"),
        ),
        "unknown-key": (
            variant("key.yaml", lambda d: d["meta"].update(knid="x")),
            ("key.yaml", "unknown key 'meta.knid'", "did you mean 'kind'"),
        ),
        "negative-radius": (
            variant("neg.yaml", lambda d: d["obstacles"][0].update(r=-1)),
            ("neg.yaml", "obstacles.0.r", "positive"),
        ),
        "start-inside": (
            variant("in.yaml", lambda d: d.update(start=[3.0, 3.5])),
            ("in.yaml", "start", "inside obstacle"),
        ),
    }


CASES = ["missing", "malformed", "unknown-key", "negative-radius", "start-inside"]


@pytest.mark.parametrize("case", CASES)
def test_world_show_bad_world_file(tmp_path, write_yaml, tiny_world_dict, case):
    path, fragments = bad_world_cases(write_yaml, tiny_world_dict, tmp_path)[case]
    png = tmp_path / "x.png"
    err = assert_input_error(invoke("world", "show", path, "-o", png), *fragments)
    assert_one_line(err)
    assert not png.exists()


@pytest.mark.parametrize("case", CASES)
def test_run_bad_world_file_exit_code_and_message(tmp_path, write_yaml, tiny_world_dict, case):
    path, fragments = bad_world_cases(write_yaml, tiny_world_dict, tmp_path)[case]
    out = tmp_path / "out"
    assert_input_error(invoke("run", path, *FIXED, "--out", out), *fragments)
    assert not (out / "trials.csv").exists()


@pytest.mark.parametrize("case", [*CASES, "config-unknown-key", "out-is-a-file"])
def test_run_bad_input_stderr_is_one_line(
    tmp_path, write_yaml, tiny_world_dict, tiny_world_file, case
):
    """``sins run`` opens its rich progress bar before ``execute_run`` validates the
    input, so every input error found there is preceded by a "trials 0/1" line."""
    args: list[object] = ["--out", tmp_path / "o"]
    if case == "config-unknown-key":
        world = tiny_world_file
        args += ["--config", write_yaml("c.yaml", {"trail": {}})]
    elif case == "out-is-a-file":
        world = tiny_world_file
        (tmp_path / "file").write_text("x")
        args = ["--out", tmp_path / "file"]
    else:
        world, _ = bad_world_cases(write_yaml, tiny_world_dict, tmp_path)[case]
    assert_one_line(assert_input_error(invoke("run", world, *FIXED, *args)))


def test_error_text_is_printed_verbatim_not_as_rich_markup(tmp_path):
    """The error line goes through rich markup: ``[draft]`` in a path (or any
    ``[word…]`` in a message) is taken for a style tag and silently dropped."""
    missing = tmp_path / "[draft]" / "w.yaml"
    err = assert_input_error(invoke("world", "show", missing, "-o", tmp_path / "x.png"))
    assert str(missing) in err, err


def test_debug_shows_the_traceback_and_keeps_the_exit_code(tmp_path):
    """``--debug`` prints the traceback before the error line, and bad input still exits 2.
    ``sins.cli.support.is_debug`` reads the flag from the root command's context object,
    which it is handed: typer >= 0.22 vendors click (``typer._click``), so
    ``click.get_current_context`` would never see it."""
    result = invoke("--debug", "world", "show", tmp_path / "nope.yaml", "-o", tmp_path / "x.png")
    assert result.exit_code == 2, result.output
    assert "Traceback (most recent call last)" in result.stderr
    assert result.stderr.rstrip().splitlines()[-1].startswith("error: ")
    assert "no such file" in result.stderr


# ---------------------------------------------------------------- run


def test_run_fixed_writes_trials_csv(tmp_path, run_world):
    out = tmp_path / "out"
    result = invoke(
        "run", run_world, *FIXED, "--trials", 2, "--seed", 4, "--time-limit", 3, "--out", out
    )
    assert_ok(result)
    rows = read_rows(out / "trials.csv")
    assert len(rows) == 2
    assert set(REQUIRED_COLUMNS) <= set(rows[0])
    assert [r["trial"] for r in rows] == ["1", "2"]
    assert {r["seed"] for r in rows} == {"4"}
    for r in rows:
        assert r["reached"] in ("True", "False")
        assert 0 < float(r["time"]) <= 3.0
        assert int(r["steps"]) <= 30 and int(r["collisions"]) >= 0
        assert int(r["virtual_collisions"]) >= 0 and float(r["path_length"]) >= 0
        assert r["mode"] == "fixed"
    assert "trials.csv" in result.stdout


def test_run_without_library_learns_in_memory_and_saves_nothing(tmp_path, run_world):
    out = tmp_path / "out"
    result = invoke("run", run_world, "--trials", 2, "--time-limit", 3, "--out", out)
    assert_ok(result)
    rows = read_rows(out / "trials.csv")
    assert [r["mode"] for r in rows] == ["sins", "sins"]
    assert [r["experience"] for r in rows] == ["1", "2"]
    assert int(rows[-1]["n_cases"]) >= 1
    assert sorted(p.name for p in out.iterdir()) == ["config.yaml", "run.json", "trials.csv"]


def test_run_is_reproducible(tmp_path, run_world):
    tables = []
    for name in ("a", "b"):
        assert_ok(
            invoke(
                "run",
                run_world,
                *FIXED,
                "--trials",
                2,
                "--seed",
                8,
                "--time-limit",
                2,
                "--out",
                tmp_path / name,
            )
        )
        rows = read_rows(tmp_path / name / "trials.csv")
        tables.append([{k: v for k, v in r.items() if k != "wall_time"} for r in rows])
    assert tables[0] == tables[1]


def test_run_with_a_config_file(tmp_path, run_world, short_config_file):
    out = tmp_path / "out"
    assert_ok(invoke("run", run_world, *FIXED, "--config", short_config_file, "--out", out))
    (row,) = read_rows(out / "trials.csv")
    assert float(row["time"]) <= 3.0


@pytest.mark.parametrize("params", ["0.5,1.5,0,10", "goal_gain=1.0,noise_gain=0"])
def test_run_with_params(tmp_path, run_world, params):
    assert_ok(
        invoke("run", run_world, "--params", params, "--time-limit", 1, "--out", tmp_path / "o")
    )


def test_run_plot_writes_paths_png(tmp_path, run_world):
    out = tmp_path / "out"
    assert_ok(
        invoke(
            "run", run_world, *FIXED, "--trials", 2, "--time-limit", 2, "--out", out, "--plot"
        )
    )
    assert (out / "paths.png").read_bytes()[:8] == PNG


def test_run_animate_writes_a_gif(tmp_path, run_world):
    gif = tmp_path / "x.gif"
    assert_ok(
        invoke(
            "run",
            run_world,
            *FIXED,
            "--time-limit",
            0.5,
            "--out",
            tmp_path / "out",
            "--animate",
            gif,
        )
    )
    assert gif.read_bytes()[:6] == GIF


def test_run_animate_with_a_bad_suffix_writes_nothing(tmp_path, run_world):
    """Nothing partially written: the .gif check happens only after the trials ran and
    trials.csv was written."""
    out = tmp_path / "out"
    assert_input_error(
        invoke(
            "run",
            run_world,
            *FIXED,
            "--time-limit",
            0.5,
            "--out",
            out,
            "--animate",
            tmp_path / "x.png",
        ),
        ".gif",
    )
    assert not (out / "trials.csv").exists()


@pytest.mark.parametrize(
    ("params", "fragments"),
    [
        ("1,2,3", ("--params needs 4 numbers", "got 3")),
        ("1,2,3,4,5", ("--params needs 4 numbers", "got 5")),
        ("goal_gian=1", ("unknown parameter 'goal_gian'", "did you mean 'goal_gain'")),
        ("goal_gain=fast", ("goal_gain='fast' is not a number",)),
        ("a,b,c,d", ("is not a number",)),
        ("goal_gain=1,0.5", ("'0.5' is not name=value",)),
    ],
)
def test_run_bad_params(tmp_path, run_world, params, fragments):
    out = tmp_path / "out"
    err = assert_input_error(invoke("run", run_world, "--params", params, "--out", out), *fragments)
    assert_one_line(err)
    assert not out.exists()


def test_run_config_with_an_unknown_key(tmp_path, run_world, write_yaml):
    cfg = write_yaml("cfg.yaml", {"robot": {"sonar": {"max_rnage": 5}}})
    out = tmp_path / "out"
    assert_input_error(
        invoke("run", run_world, "--config", cfg, "--out", out),
        "cfg.yaml",
        "unknown key 'robot.sonar.max_rnage'",
        "did you mean 'max_range'",
    )
    assert not out.exists()


def test_run_out_pointing_at_an_existing_file(tmp_path, run_world):
    existing = tmp_path / "taken"
    existing.write_text("precious")
    assert_input_error(
        invoke("run", run_world, *FIXED, "--out", existing), "--out", "not a directory"
    )
    assert existing.read_text() == "precious"


def test_run_bad_time_limit_and_trials(tmp_path, run_world):
    assert_input_error(
        invoke("run", run_world, "--time-limit", -1, "--out", tmp_path / "o"),
        "--time-limit must be a finite number in (0, 86400] s, got -1.0",
    )
    result = invoke("run", run_world, "--trials", 0, "--out", tmp_path / "o")
    assert result.exit_code == 2
    assert "Traceback" not in result.output


@pytest.mark.parametrize("command", ["generate", "show"])
def test_output_pointing_at_a_directory_is_an_input_error(tmp_path, tiny_world_file, command):
    """``-o DIR`` reaches ``os.replace(tmp, DIR)`` and surfaces as "internal error:
    IsADirectoryError" with exit code 1 instead of a one-line input error (exit 2)."""
    target = tmp_path / "adir"
    target.mkdir()
    if command == "generate":
        result = invoke("world", "generate", "--kind", "lab", "-o", target)
    else:
        result = invoke("world", "show", tiny_world_file, "-o", target)
    assert_one_line(assert_input_error(result, str(target)))
    assert list(target.iterdir()) == []
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


# ------------------------------------------------------------ results already on disk


def test_run_refuses_to_replace_results_without_fresh(tmp_path, run_world):
    out = tmp_path / "out"
    assert_ok(invoke("run", run_world, *FIXED, "--trials", 1, "--time-limit", 3, "--out", out))
    before = (out / "trials.csv").read_bytes()
    err = assert_input_error(
        invoke("run", run_world, *FIXED, "--trials", 2, "--time-limit", 3, "--out", out),
        "already holds a trials.csv",
        "--fresh",
    )
    assert_one_line(err)
    assert (out / "trials.csv").read_bytes() == before
    assert_ok(
        invoke(
            "run", run_world, *FIXED, "--trials", 2, "--time-limit", 3, "--out", out, "--fresh"
        )
    )
    assert len(read_rows(out / "trials.csv")) == 2


def test_run_continuing_a_library_appends_to_its_results(tmp_path, run_world):
    out, lib = tmp_path / "out", tmp_path / "lib.npz"
    for trials in (2, 3):  # another --trials: more trials, appended
        assert_ok(
            invoke(
                "run", run_world, "--trials", trials, "--time-limit", 3, "--library", lib,
                "--out", out,
            )
        )
    assert [r["experience"] for r in read_rows(out / "trials.csv")] == ["1", "2", "3", "4", "5"]


def test_run_refuses_a_sweep_directory(tmp_path, run_world):
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "manifest.json").write_text("{}")
    (out / "trials.csv").write_text("x\n")
    assert_input_error(invoke("run", run_world, *FIXED, "--out", out, "--fresh"), "sweep")
    assert (out / "trials.csv").read_text() == "x\n"


def test_run_stale_plot_is_removed(tmp_path, run_world):
    out = tmp_path / "out"
    args = ("run", run_world, *FIXED, "--time-limit", 3, "--out", out)
    assert_ok(invoke(*args, "--plot"))
    assert (out / "paths.png").exists()
    assert_ok(invoke(*args, "--fresh"))
    assert not (out / "paths.png").exists()


# ------------------------------------------------------------ numbers and paths


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (("--params", "inf,2,0.1,10"), "--params"),
        (("--params", "-1,2,0.1,10"), "obstacle_gain"),
        (("--time-limit", "nan"), "--time-limit"),
        (("--time-limit", "inf"), "--time-limit"),
        (("--seed", "-1"), "seed"),
    ],
)
def test_run_refuses_non_finite_and_negative_numbers(tmp_path, run_world, extra, fragment):
    out = tmp_path / "out"
    result = invoke("run", run_world, *FIXED, "--out", out, *extra)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    assert fragment in result.stderr
    assert not (out / "trials.csv").exists()


def test_config_refuses_nan(tmp_path, run_world, write_yaml):
    cfg = write_yaml("nan.yaml", {"learner": {"alpha": float("nan")}})
    err = assert_input_error(
        invoke("run", run_world, "--config", cfg, "--out", tmp_path / "o"), "alpha"
    )
    assert_one_line(err)


@pytest.mark.parametrize("option", ["--animate", "--library"])
def test_run_output_under_a_file_fails_before_any_trial(tmp_path, run_world, option):
    blocker = tmp_path / "afile"
    blocker.write_text("not a directory")
    name = "x.gif" if option == "--animate" else "lib.npz"
    out = tmp_path / "out"
    args = ["run", run_world, "--time-limit", 3, "--out", out, option, blocker / name]
    err = assert_input_error(invoke(*args), "afile", "not a directory")
    assert_one_line(err)
    assert not out.exists()


def test_world_show_output_under_a_file(tmp_path, tiny_world_file):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    assert_input_error(
        invoke("world", "show", tiny_world_file, "-o", blocker / "w.png"), "not a directory"
    )


def test_box_canyon_too_small_an_arena(tmp_path):
    assert_input_error(
        invoke(
            "world",
            "generate",
            "--kind",
            "box-canyon",
            "--width",
            5,
            "--height",
            5,
            "-o",
            tmp_path / "c.yaml",
        ),
        "box canyon",
    )
    assert not (tmp_path / "c.yaml").exists()


def test_analyze_refuses_a_constant_response(tmp_path):
    world = tmp_path / "canyon.yaml"
    assert_ok(invoke("world", "generate", "--kind", "box-canyon", "-o", world))
    out = tmp_path / "out"
    assert_ok(invoke("run", world, *FIXED, "--trials", 4, "--time-limit", 2, "--out", out))
    err = assert_input_error(invoke("analyze", out), "constant", "time limit")
    assert_one_line(err)
    assert not (out / "report").exists()


def test_an_os_error_is_one_line_naming_the_file_exit_1(capsys):
    """What the system refuses at run time is not an internal error: the file and the
    reason, exit 1 (a write through sins.fileio says more: tests/test_fileio.py)."""
    import errno

    import typer

    from sins.cli.support import handle_errors

    @handle_errors
    def command() -> None:
        raise OSError(errno.EROFS, "Read-only file system", "out/run/paths.png")

    with pytest.raises(typer.Exit) as stopped:
        command()
    assert stopped.value.exit_code == 1
    err = capsys.readouterr().err
    assert err.strip() == "error: out/run/paths.png: Read-only file system"
