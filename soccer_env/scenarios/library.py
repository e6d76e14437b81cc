"""The scenario registry: the named scenarios shipped as TOML in ``data/``, plus user ones."""

from __future__ import annotations

from pathlib import Path

from soccer_env.scenarios.spec import Scenario, load_scenario
from soccer_env.validation import closest_hint

DATA = Path(__file__).with_name("data")
_REGISTRY: dict[str, Scenario] = {}


def _load_builtin() -> None:
    if not _REGISTRY:
        for path in sorted(DATA.glob("*.toml")):
            scenario = load_scenario(path)
            _REGISTRY[scenario.name] = scenario


def register_scenario(scenario: Scenario, *, overwrite: bool = False) -> None:
    """Make ``scenario`` available by its name to :func:`get_scenario` and the envs."""
    _load_builtin()
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario must be a Scenario, got {type(scenario).__name__}")
    if scenario.name in _REGISTRY and not overwrite:
        raise ValueError(f"scenario {scenario.name!r} already registered (pass overwrite=True)")
    _REGISTRY[scenario.name] = scenario


def available_scenarios() -> list[str]:
    _load_builtin()
    return sorted(_REGISTRY)


def get_scenario(name: str) -> Scenario:
    """The registered scenario ``name``; ``ValueError`` listing the available ones otherwise."""
    _load_builtin()
    if name not in _REGISTRY:
        hint = closest_hint(name, _REGISTRY)
        raise ValueError(f"unknown scenario {name!r}.{hint} Available: {sorted(_REGISTRY)}")
    return _REGISTRY[name]


def resolve_scenario(value: str | Scenario | dict | None, default: str) -> Scenario:
    """A Scenario from a name, a Scenario, a dict of scenario data or None (``default``)."""
    from soccer_env.scenarios.spec import scenario_from_dict

    if value is None:
        return get_scenario(default)
    if isinstance(value, Scenario):
        return value
    if isinstance(value, str):
        return get_scenario(value)
    if isinstance(value, dict):
        return scenario_from_dict(value)
    raise ValueError(f"scenario must be a name, a Scenario or a dict, got {type(value).__name__}")
