"""Procedural scenario families with disjoint ``train`` / ``validation`` / ``test`` splits.

A *family* is a generator that draws a complete go-to-ball scenario (``blue_0`` is the
controlled robot) from a random generator; an *instance* is one draw, addressed by
``(family, split, index)``. Every placement is fixed in the instance (no spawn regions), so the
env's seed only drives noise and behaviours, and instance ``i`` is the same scene for every
controller evaluated on it (paired).

Splits are disjoint by construction: instance ``(f, s, i)`` is drawn from
``SeedSequence(ROOT_ENTROPY, spawn_key=(crc32(s), crc32(f), i, attempt))``, so no two
(split, family, index) triples share a stream. **``test`` is for reporting only**: nothing in the
project (no RL run, no baseline parameter, no default) is chosen by looking at it; tune on
``train``, select on ``validation``.

The families (see each generator's docstring): ``open_field``, ``static_clutter``, ``crowd``,
``sudden``, ``inside``, ``adversarial``, ``contested_ball``, ``mixed``. Every one places the robot
anywhere on the pitch with any heading and the ball in any direction from it, so no fixed
heading wins. Placements are checked: no two bodies overlap at the start, the ball lies outside
every body, everything lies on the pitch (``ValueError`` naming the body otherwise).
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from soccer_env.scenarios.families.layout import BALL_RADIUS, FIELD, ROBOT_RADIUS, Layout
from soccer_env.scenarios.families.mixed import mixed
from soccer_env.scenarios.families.opponents import adversarial, contested_ball
from soccer_env.scenarios.families.people import crowd, sudden
from soccer_env.scenarios.families.static import inside, open_field, static_clutter
from soccer_env.scenarios.spec import Scenario, check_scenario_fits, check_start_overlaps
from soccer_env.validation import closest_hint

SPLITS = ("train", "validation", "test")
ROOT_ENTROPY = 0x50CC_E12_6E4  # fixed: changing it changes every instance of every split
ATTEMPTS = 20  # draws per instance before giving up (a placement may fail; the retry is seeded)
TIME_LIMIT = 40.0  # s, every family: long enough to search the whole pitch


@dataclass(frozen=True)
class Family:
    """A named generator: ``build(layout)`` places the bodies of one instance."""

    name: str
    build: Callable[[Layout], None]
    time_limit: float = TIME_LIMIT

    @property
    def description(self) -> str:
        return " ".join((self.build.__doc__ or "").split())


@dataclass(frozen=True)
class Instance:
    """One drawn instance: its scenario and what the generator drew (``params``)."""

    family: str
    split: str
    index: int
    scenario: Scenario
    params: dict[str, Any] = field(default_factory=dict)


_FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family("open_field", open_field),
        Family("static_clutter", static_clutter),
        Family("crowd", crowd),
        Family("sudden", sudden),
        Family("inside", inside),
        Family("adversarial", adversarial),
        Family("contested_ball", contested_ball),
        Family("mixed", mixed),
    )
}


def family_names() -> tuple[str, ...]:
    """The family names, in report order."""
    return tuple(_FAMILIES)


def get_family(name: str) -> Family:
    """The family ``name``; ``ValueError`` with the closest name and the valid ones otherwise."""
    if name not in _FAMILIES:
        hint = closest_hint(name, _FAMILIES)
        raise ValueError(f"unknown scenario family {name!r}.{hint} Valid: {list(_FAMILIES)}")
    return _FAMILIES[name]


def _check_split(split: str) -> None:
    if split not in SPLITS:
        hint = closest_hint(split, SPLITS)
        raise ValueError(f"split must be one of {list(SPLITS)}, got {split!r}.{hint}")


def _check_index(index: int) -> int:
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or index < 0:
        raise ValueError(f"instance index must be an integer >= 0, got {index!r}")
    return int(index)


def _key(name: str) -> int:
    return zlib.crc32(name.encode("utf-8"))  # stable across processes and machines


def seed_sequence(family: str, split: str, index: int, attempt: int = 0) -> np.random.SeedSequence:
    """The stream instance ``index`` of ``family`` in ``split`` is drawn from."""
    get_family(family)
    _check_split(split)
    index = _check_index(index)
    return np.random.SeedSequence(
        ROOT_ENTROPY, spawn_key=(_key(split), _key(family), index, int(attempt))
    )


def instance_seed(family: str, split: str, index: int) -> int:
    """A 64-bit digest of the instance's stream (for display and disjointness checks)."""
    state = seed_sequence(family, split, index).generate_state(2, dtype=np.uint32)
    return int(state[0]) << 32 | int(state[1])


def draw_instance(family: str, split: str, index: int) -> Instance:
    """Instance ``index`` of ``family`` in ``split``, with what its generator drew."""
    fam = get_family(family)
    last: ValueError | None = None
    for attempt in range(ATTEMPTS):
        rng = np.random.default_rng(seed_sequence(family, split, index, attempt))
        lay = Layout(family, rng)
        try:
            fam.build(lay)
        except ValueError as exc:  # a placement that did not fit: draw again (seeded)
            last = exc
            continue
        lay.params["attempt"] = attempt
        scenario = Scenario(
            name=f"{family}-{split}-{int(index)}",
            robots=tuple(lay.robots),
            humans=tuple(lay.humans),
            ball=lay.ball,
            perception=lay.params.get("perception"),
            time_limit=fam.time_limit,
            description=f"{family} instance {index} of the {split} split: {fam.description}",
        )
        check_scenario_fits(scenario, FIELD)
        check_start_overlaps(scenario, ROBOT_RADIUS, BALL_RADIUS)
        return Instance(family, split, int(index), scenario, dict(lay.params))
    raise ValueError(
        f"family {family!r}: no valid placement for instance {index} of {split!r} in {ATTEMPTS} "
        f"draws (last: {last})"
    )


def make_instance(family: str, split: str, index: int) -> Scenario:
    """The scenario of instance ``index`` of ``family`` in ``split`` (deterministic)."""
    return draw_instance(family, split, index).scenario


__all__ = [
    "ROOT_ENTROPY",
    "SPLITS",
    "Family",
    "Instance",
    "draw_instance",
    "family_names",
    "get_family",
    "instance_seed",
    "make_instance",
    "seed_sequence",
]
