"""Run configuration: defaults, unknown keys at every depth, ranges, versions, bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from sins.agent.params import DEFAULT_RANGES, PARAM_NAMES, SchemaParams, denormalise, normalise
from sins.config import CONFIG_VERSION, SinsConfig, load_config
from sins.errors import InputError


def config_error(write_yaml, data, name: str = "cfg.yaml") -> str:
    path = write_yaml(name, data)
    with pytest.raises(InputError) as info:
        load_config(path)
    msg = str(info.value)
    assert "\n" not in msg, msg
    assert msg.startswith(f"{path}: "), msg
    return msg


def test_no_file_is_the_defaults():
    cfg = load_config(None)
    assert cfg == SinsConfig()
    assert cfg.version == CONFIG_VERSION
    assert cfg.robot.sonar.count == 24 and cfg.robot.radius == 0.34
    assert cfg.navigator.safety_margin < cfg.navigator.sphere_of_influence
    assert cfg.params.to_params() == SchemaParams()


def test_empty_file_is_the_defaults(write_yaml):
    assert load_config(write_yaml("empty.yaml", "")) == SinsConfig()


def test_values_are_read_at_every_depth(write_yaml):
    cfg = load_config(
        write_yaml(
            "cfg.yaml",
            {
                "robot": {"v_max": 0.8, "sonar": {"count": 12, "max_range": 5.0}},
                "navigator": {"noise": False},
                "params": {"goal_gain": 1.0},
                "ranges": {"goal_gain": [0.5, 1.5]},
                "trial": {"time_limit": 12.5},
            },
        )
    )
    assert cfg.robot.v_max == 0.8 and cfg.robot.sonar.count == 12
    assert cfg.robot.sonar.max_range == 5.0 and cfg.robot.radius == 0.34
    assert cfg.navigator.noise is False
    assert cfg.params.goal_gain == 1.0 and cfg.params.obstacle_gain == 0.5
    assert cfg.ranges.goal_gain == (0.5, 1.5)
    assert cfg.trial.time_limit == 12.5
    np.testing.assert_array_equal(cfg.ranges.as_array()[1], [0.5, 1.5])
    assert cfg.ranges.as_array().shape == (4, 2)


def test_config_is_frozen():
    cfg = SinsConfig()
    with pytest.raises(ValidationError):
        cfg.robot.radius = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("data", "key_path", "suggestion"),
    [
        ({"robt": {}}, "robt", "robot"),
        ({"verison": 1}, "verison", "version"),
        ({"robot": {"raduis": 0.3}}, "robot.raduis", "radius"),
        ({"robot": {"sonar": {"cuont": 12}}}, "robot.sonar.cuont", "count"),
        (
            {"navigator": {"sphere_of_influense": 2.0}},
            "navigator.sphere_of_influense",
            "sphere_of_influence",
        ),
        ({"params": {"goal_gian": 1.0}}, "params.goal_gian", "goal_gain"),
        ({"ranges": {"noise_gian": [0, 1]}}, "ranges.noise_gian", "noise_gain"),
        ({"trial": {"time_limt": 3}}, "trial.time_limt", "time_limit"),
    ],
)
def test_unknown_key_at_every_depth_with_did_you_mean(write_yaml, data, key_path, suggestion):
    msg = config_error(write_yaml, data)
    assert f"unknown key '{key_path}'" in msg
    assert f"did you mean '{suggestion}'?" in msg


def test_an_unknown_learner_key_names_the_key_with_did_you_mean(write_yaml):
    msg = config_error(write_yaml, {"learner": {"max_case": 3}})
    assert "unknown key 'learner.max_case'" in msg
    assert "did you mean 'max_cases'?" in msg


def test_unknown_key_without_a_close_match_lists_the_allowed_keys(write_yaml):
    msg = config_error(write_yaml, {"robot": {"sonar": {"xyzzy": 1}}})
    assert "unknown key 'robot.sonar.xyzzy'" in msg
    assert "allowed: count, max_range, noise_sd" in msg


@pytest.mark.parametrize(
    ("data", "key_path"),
    [
        ({"robot": {"dt": 0}}, "robot.dt"),
        ({"robot": {"dt": 2.0}}, "robot.dt"),
        ({"robot": {"radius": -0.3}}, "robot.radius"),
        ({"robot": {"sonar": {"count": 3}}}, "robot.sonar.count"),
        ({"robot": {"sonar": {"noise_sd": -1}}}, "robot.sonar.noise_sd"),
        ({"learner": {"learning_rate": 1.5}}, "learner.learning_rate"),
        ({"learner": {"max_cases": 0}}, "learner.max_cases"),
        ({"trial": {"time_limit": 0}}, "trial.time_limit"),
        ({"trial": {"time_limit": "soon"}}, "trial.time_limit"),
    ],
)
def test_out_of_range_values_name_the_key(write_yaml, data, key_path):
    assert f": {key_path}: " in config_error(write_yaml, data)


@pytest.mark.parametrize("margin", [2.0, 2.5])
def test_safety_margin_not_inside_the_sphere(write_yaml, margin):
    msg = config_error(
        write_yaml, {"navigator": {"sphere_of_influence": 2.0, "safety_margin": margin}}
    )
    assert "navigator" in msg and "safety_margin must be smaller than sphere_of_influence" in msg


@pytest.mark.parametrize("bounds", [[1.0, 1.0], [1.5, 0.5]])
def test_range_low_not_below_high(write_yaml, bounds):
    msg = config_error(write_yaml, {"ranges": {"goal_gain": bounds}})
    assert "ranges" in msg and "goal_gain" in msg and "high > low" in msg


def test_noise_persistence_range_starts_at_one_step(write_yaml):
    assert ">= 1 step" in config_error(write_yaml, {"ranges": {"noise_persistence": [0.5, 5]}})


def test_newer_version_is_rejected(write_yaml):
    msg = config_error(write_yaml, {"version": CONFIG_VERSION + 1})
    assert f"config version {CONFIG_VERSION + 1} is newer" in msg


def test_several_problems_are_summarised(write_yaml):
    msg = config_error(write_yaml, {"robot": {"dt": 0, "radius": -1}})
    assert "(and 1 more problem)" in msg


def test_not_a_mapping(write_yaml):
    assert "expected a mapping" in config_error(write_yaml, "- a\n- b\n")
    assert "robot" in config_error(write_yaml, {"robot": 3}, name="scalar.yaml")


def test_missing_directory_and_malformed_files(tmp_path, write_yaml):
    with pytest.raises(InputError, match="no such file"):
        load_config(tmp_path / "missing.yaml")
    (tmp_path / "dir.yaml").mkdir()
    with pytest.raises(InputError, match="is a directory"):
        load_config(tmp_path / "dir.yaml")
    msg = config_error(write_yaml, "robot: {radius: 0.3\n", name="broken.yaml")
    assert "malformed YAML" in msg and "line" in msg


def test_yaml_is_loaded_safely(write_yaml):
    """A Python-object tag must not be constructed (``yaml.safe_load`` semantics)."""
    config_error(write_yaml, "robot: !!python/object/apply:os.system ['echo hi']\n")


# ---------------------------------------------------------------- parameter ranges


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=4, max_size=4))
def test_normalise_inverts_denormalise(unit):
    ranges = SinsConfig().ranges.as_array()
    u = np.array(unit)
    np.testing.assert_allclose(normalise(denormalise(u, ranges), ranges), u, atol=1e-12)


def test_normalise_clips_to_the_unit_interval():
    ranges = np.array([DEFAULT_RANGES[n] for n in PARAM_NAMES])
    out = normalise(np.array([-1.0, 100.0, 0.5, 1.0]), ranges)
    np.testing.assert_allclose(out, [0.0, 1.0, 0.5, 0.0])
    assert SchemaParams.from_array(SchemaParams().as_array()) == SchemaParams()


# ---------------------------------------------------------------- one configuration


@pytest.mark.parametrize(
    ("params", "ranges"),
    [
        ({"obstacle_gain": 5.0}, {}),
        ({"goal_gain": 0.2}, {}),
        ({"noise_persistence": 25.0}, {}),
        ({"obstacle_gain": 0.9}, {"obstacle_gain": [0.0, 0.5]}),
    ],
)
def test_a_gain_outside_its_range_is_refused_in_one_line(
    write_yaml, params: dict[str, float], ranges: dict[str, list[float]]
) -> None:
    """Before, SINS clipped such a gain to its range and the static navigator used it as
    given: one setting, two runs."""
    path = write_yaml("c.yaml", {"params": params, "ranges": ranges})
    with pytest.raises(InputError) as info:
        load_config(path)
    (name,) = params
    message = str(info.value)
    assert "\n" not in message
    assert f"params.{name}" in message and f"ranges.{name}" in message and "outside" in message


def test_a_widened_range_admits_the_gain() -> None:
    """``sins.reproduce.emulated`` starts at goal_gain 0 with ranges.goal_gain [0, 2]."""
    cfg = SinsConfig.model_validate(
        {"params": {"goal_gain": 0.0}, "ranges": {"goal_gain": [0.0, 2.0]}}
    )
    assert cfg.params.goal_gain == 0.0


def test_the_gain_defaults_are_written_once() -> None:
    from sins.config import ParamsConfig

    assert ParamsConfig().to_params() == SchemaParams()
    for name in PARAM_NAMES:
        low, high = DEFAULT_RANGES[name]
        assert low <= getattr(SchemaParams(), name) <= high


def test_history_depth_one_is_refused_by_its_field(write_yaml) -> None:
    path = write_yaml("c.yaml", {"learner": {"history_depth": 1}})
    with pytest.raises(InputError, match=r"learner\.history_depth: .*greater than or equal to 2"):
        load_config(path)


def test_the_robot_radius_is_one_constant() -> None:
    import inspect

    from sins.config import ROBOT_RADIUS, RobotConfig
    from sins.sim.generate import generate_clutter
    from sins.sweep.worlds import ClutterWorlds

    assert RobotConfig().radius == ROBOT_RADIUS
    assert ClutterWorlds.model_fields["robot_radius"].default == ROBOT_RADIUS
    assert inspect.signature(generate_clutter).parameters["robot_radius"].default == ROBOT_RADIUS


def test_one_canonical_json() -> None:
    import hashlib

    from sins.config import canonical_json, config_digest, identity_dump

    cfg = SinsConfig()
    text = canonical_json(identity_dump(cfg))
    assert config_digest(cfg) == hashlib.sha256(text.encode()).hexdigest()[:12]
    assert canonical_json({"b": 1, "a": [1.5]}) == '{"a":[1.5],"b":1}'


def test_run_overrides_are_validated_with_the_whole_configuration(tmp_path) -> None:
    """``sins.runner.resolve_config`` validates ``params`` and ``time_limit`` again (it
    used ``model_copy(update=…)``, which validates nothing)."""
    from sins.cli.support import error_line
    from sins.runner import RunRequest, resolve_config

    request = RunRequest(tmp_path / "w.yaml", params={"obstacle_gain": 5.0})
    with pytest.raises(InputError) as info:
        resolve_config(request)
    assert str(info.value).startswith("params: params.obstacle_gain 5 lies outside")
    assert error_line(info.value).startswith("--params: params.obstacle_gain 5")
    with pytest.raises(InputError, match=r"^time_limit must be a finite number in \(0, "):
        resolve_config(RunRequest(tmp_path / "w.yaml", time_limit=-1.0))
    cfg = resolve_config(RunRequest(tmp_path / "w.yaml", params={"goal_gain": 2.0}, time_limit=7))
    assert cfg.params.goal_gain == 2.0 and cfg.trial.time_limit == 7.0


# ---------------------------------------------------------------- named configurations


def test_one_list_of_named_configurations_default_first() -> None:
    from sins.config import preset_list, preset_names

    names = preset_names()
    assert names[0] == "default" and {"paper", "cautious"} <= set(names)
    assert preset_list() == ", ".join(names)
    assert load_config("default") == SinsConfig()


def test_a_file_may_start_from_default(tmp_path: Path) -> None:
    path = tmp_path / "c.yaml"
    path.write_text("preset: default\nlearner:\n  max_cases: 7\n")
    assert load_config(path).learner.max_cases == 7


@pytest.mark.parametrize(("learner", "kind"), [("sins", "sins"), ("momentum", "momentum")])
def test_a_learner_named_over_a_preset_keeps_its_settings_of_that_kind(
    tmp_path: Path, learner: str, kind: str
) -> None:
    """``preset: paper`` with ``learner: sins`` is the paper's learner (a name once
    replaced the preset's settings with SINS' defaults); another kind has its own
    defaults. Either way the preset's navigator stays."""
    path = tmp_path / "c.yaml"
    path.write_text(f"preset: paper\nlearner: {learner}\n")
    config = load_config(path)
    assert config.learner.kind == kind
    want = load_config("paper").learner if kind == "sins" else SinsConfig.model_validate(
        {"learner": {"kind": kind}}).learner
    assert config.learner == want
    assert config.navigator == load_config("paper").navigator


