"""``EvalConfig``: values checked at construction (the message names the field), the CLI
generated from the fields (one option each, CLI-only defaults), and the resolution of suites."""

from __future__ import annotations

import dataclasses

import pytest

from agents.evaluation import EvalConfig, evaluate
from agents.evaluation.config import DEFAULT_SCENARIOS, build_parser, parse_config
from soccer_env.scenarios.families import family_names


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"episodes": 0}, "episodes"),
        ({"episodes": True}, "episodes"),
        ({"episodes": (1, 1)}, "distinct"),
        ({"instances": -1}, "instances"),
        ({"workers": 0}, "workers"),
        ({"base_seed": -3}, "base_seed"),
        ({"time_limit": 0.0}, "time_limit"),
        ({"split": "vaildation"}, "Did you mean 'validation'"),
        ({"perception": "hihg"}, "Did you mean 'high'"),
        ({"backend": "dask"}, "backend"),
        ({"video_format": "avi"}, "video_format"),
        ({"controllers": ()}, "controllers"),
        ({"controllers": "davg_lmpc"}, "controllers must be a sequence"),
        ({"suites": ("libary",)}, "suites"),
        ({"suites": ("generalisation",), "scenarios": ("paper_fig10",)}, "library suite"),
    ],
)
def test_bad_values_are_refused_at_construction(kw, message):
    with pytest.raises(ValueError, match=message):
        EvalConfig(**kw)


def test_every_cli_field_has_one_option_and_the_cli_defaults():
    parser = build_parser()
    dests = {a.dest for a in parser._actions if a.dest != "help"}
    cli_fields = {f.name for f in dataclasses.fields(EvalConfig) if f.metadata.get("cli", True)}
    assert dests == cli_fields
    assert "env_kwargs" not in dests  # Python-only
    cfg = parse_config([])
    assert cfg.records_path == "results/records.jsonl" and EvalConfig().records_path is None
    assert cfg.instances == 10 and EvalConfig().instances is None
    assert cfg.controllers == EvalConfig().controllers and cfg.progress is None


def test_cli_values_become_typed_fields():
    cfg = parse_config(
        [
            "--controllers", "random,straight_chaser", "--suite", "library",
            "--suite", "generalisation", "--families", "crowd,inside", "--episodes", "3",
            "--seed", "5", "--perception", "truth", "--no-progress", "--import", "m1",
            "--import", "m2", "--controller-kwargs", '{"random": {"seed_offset": 1}}',
        ]
    )  # fmt: skip
    assert cfg.controllers == ("random", "straight_chaser")
    assert cfg.suites == ("library", "generalisation") and cfg.families == ("crowd", "inside")
    assert cfg.episodes == 3 and cfg.base_seed == 5 and cfg.perception is None
    assert cfg.progress is False and cfg.imports == ("m1", "m2")
    assert cfg.scenario_names() == [*DEFAULT_SCENARIOS, "crowd", "inside"]
    (spec, _) = cfg.controller_specs()
    assert dict(spec.kwargs) == {"seed_offset": 1}


def test_scenario_resolution_and_kwargs_typos():
    assert EvalConfig().scenario_names() == list(DEFAULT_SCENARIOS)
    assert EvalConfig(families=("sudden",)).scenario_names() == ["sudden"]
    assert EvalConfig(suites=("generalisation",)).scenario_names() == list(family_names())
    with pytest.raises(ValueError, match="Did you mean 'straight_chaser'"):
        EvalConfig(
            controllers=("straight_chaser",), controller_kwargs={"straight_chasr": {}}
        ).controller_specs()


def test_evaluate_takes_only_a_config():
    with pytest.raises(TypeError, match="EvalConfig"):
        evaluate(["random"])  # type: ignore[arg-type]
