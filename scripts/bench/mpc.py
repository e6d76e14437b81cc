"""cf-MPC solve time in Table II's layout: ours (OSQP) vs cvxpy and CasADi + IPOPT, same problems.

For each horizon N, an LMPC closed loop over the model tracks a curved reference past two
obstacles (R = 0.4 m, 0.15 m off the reference); every tick's problem (x0, x_ref, u_ref,
obstacles) is recorded, and each route then solves that same sequence, warm-starting from its own
previous solution shifted by one step:

* LMPC, ours: :class:`planners.mpc.LinearMPC` (OSQP set up once, updated each tick).
* LMPC, cvxpy: the same QP as a build-once ``cp.Parameter`` problem (DPP), solved by OSQP with
  the same tolerances, or CLARABEL; time = wall-clock of setting parameters + ``solve``.
* NMPC, ours: :class:`planners.mpc.NonlinearMPC` (SQP on OSQP, to ``sqp_tol``) and its real-time
  mode (one SQP iteration).
* NMPC, CasADi + IPOPT: ``nlpsol`` built once with parameters, solved per tick from the shifted
  previous IPOPT solution, primal and dual (``warm_start_init_point``, small ``mu_init``), to
  ``tol = constr_viol_tol = dual_inf_tol = compl_inf_tol = sqp_kkt_tol``: the same tolerance
  class as our SQP's KKT test (IPOPT lands ~5e-5 relative from the exact optimum there, our
  SQP ~1e-6). The speed-ups are against this row; IPOPT with its defaults (tol 1e-8, primal
  warm start only) is printed below it for reference.

Times include each route's per-tick Python work (linearisation, parameter values). Medians in ms.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from planners.models import jacobians, rollout, step
from planners.mpc import LinearMPC, MPCConfig, NonlinearMPC
from planners.mpc.base import unwrap_reference

PAPER_LMPC = {5: 0.65, 10: 0.88, 15: 1.1, 20: 1.4}  # ms, Table II (Gurobi)
PAPER_NMPC = {5: 4.2, 10: 15.8, 15: 40.6, 20: 84.6}  # ms, Table II (SNOPT)
IPOPT_ROW = "NMPC CasADi+IPOPT"  # tol = sqp_kkt_tol, primal + dual warm start
IPOPT_DEFAULT_ROW = "  IPOPT defaults (1e-8)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--horizons", type=int, nargs="+", default=[5, 10, 15, 20])
    parser.add_argument("--ticks", type=int, default=60, help="closed-loop ticks per horizon")
    parser.add_argument("--repeats", type=int, default=3, help="passes over the recorded ticks")
    parser.add_argument("--cvxpy-solver", choices=["OSQP", "CLARABEL"], default="OSQP")
    parser.add_argument("--no-ipopt", action="store_true", help="skip the CasADi + IPOPT route")
    parser.add_argument(
        "--clock",
        choices=["wall", "cpu"],
        default="wall",
        help="wall: perf_counter; cpu: the calling thread's CPU time, steadier on a shared "
        "machine but blind to work on other threads",
    )


def scenario(n: int, ticks: int, cfg: MPCConfig) -> list[tuple[np.ndarray, ...]]:
    """Record the per-tick problems of an LMPC closed loop (two obstacles near the path)."""
    u_ref = np.tile([0.8, 0.0, 0.15], (ticks + n, 1))
    x_ref = rollout(np.zeros(3), u_ref, cfg.dt)
    obs = []
    for t in (ticks // 4, ticks // 2):
        th = x_ref[t, 2]
        obs.append([*(x_ref[t, :2] + 0.15 * np.array([-np.sin(th), np.cos(th)])), 0.4])
    obstacles = np.array(obs)
    mpc = LinearMPC(cfg)
    x = np.array([0.0, 0.2, 0.1])
    problems = []
    for t in range(ticks):
        p = (x.copy(), x_ref[t : t + n + 1], u_ref[t : t + n], obstacles)
        problems.append(p)
        x = step(x, mpc.solve(*p).command, cfg.dt)
    return problems


_CLOCK = {"wall": time.perf_counter, "cpu": time.thread_time}


def time_ours(mpc, problems, clock=time.perf_counter) -> tuple[np.ndarray, np.ndarray]:
    times, costs = [], []
    for p in problems:
        t0 = clock()
        sol = mpc.solve(*p)
        times.append(clock() - t0)
        costs.append(sol.cost)
    return np.array(times), np.array(costs)


class CvxpyLMPC:
    """The LMPC QP as a build-once DPP problem (independent of ``planners.mpc``'s QP code)."""

    def __init__(self, cfg: MPCConfig, n_obs: int, solver: str) -> None:
        import cvxpy as cp

        self.cp, self.cfg, self.solver = cp, cfg, solver
        n = cfg.horizon
        self.x = cp.Variable((n, 3))  # X_1..X_N
        self.u = cp.Variable((n, 3))
        self.delta = cp.Variable(n_obs)
        self.a = [cp.Parameter((3, 3)) for _ in range(n)]
        self.b = [cp.Parameter((3, 3)) for _ in range(n)]
        self.c = cp.Parameter((n, 3))
        self.xr = cp.Parameter((n, 3))
        self.nrm = [cp.Parameter((n, 2)) for _ in range(n_obs)]
        self.rhs = [cp.Parameter(n) for _ in range(n_obs)]
        lq = np.linalg.cholesky(cfg.Q_matrix + 1e-12 * np.eye(3)).T
        lr = np.linalg.cholesky(cfg.R_matrix + 1e-12 * np.eye(3)).T
        cons = [self.delta >= 0, self.u >= np.array(cfg.u_min), self.u <= np.array(cfg.u_max)]
        cons.append(self.x[0] == self.b[0] @ self.u[0] + self.c[0])
        for k in range(1, n):
            cons.append(self.x[k] == self.a[k] @ self.x[k - 1] + self.b[k] @ self.u[k] + self.c[k])
        for j in range(n_obs):
            lhs = cp.multiply(self.nrm[j][:, 0], self.x[:, 0])
            lhs += cp.multiply(self.nrm[j][:, 1], self.x[:, 1])
            cons.append(lhs + self.delta[j] >= self.rhs[j])
        cost = cp.sum_squares((self.x - self.xr) @ lq.T) + cp.sum_squares(self.u @ lr.T)
        cost += cfg.rho * cp.sum_squares(self.delta)
        self.prob = cp.Problem(cp.Minimize(cost), cons)
        assert self.prob.is_dpp()

    def solve(self, x0, x_ref, u_ref, obstacles) -> float:
        cfg, n = self.cfg, self.cfg.horizon
        xr = unwrap_reference(x0, x_ref)
        a, b = jacobians(xr[:n], u_ref, cfg.dt)
        c = step(xr[:n], u_ref, cfg.dt) - np.einsum("kij,kj->ki", a, xr[:n])
        c -= np.einsum("kij,kj->ki", b, u_ref)
        c[0] += a[0] @ x0
        for k in range(n):
            self.a[k].value, self.b[k].value = a[k], b[k]
        self.c.value, self.xr.value = c, xr[1:]
        for j, (ox, oy, rad) in enumerate(obstacles):
            v = xr[1:, :2] - [ox, oy]
            nv = np.linalg.norm(v, axis=1, keepdims=True)
            nrm = v / np.maximum(nv, 1e-9)
            self.nrm[j].value = nrm
            self.rhs[j].value = rad + nrm @ np.array([ox, oy])
        # DPP: the problem is canonicalised once; SCIPY is the backend cvxpy picks for it anyway.
        kw = {"warm_start": True, "canon_backend": self.cp.SCIPY_CANON_BACKEND}
        if self.solver == "OSQP":
            kw.update(
                eps_abs=cfg.osqp_eps_abs,
                eps_rel=cfg.osqp_eps_rel,
                polishing=False,
                check_termination=cfg.osqp_check_termination,
            )
        self.prob.solve(solver=self.solver, **kw)
        # The cvxpy objective omits nothing here; headings of the reference were unwrapped.
        return float(self.prob.value)


class IpoptNMPC:
    """The NMPC NLP with CasADi ``nlpsol`` (IPOPT), built once with the data as parameters."""

    def __init__(
        self, cfg: MPCConfig, n_obs: int, tol: float | None = None, warm_duals: bool = False
    ) -> None:
        import casadi as ca

        n, dt = cfg.horizon, cfg.dt
        self.cfg, self.n_obs = cfg, n_obs
        w = ca.SX.sym("w", 6 * n + n_obs)  # X_1..X_N, u_0..u_{N-1}, delta
        p = ca.SX.sym("p", 3 + 3 * n + 3 * n_obs)  # x0, X_r,1..N, obstacles
        xs = ca.reshape(w[: 3 * n], 3, n)
        us = ca.reshape(w[3 * n : 6 * n], 3, n)
        dl = w[6 * n :]
        x0, xr = p[:3], ca.reshape(p[3 : 3 + 3 * n], 3, n)
        ob = ca.reshape(p[3 + 3 * n :], 3, n_obs)
        q, r = ca.DM(cfg.Q_matrix), ca.DM(cfg.R_matrix)
        g, f, prev = [], 0, x0
        for k in range(n):
            th = prev[2]
            nxt = prev + ca.vertcat(
                (ca.cos(th) * us[0, k] - ca.sin(th) * us[1, k]) * dt,
                (ca.sin(th) * us[0, k] + ca.cos(th) * us[1, k]) * dt,
                us[2, k] * dt,
            )
            g.append(xs[:, k] - nxt)
            e = xs[:, k] - xr[:, k]
            f += ca.mtimes([e.T, q, e]) + ca.mtimes([us[:, k].T, r, us[:, k]])
            prev = xs[:, k]
        for j in range(n_obs):
            for k in range(n):
                g.append(
                    (xs[0, k] - ob[0, j]) ** 2 + (xs[1, k] - ob[1, j]) ** 2 + dl[j] - ob[2, j] ** 2
                )
            f += cfg.rho * dl[j] ** 2
        self.n_eq = 3 * n
        opts: dict = {"print_level": 0, "sb": "yes"}
        if tol is not None:
            # Same tolerance class as our SQP's KKT test: IPOPT's scaled NLP error and its
            # unscaled infeasibility / stationarity / complementarity limits.
            opts.update(tol=tol, constr_viol_tol=tol, dual_inf_tol=tol, compl_inf_tol=tol)
        if warm_duals:
            opts.update(warm_start_init_point="yes", mu_init=1e-4)
        self.warm_duals = warm_duals
        self.solver = ca.nlpsol(
            "nmpc",
            "ipopt",
            {"x": w, "p": p, "f": f, "g": ca.vertcat(*g)},
            {"print_time": False, "ipopt": opts},
        )
        self.lbg = np.concatenate((np.zeros(3 * n), np.zeros(n * n_obs)))
        self.ubg = np.concatenate((np.zeros(3 * n), np.full(n * n_obs, np.inf)))
        self.lbw = np.concatenate((np.full(3 * n, -np.inf), np.tile(cfg.u_min, n), np.zeros(n_obs)))
        self.ubw = np.concatenate(
            (np.full(3 * n, np.inf), np.tile(cfg.u_max, n), np.full(n_obs, np.inf))
        )
        self.prev_u: np.ndarray | None = None
        self.prev_lam: tuple[np.ndarray, np.ndarray] | None = None

    def solve(self, x0, x_ref, u_ref, obstacles) -> float:
        cfg, n = self.cfg, self.cfg.horizon
        xr = unwrap_reference(x0, x_ref)
        if self.prev_u is None:
            u0 = np.clip(u_ref, cfg.u_min, cfg.u_max)
        else:
            u0 = np.concatenate((self.prev_u[1:], self.prev_u[-1:]))
        xi = rollout(x0, u0, cfg.dt)
        d2 = ((xi[1:, None, :2] - obstacles[None, :, :2]) ** 2).sum(axis=2).min(axis=0)
        w0 = np.concatenate((xi[1:].ravel(), u0.ravel(), np.maximum(obstacles[:, 2] ** 2 - d2, 0)))
        p = np.concatenate((x0, xr[1:].ravel(), obstacles.ravel()))
        kw = {}
        if self.warm_duals and self.prev_lam is not None:
            kw = {"lam_x0": self.prev_lam[0], "lam_g0": self.prev_lam[1]}
        res = self.solver(x0=w0, p=p, lbg=self.lbg, ubg=self.ubg, lbx=self.lbw, ubx=self.ubw, **kw)
        self.prev_u = np.array(res["x"]).ravel()[3 * n : 6 * n].reshape(n, 3)
        if self.warm_duals:
            self.prev_lam = (self._shift(res["lam_x"], 0), self._shift(res["lam_g"], 1))
        return float(res["f"])

    def _shift(self, lam, which: int) -> np.ndarray:
        """Multipliers advanced one step, like the primal warm start (last stage repeated)."""
        n, k = self.cfg.horizon, self.n_obs
        v = np.array(lam).ravel()
        out = v.copy()
        if which == 0:  # bounds on w = X (3N) | u (3N) | delta
            blocks = [(0, 3), (3 * n, 3)]
        else:  # g = dynamics (3N) | collision (N per obstacle)
            blocks = [(0, 3)] + [(3 * n + j * n, 1) for j in range(k)]
        for start, width in blocks:
            seg = v[start : start + n * width].reshape(n, width)
            out[start : start + (n - 1) * width] = seg[1:].ravel()
        return out


def qp_profile(mpc, problems, clock=time.perf_counter) -> dict[str, float]:
    """Per-tick QP detail of one of our MPCs, in a separate pass (its timings are not the
    table's): QPs per tick, ADMM iterations per QP, OSQP's own C solve time per QP
    (``info.solve_time``), the time of our OSQP calls (update + warm start + solve, wall or
    cpu clock) and the rest of the tick, i.e. the Python work around OSQP."""
    qp = mpc._qp
    acc = {"qp": 0, "admm": 0, "c_solve": 0.0, "osqp_calls": 0.0, "tick": 0.0}

    def timed(name, fn):
        def wrapper(*a, **k):
            t0 = clock()
            out = fn(*a, **k)
            acc["osqp_calls"] += clock() - t0
            if name == "solve":
                acc["qp"] += 1
                acc["admm"] += qp.info.iter
                acc["c_solve"] += qp.info.solve_time
            return out

        return wrapper

    for name in ("update", "warm_start", "solve"):
        setattr(qp, name, timed(name, getattr(qp, name)))
    for p in problems:
        t0 = clock()
        mpc.solve(*p)
        acc["tick"] += clock() - t0
    k, n_qp = len(problems), max(acc["qp"], 1)
    return {
        "qps_per_tick": acc["qp"] / k,
        "admm_per_qp": acc["admm"] / n_qp,
        "c_solve_us_per_qp": acc["c_solve"] / n_qp * 1e6,
        "osqp_us_per_tick": acc["osqp_calls"] / k * 1e6,
        "python_us_per_tick": (acc["tick"] - acc["osqp_calls"]) / k * 1e6,
    }


def _time_route(route, problems, clock=time.perf_counter) -> tuple[np.ndarray, np.ndarray]:
    times, costs = [], []
    for p in problems:
        t0 = clock()
        costs.append(route.solve(*p))
        times.append(clock() - t0)
    return np.array(times), np.array(costs)


def run(args: argparse.Namespace) -> None:
    clock = _CLOCK[args.clock]
    rows: dict[str, dict[int, float]] = {}
    detail: dict[int, dict[str, dict[str, float]]] = {}
    agree: dict[str, list[float]] = {"lmpc": [], "nmpc": []}
    for n in args.horizons:
        cfg = MPCConfig(horizon=n, max_obstacles=2)
        problems = scenario(n, args.ticks, cfg) * args.repeats
        t_l, c_l = time_ours(LinearMPC(cfg), problems, clock)
        t_n, c_n = time_ours(NonlinearMPC(cfg), problems, clock)
        t_r, _ = time_ours(
            NonlinearMPC(MPCConfig(horizon=n, max_obstacles=2, real_time=True)), problems, clock
        )
        detail[n] = {
            "LMPC": qp_profile(LinearMPC(cfg), problems, clock),
            "NMPC to tol": qp_profile(NonlinearMPC(cfg), problems, clock),
            "NMPC real-time": qp_profile(
                NonlinearMPC(MPCConfig(horizon=n, max_obstacles=2, real_time=True)),
                problems,
                clock,
            ),
        }
        t_cv, c_cv = _time_route(CvxpyLMPC(cfg, 2, args.cvxpy_solver), problems, clock)
        rows.setdefault("LMPC ours (OSQP)", {})[n] = np.median(t_l) * 1e3
        rows.setdefault(f"LMPC cvxpy+{args.cvxpy_solver}", {})[n] = np.median(t_cv) * 1e3
        rows.setdefault("NMPC ours (SQP, to tol)", {})[n] = np.median(t_n) * 1e3
        rows.setdefault("NMPC ours (real-time)", {})[n] = np.median(t_r) * 1e3
        agree["lmpc"].append(float(np.max(np.abs(c_l - c_cv) / np.maximum(c_cv, 1e-9))))
        if not args.no_ipopt:
            # Same tolerance class as ours (KKT residual <= sqp_kkt_tol), warm-started from its
            # previous primal and dual solution shifted by one step: the fair comparison.
            ipopt = IpoptNMPC(cfg, 2, tol=cfg.sqp_kkt_tol, warm_duals=True)
            t_ip, c_ip = _time_route(ipopt, problems, clock)
            rows.setdefault(IPOPT_ROW, {})[n] = np.median(t_ip) * 1e3
            agree["nmpc"].append(float(np.median(np.abs(c_n - c_ip) / np.maximum(c_ip, 1e-9))))
            # IPOPT's defaults (tol 1e-8, primal warm start only), for reference.
            t_id, _ = _time_route(IpoptNMPC(cfg, 2), problems, clock)
            rows.setdefault(IPOPT_DEFAULT_ROW, {})[n] = np.median(t_id) * 1e3

    hs = args.horizons
    head = f"{'N_step':<26}" + "".join(f"{n:>9d}" for n in hs)
    print(
        f"Table II layout: median ms per solve, 2 obstacles, dt = 0.25 s, "
        f"{args.ticks} ticks x {args.repeats} passes, {args.clock} clock"
    )
    print(head)

    def line(name: str, values: dict[int, float], fmt: str = "{:9.3f}") -> None:
        print(
            f"{name:<26}"
            + "".join(fmt.format(values[n]) if n in values else f"{'-':>9}" for n in hs)
        )

    for name in ("LMPC ours (OSQP)", f"LMPC cvxpy+{args.cvxpy_solver}"):
        line(name, rows[name])
    line("LMPC paper (Gurobi)", PAPER_LMPC)
    ratio = {
        n: rows[f"LMPC cvxpy+{args.cvxpy_solver}"][n] / rows["LMPC ours (OSQP)"][n] for n in hs
    }
    line("  speed-up vs cvxpy", ratio, "{:8.1f}x")
    for name in (
        "NMPC ours (SQP, to tol)",
        "NMPC ours (real-time)",
        IPOPT_ROW,
        IPOPT_DEFAULT_ROW,
    ):
        if name in rows:
            line(name, rows[name])
    line("NMPC paper (SNOPT)", PAPER_NMPC)
    if IPOPT_ROW in rows:
        for name in ("NMPC ours (SQP, to tol)", "NMPC ours (real-time)"):
            ratio = {n: rows[IPOPT_ROW][n] / rows[name][n] for n in hs}
            line(f"  IPOPT / {name[10:]}", ratio, "{:8.1f}x")
    print(
        "agreement: LMPC vs cvxpy max rel. cost diff "
        + ", ".join(f"{v:.1e}" for v in agree["lmpc"])
        + (
            "; NMPC (to tol) vs IPOPT median rel. cost diff "
            + ", ".join(f"{v:.1e}" for v in agree["nmpc"])
            if agree["nmpc"]
            else ""
        )
    )
    print(
        "QP detail (separate instrumented pass, mean per tick): QPs/tick, ADMM iterations/QP, "
        "OSQP C solve us/QP, us/tick in our OSQP calls (update + warm start + solve), us/tick "
        "of Python around them"
    )
    for n in hs:
        for name, d in detail[n].items():
            print(
                f"  N={n:<3d} {name:<15} {d['qps_per_tick']:5.2f} QPs  {d['admm_per_qp']:5.1f} it"
                f"  {d['c_solve_us_per_qp']:6.1f} us C  {d['osqp_us_per_tick']:6.1f} us OSQP"
                f"  {d['python_us_per_tick']:6.1f} us Python"
            )
