"""Reading a Gazebo world's static cylinders (:mod:`sins.maps.gazebo`): what is kept of a
model, how poses compose, and the parse refusing hostile XML before it builds anything."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from barn_helpers import BARN_1, cylinder_model, sdf_text

from sins.errors import InputError
from sins.maps.gazebo import MAX_GAZEBO_ELEMENTS, parse_sdf, read_gazebo_world


def read(tmp_path: Path, text: str):
    path = tmp_path / "w.world"
    path.write_text(text, encoding="utf-8")
    return read_gazebo_world(path)


def test_a_barn_world_is_its_cylinders_in_file_order() -> None:
    cylinders = read_gazebo_world(BARN_1)
    assert cylinders.discs.shape == (237, 3)
    assert cylinders.models[:2] == ("unit_cylinder_0", "unit_cylinder_1")
    np.testing.assert_allclose(cylinders.discs[0], [-0.075, 0.075, 0.075])
    np.testing.assert_allclose(cylinders.discs[:, 2], 0.075)
    assert not cylinders.discs.flags.writeable


def test_the_state_places_a_model_and_link_and_collision_poses_compose(tmp_path) -> None:
    link_pose = "<pose>1 0 0 0 0 0</pose>"
    model = (
        "    <model name='c'><static>true</static><pose>10 0 0 0 0 1.5707963267948966</pose>"
        f"<link name='l'>{link_pose}<collision name='k'><pose>0 0.5 0 0 0 0</pose>"
        "<geometry><cylinder><radius>0.2</radius><length>1</length></cylinder></geometry>"
        "</collision></link></model>\n"
    )
    cylinders = read(tmp_path, sdf_text([model]))
    # yaw 90°: the link's +x offset points along +y, the collision's +y along −x
    np.testing.assert_allclose(cylinders.discs, [[9.5, 1.0, 0.2]], atol=1e-12)
    state = "<state world_name='default'><model name='c'><pose>0 0 0 0 0 0</pose></model></state>"
    moved = read(tmp_path, sdf_text([model], extra=state))
    np.testing.assert_allclose(moved.discs, [[1.0, 0.5, 0.2]], atol=1e-12)  # yaw 0 now


def test_what_does_not_collide_is_skipped(tmp_path) -> None:
    visual_only = (
        "<model name='v'><static>1</static><link name='l'><visual name='x'/></link></model>"
    )
    includes = "".join(
        f"<include><uri>model://{name}</uri></include>" for name in ("sun", "ground_plane")
    )
    light = "<light name='sun' type='directional'><pose>0 0 10 0 0 0</pose></light>"
    cylinders = read(tmp_path, sdf_text([cylinder_model("a", 1, 2, 0.1)],
                                        extra=visual_only + includes + light))
    assert cylinders.models == ("a",)
    assert read(tmp_path, sdf_text()).discs.shape == (0, 3)  # the floor alone: no cylinders


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("", "is empty"),
        ("plain text", "not well-formed XML (syntax error at line 1, column 1)"),
        (sdf_text()[:40], "not well-formed XML (unclosed token at line 2"),
        (sdf_text()[:-8], "not well-formed XML (no element found at line 9"),
        ('<?xml version="1.0"?>\n<!DOCTYPE sdf [<!ENTITY a "aaaa">]>\n<sdf/>',
         "has a <!DOCTYPE declaration"),
        ("<sdf><!ENTITY a 'b'></sdf>", "has a <!ENTITY declaration"),
        ("<!doctype sdf><sdf/>", "has a <!DOCTYPE declaration"),
        ("<world/>", "not an SDF file (its root element is <world>)"),
        ("<sdf/>", "an SDF file with 0 <world> elements, not one"),
        ("<sdf><world/><world/></sdf>", "with 2 <world> elements"),
    ],
)
def test_what_is_not_one_sdf_world_is_refused(tmp_path, text, fragment) -> None:
    with pytest.raises(InputError) as info:
        read(tmp_path, text)
    message = str(info.value)
    assert message.startswith(f"{tmp_path / 'w.world'}: ") and "\n" not in message
    assert fragment in message, message


def test_the_text_checked_for_a_doctype_is_the_text_parsed(tmp_path) -> None:
    """The check reads the file as UTF-8, and the parser is made to read it as UTF-8
    whatever it declares: a DOCTYPE cannot hide in another encoding."""
    path = tmp_path / "w.world"
    path.write_bytes(b'<?xml version="1.0" encoding="UTF-16"?><sdf><world/></sdf>')
    assert read_gazebo_world(path).discs.shape == (0, 3)
    hidden = '<?xml version="1.0" encoding="UTF-16"?><!DOCTYPE sdf [<!ENTITY a "b">]><sdf/>'
    path.write_bytes(hidden.encode("utf-16"))
    with pytest.raises(InputError, match="not UTF-8 text"):
        read_gazebo_world(path)


def test_elements_are_counted_while_parsing() -> None:
    with pytest.raises(InputError, match=f"more than the limit of {MAX_GAZEBO_ELEMENTS:,} XML"):
        parse_sdf(b"<sdf>" + b"<a/>" * MAX_GAZEBO_ELEMENTS + b"</sdf>", "big.world")


def test_billion_laughs_is_refused_unexpanded() -> None:
    laughs = "".join(
        f'<!ENTITY l{k} "{f"&l{k - 1};" * 10 if k else "lol"}">' for k in range(10)
    )
    text = f'<?xml version="1.0"?><!DOCTYPE sdf [{laughs}]><sdf>&l9;</sdf>'
    with pytest.raises(InputError, match="refuses DTDs and entities unparsed"):
        parse_sdf(text.encode(), "lol.world")


@pytest.mark.parametrize(
    ("model", "fragment"),
    [
        (cylinder_model("c", "nan", 0, 0.075), "model 'c''s pose must be finite numbers"),
        (cylinder_model("c", "inf", 0, 0.075), "must be finite numbers"),
        (cylinder_model("c", 1e9, 0, 0.075), "is more than 100 m from the origin"),
        (cylinder_model("c", 0, 0, 0.075, pose="<pose>1 2 3</pose>"), "must be 6 numbers"),
        (cylinder_model("c", 0, 0, 0.075, pose="<pose>1 2 0 0.5 0 0</pose>"),
         "is tilted (roll 0.5, pitch 0 rad)"),
        (cylinder_model("c", 0, 0, 0.075, pose="<pose frame='robot'>1 2 0 0 0 0</pose>"),
         "relative to frame 'robot'"),
        (cylinder_model("c", 0, 0, "nan"), "cylinder radius must be finite"),
        (cylinder_model("c", 0, 0, 0.0), "cylinder radius must be in (0, 10] m, got 0"),
        (cylinder_model("c", 0, 0, 1e6), "cylinder radius must be in (0, 10] m, got 1e+06"),
        (cylinder_model("c", 0, 0, "0.1 0.2"), "cylinder radius must be 1 numbers"),
        (cylinder_model("c", 0, 0, 0.075, static="0"), "model 'c' is not static"),
        (cylinder_model("c", 0, 0, 0, geometry="<box><size>1 1 1</size></box>"),
         "model 'c' has box geometry"),
        ("<include><uri>model://jackal</uri></include>", "includes 'model://jackal'"),
        ("<actor name='walker'/>", "has an <actor>"),
        ("<model name='m'><model name='inner'/></model>", "model 'm' nests models"),
    ],
)
def test_a_model_sins_cannot_represent_is_refused(tmp_path, model, fragment) -> None:
    with pytest.raises(InputError) as info:
        read(tmp_path, sdf_text([model]))
    assert fragment in str(info.value), str(info.value)


def test_too_many_models_are_refused_before_any_is_read(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr("sins.maps.gazebo.MAX_GAZEBO_MODELS", 3)
    models = [cylinder_model(f"c{k}", k, 0, 0.075) for k in range(3)]
    assert read(tmp_path, sdf_text(models, ground=False)).discs.shape == (3, 3)
    with pytest.raises(InputError, match="4 models, more than the limit of 3"):
        read(tmp_path, sdf_text(models))  # the ground plane is a model too


def test_a_radius_and_a_pose_are_read_as_written(tmp_path) -> None:
    cylinders = read(tmp_path, sdf_text([cylinder_model("c", -1.25, 3.5e-1, "7.5e-2")]))
    assert cylinders.discs.tolist() == [[-1.25, 0.35, 0.075]]
    assert math.isclose(float(cylinders.discs[0, 2]), 0.075)
