"""Scenario input validation: bad TOML is refused at load, naming the file and the entry."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import soccer_env
from soccer_env.behaviours import make_human_behaviour, make_robot_behaviour
from soccer_env.scenarios.spec import HumanSpec, RobotSpec, load_scenario, scenario_from_dict

HEAD = 'name = "bad"\nball = [2.0, 0.0]\n'
BLUE = '[[robots]]\nteam = "blue"\npose = [-4.0, 0.0, 0.0]\n'


def _write(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "scene.toml"
    path.write_text(HEAD + body)
    return path


def _load_error(tmp_path: Path, body: str) -> str:
    path = _write(tmp_path, body)
    with pytest.raises(ValueError) as err:
        load_scenario(path)
    message = str(err.value)
    assert str(path) in message  # every load error names the file
    return message


@pytest.mark.parametrize("heading", ["nan", "inf", '"north"', "true"])
def test_bad_heading_is_refused_at_load_naming_the_entry(tmp_path, heading):
    body = BLUE + f'[[robots]]\nteam = "red"\nregion = [0.0, 1.0, 0.0, 1.0]\nheading = {heading}\n'
    message = _load_error(tmp_path, body)
    assert "robots[1].heading must be a finite number" in message


def test_nan_heading_never_reaches_the_poses(tmp_path):
    body = '[[robots]]\nteam = "blue"\nregion = [-1.0, 1.0, -1.0, 1.0]\nheading = nan\n'
    with pytest.raises(ValueError, match="heading"):
        soccer_env.parallel_env(scenario=load_scenario(_write(tmp_path, body)))


def test_pose_error_names_the_robot_index(tmp_path):
    message = _load_error(tmp_path, BLUE + '[[robots]]\nteam = "red"\npose = [1.0, "x", 0.0]\n')
    assert re.search(r"robots\[1\]\.pose must be 3 finite numbers", message)


@pytest.mark.parametrize("radius", ["true", "0.01", '"big"', "nan"])
def test_human_radius_error_names_the_human_index(tmp_path, radius):
    body = BLUE + f"[[humans]]\nposition = [3.0, 3.0]\nradius = {radius}\n"
    assert "humans[0].radius must be in [0.05, 3.0] m" in _load_error(tmp_path, body)


def test_missing_team_names_the_entry_instead_of_a_type_error(tmp_path):
    message = _load_error(tmp_path, BLUE + "[[robots]]\npose = [1.0, 1.0, 0.0]\n")
    assert "robots[1]: missing required key 'team'" in message


def test_toml_syntax_error_names_the_file(tmp_path):
    message = _load_error(tmp_path, BLUE + "[[robots]\nteam = \n")
    assert "not valid TOML" in message


def test_time_limit_true_is_not_one_second(tmp_path):
    assert "time_limit" in _load_error(tmp_path, "time_limit = true\n" + BLUE)


def test_human_active_must_be_a_bool():
    with pytest.raises(ValueError, match=r"human\.active must be true or false"):
        HumanSpec(position=(3.0, 3.0), active="no")


def test_behaviour_param_typo_gets_did_you_mean_at_load(tmp_path):
    body = BLUE + (
        '[[robots]]\nteam = "red"\npose = [2.0, 2.0, 0.0]\nbehaviour = "ball_chaser"\n'
        'params = { tier = "hard", agressiveness = 0.5 }\n'
    )
    message = _load_error(tmp_path, body)
    assert "robots[1].params" in message
    assert "'agressiveness'" in message and "Did you mean 'aggressiveness'?" in message


def test_human_behaviour_param_typo_gets_did_you_mean():
    with pytest.raises(ValueError, match=r"humans\[0\]\.params.*Did you mean 'speed'"):
        scenario_from_dict(
            {
                "name": "x",
                "robots": [{"team": "blue", "pose": [0.0, 0.0, 0.0]}],
                "humans": [{"position": [3.0, 3.0], "behaviour": "referee", "params": {"sped": 1}}],
            }
        )


def test_factories_check_param_names_against_the_constructor():
    with pytest.raises(ValueError, match="Did you mean 'distance'"):
        make_robot_behaviour("marker", distanse=1.0)
    with pytest.raises(ValueError, match="Did you mean 'speed'"):
        make_human_behaviour("referee", sped=1.0)
    with pytest.raises(ValueError, match=r"parameter 'x'\. Valid: \[\]"):
        make_robot_behaviour("idle", x=1)
    # Parameters passed on through **skill to the base class are accepted.
    make_robot_behaviour("marker", distance=1.0, tier="hard", aggressiveness=0.3)


def test_numpy_numbers_are_accepted_and_bools_are_not():
    h = HumanSpec(position=(np.float32(3.0), np.int64(2)), radius=np.float32(0.3))
    assert isinstance(h.radius, float) and h.position == (3.0, 2.0)
    with pytest.raises(ValueError, match=r"robot\.pose"):
        RobotSpec(team="blue", pose=(True, 0.0, 0.0))


def test_shared_hint_helpers():
    from soccer_env.validation import accepted_params, closest_hint, unknown_name_error

    assert closest_hint("crowdd", ["crowd", "inside"]) == " Did you mean 'crowd'?"
    assert closest_hint("zzz", ["crowd"]) == ""
    assert str(unknown_name_error("thing", "b", ["a", "bb"])) == (
        "unknown thing 'b'. Did you mean 'bb'? Valid: ['a', 'bb']"
    )

    class Base:
        def __init__(self, a: int = 0, b: int = 0) -> None: ...

    class Child(Base):
        def __init__(self, c: int = 0, **kw: int) -> None: ...

    assert accepted_params(Child) == {"a", "b", "c"}
    assert accepted_params(lambda **kw: None) is None
