"""What an evaluation runs on: the three suites and how a task's scenario is built.

- ``library``: a named scenario of :func:`soccer_env.scenarios.get_scenario`; episode ``e`` is one
  seeded draw of its spawn regions.
- ``generalisation``: a procedural family of :mod:`soccer_env.scenarios.families`; episode ``e`` is
  the fully placed instance ``make_instance(family, split, e)`` (a new layout per episode).
- ``files``: scenarios loaded from TOML files (``--scenario-file``), evaluated like the library.

Workers rebuild a task's scenario from its names and the run settings alone (file paths, not
pickled scenarios), so every backend gives the same records.
"""

from __future__ import annotations

import dataclasses
import difflib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

LIBRARY = "library"
GENERALISATION = "generalisation"
FILES = "files"
SUITES = (LIBRARY, GENERALISATION, FILES)
#: The suites ``--suite`` selects (``files`` comes from ``--scenario-file``).
SELECTABLE = (LIBRARY, GENERALISATION)


def family_names() -> tuple[str, ...]:
    from soccer_env.scenarios import families

    return tuple(families.family_names())


def splits() -> tuple[str, ...]:
    from soccer_env.scenarios import families

    return tuple(families.SPLITS)


def check_split(split: str) -> str:
    valid = splits()
    if split not in valid:
        close = difflib.get_close_matches(str(split), valid, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"unknown split {split!r}.{hint} Valid: {list(valid)}")
    return split


def expand_scenario_files(paths: Iterable[str | Path]) -> tuple[str, ...]:
    """The TOML files named by ``paths`` (a file, or a folder: its ``*.toml`` sorted by name).

    :raises ValueError: a path that does not exist, a folder without ``*.toml`` files, a file not
        ending in ``.toml``, or the same file twice.
    """
    out: list[str] = []
    for given in paths:
        p = Path(given)
        if p.is_dir():
            found = sorted(p.glob("*.toml"))
            if not found:
                raise ValueError(f"--scenario-file: folder {str(given)!r} has no *.toml files")
            out += [str(f) for f in found]
        elif p.is_file():
            if p.suffix.lower() != ".toml":
                raise ValueError(f"--scenario-file: {str(given)!r} is not a .toml file")
            out.append(str(p))
        else:
            raise ValueError(f"--scenario-file: no such file or folder {str(given)!r}")
    resolved = [str(Path(f).resolve()) for f in out]
    dup = sorted({f for f in resolved if resolved.count(f) > 1})
    if dup:
        raise ValueError(f"--scenario-file: {dup[0]!r} is given more than once")
    return tuple(out)


def load_scenario_files(files: Sequence[str]) -> dict[str, Any]:
    """``{scenario name: Scenario}`` of the TOML ``files`` (already expanded), in file order.

    :raises ValueError: a file that does not load (naming it), two files with the same scenario
        name, or a name that is also a library scenario or a generalisation family.
    """
    from soccer_env.scenarios import available_scenarios, load_scenario

    library, fams = set(available_scenarios()), set(family_names())
    out: dict[str, Any] = {}
    where: dict[str, str] = {}
    for f in files:
        try:
            sc = load_scenario(f)
        except OSError as exc:
            raise ValueError(f"--scenario-file {f!r}: cannot read it ({exc})") from exc
        except Exception as exc:  # TOML syntax or scenario validation
            raise ValueError(f"--scenario-file {f!r}: {type(exc).__name__}: {exc}") from exc
        if sc.name in out:
            raise ValueError(
                f"--scenario-file: scenario name {sc.name!r} appears in both {where[sc.name]!r} "
                f"and {f!r}; scenario names must be distinct"
            )
        if sc.name in library:
            raise ValueError(
                f"--scenario-file {f!r}: scenario name {sc.name!r} is a library scenario; rename it"
            )
        if sc.name in fams:
            raise ValueError(
                f"--scenario-file {f!r}: scenario name {sc.name!r} is a generalisation family; "
                "rename it"
            )
        out[sc.name] = sc
        where[sc.name] = f
    return out


