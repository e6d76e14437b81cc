#!/usr/bin/env bash
# Floors check: a second virtualenv with the core dependencies pinned at the floors that
# pyproject.toml declares, then the core tests (tests/soccer_env, tests/planners) in it.
# Keep FLOORS below in step with pyproject.toml's `dependencies`.
# Usage: bash scripts/ci_floors.sh   (FLOORS_VENV=path to choose where the venv goes)
set -euo pipefail
cd "$(dirname "$0")/.."
export SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy MPLBACKEND=Agg

VENV="${FLOORS_VENV:-${TMPDIR:-/tmp}/hsp-floors-venv}"
FLOORS=(
    "numpy==1.25.0"      # Generator.spawn
    "scipy==1.15.0"      # stats.bootstrap(rng=...)
    "pymunk==7.0.0"      # Space.on_collision
    "gymnasium==1.0.0"   # the 1.0 API (reset/step signatures, registry)
    "pettingzoo==1.24.2" # pettingzoo.test.parallel_seed_test(num_cycles=)
    "osqp==1.0.3"        # osqp.SolverStatus (1.0.2, yanked), solve(raise_error=)
)
# What the core tests import besides the core: stable-baselines3's env checker, the render test's
# pygame, the planner oracles' cvxpy and casadi, and the test tools.
TEST_DEPS=("stable-baselines3>=2.4" "pygame-ce>=2.4" "cvxpy>=1.5" "casadi>=3.6"
    "pytest>=8" "pytest-xdist>=3.5" "hypothesis>=6.100")

start=$(date +%s)
rm -rf "$VENV"
python3 -m venv "$VENV"
PY="$VENV/bin/python"
# --no-compile: byte-compiling torch's thousands of modules is most of an install's time, and a
# test run compiles only what it imports.
PIP=("$PY" -m pip install -q --no-compile)
# CPU build of torch first (stable-baselines3 would otherwise pull a CUDA build).
"${PIP[@]}" torch==2.13.0
"${PIP[@]}" "${FLOORS[@]}" "${TEST_DEPS[@]}" -e .
# Fail if the resolver moved a floor (a test dependency that needs a newer core release).
"$PY" - "${FLOORS[@]}" <<'EOF'
import sys
from importlib.metadata import version

bad = [f"{p}: want {v}, have {version(n)}" for p, v in (s.split("==") for s in sys.argv[1:])
       for n in [p] if version(n) != v]
if bad:
    sys.exit("floors not installed as pinned: " + "; ".join(bad))
EOF
echo "floors venv ready in $(($(date +%s) - start)) s; core tests:"
# The env benchmark's smoke test needs mpe2 (the bench extra's peer, not a core dependency, and
# itself needing a newer pettingzoo): the one test left out here.
"$PY" -m pytest -q -n 2 -p no:cacheprovider tests/soccer_env tests/planners \
    --deselect tests/soccer_env/test_scripts_smoke.py::test_env_benchmark_prints_ratio
