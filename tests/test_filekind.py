"""Wrong kinds of input (issue 20): every command that reads a file, given another kind of
sins file, says in one line what the file is and which command takes it (exit 2); the
kinds themselves are sniffed without loading anything."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

import sins
from sins.agent.trials import TRIAL_COLUMNS
from sins.cbr.trace import TRACE_COLUMNS
from sins.cli import app
from sins.filekind import FileKind, sniff

ROOT = Path(__file__).resolve().parents[1]
WORLD = ROOT / "worlds" / "clutter15.yaml"
GRID = ROOT / "experiments" / "smoke.yaml"
SUITE = ROOT / "experiments" / "league.yaml"
CONFIG = ROOT / "sins" / "presets" / "paper.yaml"


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[FileKind, Path]:
    """One file of every kind, made without running anything."""
    tmp = tmp_path_factory.mktemp("kinds")
    library = tmp / "lib.npz"
    sins.SinsLearner(sins.Config()).library.save(library)
    run_out = tmp / "run"
    run_out.mkdir()
    (run_out / "trials.csv").write_text(",".join(TRIAL_COLUMNS) + "\n")
    sweep_out = tmp / "sweep"
    sweep_out.mkdir()
    (sweep_out / "manifest.json").write_text("{}\n")
    trace = tmp / "trace.csv"
    trace.write_text(",".join(TRACE_COLUMNS) + "\n")
    image = tmp / "paths.png"
    image.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(32))
    calibration = tmp / "cal.yaml"
    calibration.write_text("version: 1\nrobot_radius_m: 0.17\n")
    return {
        FileKind.WORLD: WORLD,
        FileKind.GRID: GRID,
        FileKind.SUITE: SUITE,
        FileKind.CONFIG: CONFIG,
        FileKind.CALIBRATION: calibration,
        FileKind.LIBRARY: library,
        FileKind.TRIALS: run_out / "trials.csv",
        FileKind.TRACE: trace,
        FileKind.RUN_RESULTS: run_out,
        FileKind.SWEEP_RESULTS: sweep_out,
        FileKind.IMAGE: image,
    }


def test_every_kind_is_recognised(files: dict[FileKind, Path]) -> None:
    assert {kind: sniff(path) for kind, path in files.items()} == {k: k for k in files}


def test_what_it_cannot_tell_is_none(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("hello\n")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    (tmp_path / "odd.yaml").write_text("colour: blue\n")
    (tmp_path / "bad.yaml").write_text("a: [\n")
    (tmp_path / "blob.bin").write_bytes(b"\0\1\2\3")
    for name in ("notes.txt", "list.yaml", "odd.yaml", "bad.yaml", "blob.bin", "missing"):
        assert sniff(tmp_path / name) is None, name
    assert sniff(tmp_path) is None  # a directory with no results in it


def test_what_runs_write_is_what_commands_read(tmp_path: Path) -> None:
    """The configuration a run writes (OUT/config.yaml) is a configuration, a saved world a
    world: the kinds sins writes are the kinds it reads back."""
    from sins.config import SinsConfig, config_yaml
    from sins.sim.world import load_world, save_world

    (tmp_path / "config.yaml").write_text(config_yaml(SinsConfig()))
    save_world(load_world(WORLD), tmp_path / "w.yaml")
    assert sniff(tmp_path / "config.yaml") is FileKind.CONFIG
    assert sniff(tmp_path / "w.yaml") is FileKind.WORLD


# Each command and where its file goes; {} is the file.
COMMANDS: dict[str, tuple[FileKind, list[str]]] = {
    "run WORLD": (FileKind.WORLD, ["run", "{}"]),
    "run --config": (FileKind.CONFIG, ["run", str(WORLD), "--config", "{}"]),
    "run --library": (FileKind.LIBRARY, ["run", str(WORLD), "--library", "{}"]),
    "world show": (FileKind.WORLD, ["world", "show", "{}", "-o", "x.png"]),
    "sweep": (FileKind.GRID, ["sweep", "{}"]),
    "compare": (FileKind.SUITE, ["compare", "{}"]),
    "library show": (FileKind.LIBRARY, ["library", "show", "{}"]),
    "library plot": (FileKind.LIBRARY, ["library", "plot", "{}", "-o", "x.png"]),
    "trace plot": (FileKind.TRACE, ["trace", "plot", "{}", "-o", "x.png"]),
    "analyze": (FileKind.RUN_RESULTS, ["analyze", "{}"]),
    "reproduce --config": (FileKind.CONFIG, ["reproduce", "--config", "{}"]),
    "robot --calibration": (
        FileKind.CALIBRATION,
        ["robot", "--port", "/dev/null", "--goal", "1,0", "--calibration", "{}"],
    ),
    "robot --config": (
        FileKind.CONFIG,
        ["robot", "--port", "/dev/null", "--goal", "1,0", "--config", "{}"],
    ),
    "robot --library": (
        FileKind.LIBRARY,
        ["robot", "--port", "/dev/null", "--goal", "1,0", "--library", "{}"],
    ),
}
WRONG = [FileKind.WORLD, FileKind.GRID, FileKind.SUITE, FileKind.LIBRARY, FileKind.TRIALS,
         FileKind.IMAGE]
TAKER = {
    FileKind.WORLD: "sins run ",
    FileKind.GRID: "sins sweep ",
    FileKind.SUITE: "sins compare ",
    FileKind.LIBRARY: "sins library show ",
    FileKind.TRIALS: "sins analyze ",
    FileKind.IMAGE: "image viewer",
}


@pytest.mark.parametrize(
    ("command", "given"),
    [(c, given) for c in COMMANDS for given in WRONG if given is not COMMANDS[c][0]],
    ids=lambda value: value.name.lower() if isinstance(value, FileKind) else str(value),
)
def test_a_command_given_another_kind_of_file_says_what_it_is(
    files: dict[FileKind, Path],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    command: str,
    given: FileKind,
) -> None:
    expected, argv = COMMANDS[command]
    monkeypatch.chdir(tmp_path)  # anything written by mistake lands here
    path = files[given]
    result = CliRunner().invoke(app, [a.replace("{}", str(path)) for a in argv])
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert f"is {given.description}, not {expected.description}" in lines[0]
    assert TAKER[given] in lines[0]
    assert list(tmp_path.iterdir()) == []


TB3 = ROOT / "worlds" / "maps" / "turtlebot3_world"


def test_a_ros_map_and_its_image_are_told_apart_from_worlds() -> None:
    assert sniff(TB3 / "map.yaml") is FileKind.MAP
    assert sniff(TB3 / "map.pgm") is FileKind.IMAGE
    assert sniff(ROOT / "worlds" / "turtlebot3.yaml") is FileKind.WORLD


@pytest.mark.parametrize(
    ("argv", "said"),
    [
        (["world", "show", str(TB3 / "map.yaml"), "-o", "x.png"], "sins world import"),
        (["run", str(TB3 / "map.yaml")], "is a ROS map_server map"),
        (["world", "show", str(TB3 / "map.pgm"), "-o", "x.png"], "through its YAML"),
        (["world", "import", str(ROOT / "worlds" / "clutter15.yaml"), "--start", "1,1",
          "--goal", "2,2", "-o", "x.yaml"], "is a world file, not a ROS map_server map"),
        (["robot", "emulate", "--world", str(TB3 / "map.yaml")], "sins world import"),
    ],
)
def test_a_map_where_a_world_is_expected_and_back_says_which_command_takes_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, argv: list[str], said: str
) -> None:
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, argv)
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and said in lines[0], lines
    assert list(tmp_path.iterdir()) == []
