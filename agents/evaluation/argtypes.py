"""``argparse`` value types of the evaluation CLI: each rejects a bad value with a usage error
(exit status 2, "did you mean" for names) before anything runs or any file is touched."""

from __future__ import annotations

import argparse
import difflib
import math

from agents.evaluation.suites import SELECTABLE


def csv_list(value: str) -> list[str]:
    return [v.strip() for v in value.split(",") if v.strip()]


def _choice_error(what: str, value: str, valid: list[str]) -> argparse.ArgumentTypeError:
    close = difflib.get_close_matches(value, valid, n=1)
    hint = f" Did you mean {close[0]!r}?" if close else ""
    return argparse.ArgumentTypeError(f"unknown {what} {value!r}.{hint} Valid: {valid}")


def suites_arg(value: str) -> list[str]:
    out = csv_list(value)
    for v in out:
        if v not in SELECTABLE:
            raise _choice_error("suite", v, list(SELECTABLE))
    return out


def _splits() -> list[str]:
    from soccer_env.scenarios.families import SPLITS

    return list(SPLITS)


def split_arg(value: str) -> str:
    if value not in _splits():
        raise _choice_error("split", value, _splits())
    return value


def families_arg(value: str) -> list[str]:
    from soccer_env.scenarios.families import family_names

    out = csv_list(value)
    if not out:
        raise argparse.ArgumentTypeError("--families needs at least one family name")
    for v in out:
        if v not in family_names():
            raise _choice_error("family", v, list(family_names()))
    return out


TRUTH = ("truth", "None")


def perception_arg(value: str) -> str | None:
    from soccer_env.perception import PRESETS

    if value in TRUTH:
        return None
    if value not in PRESETS:
        raise _choice_error("perception preset", value, [*PRESETS, "truth"])
    return value


def _int_at_least(low: int):
    """An argparse type: an integer >= ``low``."""

    def parse(value: str) -> int:
        try:
            n = int(value)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected an integer >= {low}, got {value!r}"
            ) from None
        if n < low:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {n}")
        return n

    return parse


positive_int = _int_at_least(1)
seed_arg = _int_at_least(0)


def time_limit_arg(value: str) -> float:
    try:
        t = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected seconds > 0, got {value!r}") from None
    if not math.isfinite(t) or t <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds > 0, got {value}")
    return t
