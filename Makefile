# Each target does its own set-up: a virtualenv in .venv with the project and all extras.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: eval test test-floors test-public-api lint bench clean

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# CPU build of torch first: an unpinned torch (from stable-baselines3) would pull a CUDA build.
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q -e ".[all]"
	touch $(STAMP)

# The main job: the baseline, the scripted controllers, the committed RL models and the SAC model
# under the cf-MPC safety shield on the library (6 scenes x 20 paired seeds) and on the
# generalisation benchmark's test split (8 families x 10 paired instances). test is for reporting
# only: tune on train, select on validation.
CONTROLLERS := davg_lmpc,davg_nmpc,straight_chaser,potential_field,random,sb3:models/gotoball_ppo,sb3:models/gotoball_sac,shield:sb3:models/gotoball_sac

eval: $(STAMP)
	$(PY) -m scripts.evaluate --workers 2 --overwrite --suite library,generalisation --split test \
		--instances 10 --controllers $(CONTROLLERS) --out results/report.md

test: $(STAMP)
	$(PY) -m pytest -q -n 2

# The world, env and MPC tests with every private-API fast path switched off (pymunk's C
# bindings in soccer_env.sim.pymunk_fastpath, OSQP's compiled solver object in planners.mpc.qp_solver):
# the public-API fallbacks, which tests/soccer_env/test_pymunk_fastpath.py and
# tests/planners/test_mpc_fallbacks.py also compare bit for bit with the fast paths (~20 s).
test-public-api: $(STAMP)
	HUMANOID_SOCCER_PUBLIC_API=1 $(PY) -m pytest -q -n 2 tests/soccer_env/test_world.py \
		tests/soccer_env/test_env.py tests/planners/test_mpc_api.py tests/planners/test_mpc_tracking.py

# The core tests (the MPC, DAVG, world, env and API tests) in a second venv with pyproject's floors
# pinned and no torch/cvxpy/casadi; .ci/run runs it last. The venv is reused while the floors and
# pyproject.toml are unchanged (FLOORS_FRESH=1 rebuilds it): ~2.5 min reused, ~5 min fresh here.
test-floors:
	bash scripts/ci_floors.sh

# Style and types; .ci/run runs it before the tests. mypy checks soccer_env, planners and agents
# ([tool.mypy] in pyproject.toml).
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

bench: $(STAMP)
	$(PY) -m scripts.benchmark all

clean:
	rm -rf $(VENV) build *.egg-info