def test_an_unknown_name_lists_every_named_configuration() -> None:
    from sins.config import preset_list

    with pytest.raises(InputError, match=f"shipped: {preset_list()}"):
        load_config("nosuch")


@pytest.mark.parametrize("command", ["run", "robot", "reproduce"])
def test_every_help_names_every_named_configuration(command: str) -> None:
    from typer.testing import CliRunner

    from sins.cli import app
    from sins.config import preset_names

    result = CliRunner().invoke(app, [command, "--help"], env={"COLUMNS": "400"})
    assert result.exit_code == 0
    text = " ".join(result.stdout.split())
    for name in preset_names():
        assert name in text.split("--config", 1)[1], (command, name)


def test_sins_run_takes_config_default(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from sins.cli import app

    world = Path(__file__).resolve().parents[1] / "worlds" / "clutter15.yaml"
    args = ["run", str(world), "--learner", "fixed", "--time-limit", "1"]
    args += ["--out", str(tmp_path / "o")]
    result = CliRunner().invoke(app, [*args, "--config", "default"])
    assert result.exit_code == 0, result.stderr


def test_digests_are_pinned_and_every_changed_key_changes_them() -> None:
    """A configuration's digest is every field of it (``identity_dump`` is its whole
    ``model_dump``): the shipped configurations keep theirs from run to run (sweeps keep
    their learners' seeds and resume), and setting any key, the learner's included,
    changes the identity."""
    from sins.config import config_digest, identity_dump
    from sins.config.identity import LATER_KEYS
    from sins.sweep.seeding import cell_identity

    assert config_digest(load_config("paper")) == "b2baaede8d63"
    assert config_digest(SinsConfig()) == "678e3a0760f9"
    assert config_digest(load_config("cautious")) == "e4a1c8221d3c"
    trial = {"navigator": {"avoid_past": {"keep": "trial"}}}
    assert config_digest(SinsConfig.model_validate(trial)) == "092f2730fa94"
    cautious = load_config("cautious").model_dump(mode="json")
    cautious["navigator"]["avoid_past"]["keep"] = "trial"
    assert config_digest(SinsConfig.model_validate(cautious)) == "0bd4f39a9995"
    off = {"navigator": {"avoid_past": {"gain": 0.0, "radius": 9.0}},
           "learner": {"stuck_window": 0}}
    assert config_digest(SinsConfig.model_validate(off)) == "8d434ee070ae"
    dumped = identity_dump(SinsConfig())
    whole = SinsConfig().model_dump(mode="json")
    for key in LATER_KEYS:  # added within version 4: left out at their defaults
        *parents, leaf = key.split(".")
        held, there = dumped, whole
        for part in parents:
            held, there = held[part], there[part]
        assert leaf not in held
        del there[leaf]
    assert dumped == whole
    assert not {"cbr", "tuner", "momentum"} & set(dumped)
    assert dumped["learner"]["kind"] == "sins" and dumped["learner"]["stuck_window"] == 10
    assert not {"stuck_hold", "stuck_table"} & set(dumped["learner"])
    assert dumped["navigator"]["noise"] is True
    assert dumped["navigator"]["avoid_past"]["keep"] == "dead-ends"
    base = cell_identity(SinsConfig(), "w")
    changed_configs = [
        SinsConfig(learner={"kind": "momentum"}),
        SinsConfig(learner={"kind": "momentum", "strategy": "squeezing"}),
        SinsConfig(learner={"kind": "fixed"}),
        SinsConfig(learner={"stuck_window": 0}),
        SinsConfig(learner={"stuck_window": 5}),
        SinsConfig(navigator={"avoid_past": {"gain": 1.0}}),
        SinsConfig(navigator={"noise": False}),
        SinsConfig(navigator={"avoid_past": {"keep": "trial"}}),
        SinsConfig(robot={"sonar": {"beam_width": 30.0, "beam_rays": 4}}),
        SinsConfig(robot={"sonar": {"critical_angle": 10.0}}),
        SinsConfig(robot={"sonar": {"sweep_steps": 3}}),
        SinsConfig(robot={"sonar": {"noise_range": 0.01}}),
        SinsConfig(robot={"drive": "differential", "wheelbase": 0.3}),
        SinsConfig(robot={"odometry_heading_sd": 0.01}),
    ]
    digests = {config_digest(c) for c in changed_configs}
    assert len(digests) == len(changed_configs) and config_digest(SinsConfig()) not in digests
    for changed in changed_configs:
        assert cell_identity(changed, "w") != base


@pytest.mark.parametrize("version", [4.0, "4"])
def test_a_version_written_as_a_float_or_text_is_that_version(version: object) -> None:
    """``version: 4.0`` or ``"4"`` is read as version 4."""
    cfg = SinsConfig.model_validate({"version": version})
    assert cfg == SinsConfig() and cfg.version == CONFIG_VERSION == 4
