#!/usr/bin/env bash
# Floors check (part of .ci/run): a second virtualenv with the core dependencies pinned at the
# floors that pyproject.toml declares, then the core tests in it (CORE_TESTS below). No torch,
# stable-baselines3, cvxpy or casadi: SB3's env checker skips here and runs in the main venv.
# Keep FLOORS below in step with pyproject.toml's `dependencies`.
#
# The venv is reused while its key (floors, test tools, pyproject.toml, Python) is unchanged, and
# rebuilt otherwise (FLOORS_FRESH=1 forces a rebuild). Measured on this 2-core host under a load
# of ~9 (2026-12-18): installs 213 s fresh, 28 s reused; tests ~105 s with -n 2.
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
# What the core tests import besides the core: the render tests' pygame and the test tools.
TEST_DEPS=("pygame-ce>=2.4" "pytest>=8" "pytest-xdist>=3.5" "hypothesis>=6.100")
# The core tests: what calls the floors' APIs (OSQP in the MPC tests, pymunk's world and its
# private fast path, gymnasium's and PettingZoo's API checkers, numpy's Generator.spawn in the
# perception, the scenario files), not every test of the core: the property and scaling sweeps
# (pure numpy, same calls as the tests here) and the oracles (cvxpy, casadi) run in the main
# venv only.
CORE_TESTS=(
    tests/planners
    --ignore tests/planners/test_mpc_oracles.py
    --ignore tests/planners/test_davg_properties.py
    --ignore tests/planners/test_davg_scaling.py
    tests/soccer_env/test_world.py
    tests/soccer_env/test_pymunk_fastpath.py
    tests/soccer_env/test_env.py
    tests/soccer_env/test_env_api.py
    tests/soccer_env/test_perception_stats.py
    tests/soccer_env/test_scenarios.py
)

start=$(date +%s)
PY="$VENV/bin/python"
key="$(printf '%s\n' "${FLOORS[@]}" "${TEST_DEPS[@]}" "$(python3 --version)" | cat - pyproject.toml \
    | sha256sum | cut -d' ' -f1)"
if [[ "${FLOORS_FRESH:-0}" != 1 && -x "$PY" && "$(cat "$VENV/.floors-key" 2>/dev/null)" == "$key" ]]
then
    # Same floors: only point the editable install at this checkout (a fresh clone moves it).
    "$PY" -m pip install -q --no-compile --no-deps -e .
    echo "floors venv reused ($VENV)"
else
    rm -rf "$VENV"
    python3 -m venv "$VENV"
    "$PY" -m pip install -q --no-compile "${FLOORS[@]}" "${TEST_DEPS[@]}" -e .
    # Fail if the resolver moved a floor (a test dependency that needs a newer core release).
    "$PY" - "${FLOORS[@]}" <<'EOF'
import sys
from importlib.metadata import version

bad = [f"{p}: want {v}, have {version(n)}" for p, v in (s.split("==") for s in sys.argv[1:])
       for n in [p] if version(n) != v]
if bad:
    sys.exit("floors not installed as pinned: " + "; ".join(bad))
EOF
    echo "$key" >"$VENV/.floors-key"
fi
echo "floors venv ready in $(($(date +%s) - start)) s; core tests:"
"$PY" -m pytest -q -n 2 -p no:cacheprovider "${CORE_TESTS[@]}"
echo "floors check: $(($(date +%s) - start)) s"