def with_ball_known(perception: Any) -> Any:
    """``perception`` with the ball's true position reported to every robot: a preset name
    becomes ``{"preset": name, "ball_known": True}``, a dict gets ``ball_known: True``, a
    ``PerceptionConfig`` is replaced; ``None`` (ground truth: the ball is always seen) stays."""
    if perception is None:
        return None
    if isinstance(perception, str):
        return {"preset": perception, "ball_known": True}
    if isinstance(perception, Mapping):
        return {**dict(perception), "ball_known": True}
    if dataclasses.is_dataclass(perception) and not isinstance(perception, type):
        return dataclasses.replace(perception, ball_known=True)
    raise ValueError(
        f"perception must be None, a preset name, a dict or a PerceptionConfig, got {perception!r}"
    )


def check_perception(perception: Any, ball_known: bool = False) -> None:
    """``ValueError`` (naming the closest preset or field) unless the env accepts ``perception``
    (after :func:`with_ball_known` when ``ball_known``)."""
    from soccer_env.perception import PerceptionConfig

    value = with_ball_known(perception) if ball_known else perception
    if value is None or isinstance(value, PerceptionConfig):
        return
    if isinstance(value, str):
        PerceptionConfig.preset(value)
    elif isinstance(value, Mapping):
        PerceptionConfig.from_dict(dict(value))
    else:
        raise ValueError(f"perception must be None, a preset name or a dict, got {value!r}")


class ScenarioSource:
    """Classifies scenario names into suites and builds a task's :class:`Scenario` from the run
    settings (the ``files`` are loaded once, lazily)."""

    def __init__(self, split: str, scenario_files: Sequence[str] = ()) -> None:
        self.split = split
        self.scenario_files = tuple(scenario_files)
        self._files: dict[str, Any] | None = None

    @property
    def files(self) -> dict[str, Any]:
        if self._files is None:
            self._files = load_scenario_files(self.scenario_files) if self.scenario_files else {}
        return self._files

    def suite_of(self, name: str) -> str:
        if name in family_names():
            return GENERALISATION
        if name in self.files:
            return FILES
        return LIBRARY

    def scenario(self, suite: str, name: str, episode: int) -> Any:
        """The scenario episode ``episode`` of ``name`` runs on (before run-level overrides)."""
        if suite == GENERALISATION:
            from soccer_env.scenarios.families import make_instance

            return make_instance(name, self.split, int(episode))
        if suite == FILES:
            if name not in self.files:
                raise ValueError(f"scenario {name!r} is in none of the files {self.scenario_files}")
            return self.files[name]
        if suite == LIBRARY:
            from soccer_env.scenarios import get_scenario

            return get_scenario(name)
        raise ValueError(f"unknown suite {suite!r}; valid: {list(SUITES)}")

    def check(self, names: Sequence[str]) -> None:
        """``ValueError`` for a name that is no library scenario, family or file scenario
        (listing them all, with the closest match)."""
        from soccer_env.scenarios import available_scenarios

        library = available_scenarios()
        valid = [*library, *family_names(), *self.files]
        for name in names:
            if name not in valid:
                close = difflib.get_close_matches(str(name), valid, n=1)
                hint = f" Did you mean {close[0]!r}?" if close else ""
                raise ValueError(
                    f"unknown scenario {name!r}.{hint} Library: {library}; generalisation "
                    f"families: {list(family_names())}; from files: {list(self.files)}"
                )


def apply_overrides(scenario: Any, time_limit: float | None, ball_known: bool) -> Any:
    """The run-level overrides on a scenario: the time limit, and ``ball_known`` merged into the
    scenario's own perception override (if it has one; the env's is merged by the caller)."""
    if time_limit is not None:
        scenario = dataclasses.replace(scenario, time_limit=float(time_limit))
    if ball_known and scenario.perception is not None:
        scenario = dataclasses.replace(scenario, perception=with_ball_known(scenario.perception))
    return scenario
