"""Controller registry: ``make(name, **kwargs)``, ``register(name, factory)``, ``available()``.

Built-in names: ``davg_lmpc``, ``davg_nmpc`` (the paper's baseline with the linear / nonlinear
cf-MPC), ``straight_chaser``, ``potential_field``, ``random``; and ``sb3:PATH`` for a saved
Stable-Baselines3 model, resolved lazily through ``agents.rl.policy.load_sb3_controller``;
``shield:NAME`` wraps controller ``NAME`` in :class:`agents.shield.SafetyShield` (keyword
``shield``: its config or a dict of fields, or ``shield_<field>=value``; the other keywords go to
``NAME``).
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Callable
from typing import Any

from agents.base import Controller

SB3_PREFIX = "sb3:"
SHIELD_PREFIX = "shield:"  # shield:<name>: <name> wrapped in agents.shield.SafetyShield


class ModelNotFoundError(FileNotFoundError, ValueError):
    """An ``sb3:PATH`` whose model file or folder does not exist."""


Factory = Callable[..., Controller]
_REGISTRY: dict[str, Factory] = {}


def register(name: str, factory: Factory, *, overwrite: bool = False) -> None:
    """Make ``factory(**kwargs) -> Controller`` available as ``make(name, **kwargs)``.

    :raises ValueError: on an empty name, a name starting with ``sb3:``, a non-callable factory,
        or an existing name without ``overwrite=True``.
    """
    if not isinstance(name, str) or not name or name.startswith((SB3_PREFIX, SHIELD_PREFIX)):
        raise ValueError(
            f"name must be a non-empty string not starting with 'sb3:' or 'shield:', got {name!r}"
        )
    if not callable(factory):
        raise ValueError(f"factory for {name!r} must be callable, got {factory!r}")
    if name in _REGISTRY and not overwrite:
        raise ValueError(f"controller {name!r} is already registered (pass overwrite=True)")
    _REGISTRY[name] = factory


def available() -> list[str]:
    """Registered names (sorted), plus the ``sb3:PATH`` pattern."""
    return [*sorted(_REGISTRY), f"{SB3_PREFIX}PATH", f"{SHIELD_PREFIX}NAME"]


def make(name: str, **kwargs: Any) -> Controller:
    """A new controller by registry name; its ``name`` attribute is set to ``name``.

    :raises ValueError: for an unknown name (listing the valid ones), or a factory that does not
        return a :class:`Controller`.
    """
    if isinstance(name, str) and name.startswith(SHIELD_PREFIX):
        ctrl = _make_shield(name[len(SHIELD_PREFIX) :], **kwargs)
    elif isinstance(name, str) and name.startswith(SB3_PREFIX):
        ctrl = _make_sb3(name[len(SB3_PREFIX) :], **kwargs)
    else:
        if name not in _REGISTRY:
            close = difflib.get_close_matches(str(name), list(_REGISTRY), n=1)
            hint = f" Did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"unknown controller {name!r}.{hint} Valid: {available()}")
        ctrl = _REGISTRY[name](**kwargs)
    if not isinstance(ctrl, Controller):
        raise ValueError(
            f"factory for {name!r} returned {type(ctrl).__name__}, not an agents.Controller"
        )
    ctrl.name = name
    return ctrl


def _make_shield(inner: str, shield: Any = None, **kwargs: Any) -> Controller:
    # ``shield``: a ShieldConfig or a dict of its fields, or its fields as ``shield_<field>``
    # keywords (hashable, for the evaluation's --controller-kwargs); the rest go to ``inner``.
    if not inner:
        raise ValueError("shield: needs a controller name, e.g. 'shield:straight_chaser'")
    from agents.shield import SafetyShield

    fields = {k[len("shield_") :]: kwargs.pop(k) for k in list(kwargs) if k.startswith("shield_")}
    if fields and shield is not None:
        raise ValueError("pass the shield's options either as shield= or as shield_<field>=")
    return SafetyShield(make(inner, **kwargs), fields or shield)


def _make_sb3(path: str, **kwargs: Any) -> Controller:
    if not path:
        raise ValueError("sb3: needs a model path, e.g. 'sb3:models/ppo_gotoball.zip'")
    try:
        policy = importlib.import_module("agents.rl.policy")
    except ModuleNotFoundError as exc:
        if exc.name not in ("agents.rl", "agents.rl.policy"):
            raise
        raise ValueError(
            f"cannot load {SB3_PREFIX}{path}: the RL controllers (agents.rl.policy) are not "
            "installed in this checkout"
        ) from None
    try:
        return policy.load_sb3_controller(path, **kwargs)
    except FileNotFoundError as exc:
        # Also a ValueError, the one error type of bad input at this boundary (the CLI reports
        # it cleanly), while staying the FileNotFoundError the RL loader raises.
        raise ModelNotFoundError(f"cannot load {SB3_PREFIX}{path}: {exc}") from exc


def _builtin() -> None:
    from agents.baseline import DAVGMPCController
    from agents.scripted import PotentialField, RandomController, StraightChaser

    def davg_lmpc(**kw: Any) -> Controller:
        return DAVGMPCController(**{"mpc_kind": "linear", **kw})

    def davg_nmpc(**kw: Any) -> Controller:
        return DAVGMPCController(**{"mpc_kind": "nonlinear", **kw})

    register("davg_lmpc", davg_lmpc)
    register("davg_nmpc", davg_nmpc)
    register("straight_chaser", StraightChaser)
    register("potential_field", PotentialField)
    register("random", RandomController)


_builtin()
