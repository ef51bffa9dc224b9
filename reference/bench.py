"""Per-sample cost of M, C, G, τ, q̈ and the Christoffel C matrix by every route, side by side.

Routes: `literal` (lagdyn.lagrange_euler, L1–L10 in Python), `fast` (lagdyn.fast, batched),
`newton_euler` (lagdyn.newton_euler, batched: G = τ(q, 0, 0), C = τ(q, q̇, 0) without gravity,
column j of M = τ(q, 0, e_j) without gravity), `pinocchio` (one Python call per sample and
quantity: crba, rnea without gravity, computeGeneralizedGravity, rnea, aba,
computeCoriolisMatrix), `mujoco` (one mj_forward per sample and quantity; mj_fullM for M,
qfrc_bias for C (gravity off) and G (q̇ = 0), mj_inverse, mj_forward), and the native routes
`pinocchio_native` and `mujoco_native` (reference.native: the same algorithms from C++/C, one
sample at a time; "C" there is nonLinearEffects / qfrc_bias, i.e. C + G, and M+C+G is M + that).

Timings are interleaved over repeats (route order rotates each repeat) and the median is kept,
so a busy machine slows every route alike.
"""
from __future__ import annotations

import math
import time

import numpy as np

import lagdyn
from lagdyn import fast
from lagdyn.robotfile import robot_from_dict

from .engines import ENGINES, EngineError

NATIVE = ("pinocchio_native", "mujoco_native")
ROUTES = ("literal", "fast", "newton_euler", *ENGINES, *NATIVE)      # every registered engine
API_SAMPLES = 1000      # samples for an engine timed through its Python API (one call a sample)
PARTS = ("MCG", "M", "C", "G", "tau", "qdd", "Cmat")
SWEEP = (1, 10, 100, 1000, 10000)
SCALING_BATCH = 2000    # samples per chain in the scaling sweep, at most (fewer for large n)


def _engine_calls(eng, q, qd, qdd, tau):
    """Callables per part that loop over the samples with the engine's own per-sample calls."""
    Q, V = eng.to_engine_q(q), eng.to_engine_v(qd)
    A, T = eng.to_engine_v(qdd), eng.to_engine_v(tau)
    if eng.name == "pinocchio":
        import pinocchio as pin
        m, d, m0, d0 = eng.model, eng.data, eng.model_no_gravity, eng.data_no_gravity
        z = np.zeros(m.nv)

        def M():
            for x in Q:
                pin.crba(m, d, x)

        def C():
            for x, v in zip(Q, V):
                pin.rnea(m0, d0, x, v, z)

        def G():
            for x in Q:
                pin.computeGeneralizedGravity(m, d, x)

        def MCG():
            for x, v in zip(Q, V):
                pin.crba(m, d, x)
                pin.rnea(m0, d0, x, v, z)
                pin.computeGeneralizedGravity(m, d, x)

        def tau():
            for x, v, a in zip(Q, V, A):
                pin.rnea(m, d, x, v, a)

        def qdd():
            for x, v, t in zip(Q, V, T):
                pin.aba(m, d, x, v, t)

        def Cmat():
            for x, v in zip(Q, V):
                pin.computeCoriolisMatrix(m, d, x, v)
        return {"MCG": MCG, "M": M, "C": C, "G": G, "tau": tau, "qdd": qdd, "Cmat": Cmat}

    import mujoco
    m, d = eng.model, eng.data
    full = np.zeros((m.nv, m.nv))
    gravity_off = int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)

    def forward(x, v, gravity):
        d.qpos[:] = x
        d.qvel[:] = v
        if gravity:
            m.opt.disableflags &= ~gravity_off
        else:
            m.opt.disableflags |= gravity_off
        mujoco.mj_forward(m, d)

    zero = np.zeros(m.nv)

    def M():
        for x in Q:
            forward(x, zero, True)
            mujoco.mj_fullM(m, d, full)

    def C():
        for x, v in zip(Q, V):
            forward(x, v, False)
        m.opt.disableflags &= ~gravity_off

    def G():
        for x in Q:
            forward(x, zero, True)

    def MCG():
        for x, v in zip(Q, V):
            forward(x, v, False)
            mujoco.mj_fullM(m, d, full)
            forward(x, zero, True)

    def tau():
        for x, v, a in zip(Q, V, A):
            d.qpos[:], d.qvel[:], d.qacc[:] = x, v, a
            mujoco.mj_inverse(m, d)

    def qdd():
        for x, v, t in zip(Q, V, T):
            d.qpos[:], d.qvel[:], d.qfrc_applied[:] = x, v, t
            mujoco.mj_forward(m, d)
        d.qfrc_applied[:] = 0
    return {"MCG": MCG, "M": M, "C": C, "G": G, "tau": tau, "qdd": qdd}


def _api_calls(eng, q, qd, qdd, tau):
    """Callables per part for an engine without a hand-written loop of its own calls (Drake,
    the Robotics Toolbox): its single-state methods of the Engine API, one call a sample."""
    parts = {"M": (eng._mass_matrix, q), "C": (eng._coriolis, q, qd), "G": (eng._gravity, q),
             "tau": (eng._inverse_dynamics, q, qd, qdd), "qdd": (eng._forward_dynamics, q, qd, tau)}

    def loop(f, *arrays):
        def run():
            for xs in zip(*arrays):
                f(*xs)
        return run

    calls = {k: loop(*v) for k, v in parts.items()}

    def MCG():
        for x, v in zip(q, qd):
            eng._mass_matrix(x)
            eng._coriolis(x, v)
            eng._gravity(x)
    return {"MCG": MCG, **calls}


def _lagdyn_calls(robot, q, qd, qdd, tau, literal_samples):
    ql, qdl = q[:literal_samples], qd[:literal_samples]

    def literal():
        for x, v in zip(ql, qdl):
            lagdyn.lagrange_euler(robot, x, v)

    calls = {
        "literal": ({"MCG": literal}, len(ql)),
        "fast": (_fast_calls(robot, q, qd, qdd, tau), len(q)),
    }
    try:
        from lagdyn.newton_euler import newton_euler
    except ImportError:
        return calls
    free = robot.replace(g=np.zeros(3))
    zero = np.zeros_like(q)

    def ne_M():
        for j in range(robot.dof):
            e = np.zeros_like(q)
            e[:, j] = 1.0
            newton_euler(free, q, zero, e)

    def ne_C():
        newton_euler(free, q, qd, zero)

    def ne_G():
        newton_euler(robot, q, zero, zero)

    def ne_MCG():
        ne_M()
        ne_C()
        ne_G()
    calls["newton_euler"] = ({"MCG": ne_MCG, "M": ne_M, "C": ne_C, "G": ne_G}, len(q))
    return calls


def _fast_calls(robot, q, qd, qdd, tau):
    return {"MCG": lambda: fast.mcg(robot, q, qd), "M": lambda: fast.mass_matrix(robot, q),
            "C": lambda: fast.coriolis(robot, q, qd), "G": lambda: fast.gravity(robot, q),
            "tau": lambda: fast.inverse_dynamics(robot, q, qd, qdd),
            "qdd": lambda: fast.forward_dynamics(robot, q, qd, tau),
            "Cmat": lambda: fast.coriolis_matrix(robot, q, qd)}


def states(robot, batch, seed=0):
    """(q, q̇, q̈, τ): q within the limits, the rest standard normal."""
    rng = np.random.default_rng(seed)
    q = robot.sample(batch, seed)
    return q, rng.normal(size=q.shape), rng.normal(size=q.shape), rng.normal(size=q.shape)


def native(route, robot, q, qd, qdd, tau, repeats=5, check=0):
    """({part: µs per sample}, values) of a native route; raises native.NativeUnavailable."""
    from . import engine, native as nat
    if route == "pinocchio_native":
        t, values = nat.pinocchio(engine("pinocchio", robot), q, qd, qdd, tau, repeats, check)
        names = nat.PINOCCHIO_ROUTES
    else:
        t, values = nat.mujoco(engine("mujoco", robot), q, qd, qdd, tau, repeats, check)
        names = nat.MUJOCO_ROUTES
    parts = {p: t[names[k]] for p, k in (("M", "M"), ("C", "C+G"), ("G", "G"), ("tau", "tau"),
                                          ("qdd", "qdd"), ("Cmat", "Cmat")) if k in names}
    parts["MCG"] = parts["M"] + parts["C"]
    return parts, values


def measure(robot, batch=10000, repeats=5, routes=ROUTES, literal_samples=20, seed=0, skipped=None):
    """{route: {part: median µs per sample}} for one robot. A route that cannot run on it is left
    out, its one-line reason put in `skipped` (a dict, route -> reason) when given: an engine
    that refuses the robot (`reference.engines.refusal`: its kind, or no robot file for an
    engine that reads the file itself) or cannot load it, a native route that cannot build here."""
    from . import engine
    from .native import NativeUnavailable
    skipped = {} if skipped is None else skipped
    q, qd, qdd, tau = states(robot, batch, seed)
    calls = {k: v for k, v in _lagdyn_calls(robot, q, qd, qdd, tau, literal_samples).items() if k in routes}
    for name in ENGINES:
        if name not in routes:
            continue
        try:
            eng = engine(name, robot)               # refuses first (registry), then loads
        except EngineError as e:
            skipped[name] = e.message
            continue
        if name in ("pinocchio", "mujoco"):          # their own calls, looped by hand
            calls[name] = (_engine_calls(eng, q, qd, qdd, tau), batch)
        else:
            k = min(batch, API_SAMPLES)
            calls[name] = (_api_calls(eng, q[:k], qd[:k], qdd[:k], tau[:k]), k)
    for parts, _ in calls.values():            # warm up (numba compiles on the first call)
        for f in parts.values():
            f()
    times: dict = {r: {p: [] for p in parts} for r, (parts, _) in calls.items()}
    order = list(calls)
    for rep in range(repeats if order else 0):
        for r in order[rep % len(order):] + order[:rep % len(order)]:
            parts, count = calls[r]
            for p, f in parts.items():
                t = time.perf_counter()
                f()
                times[r][p].append((time.perf_counter() - t) / count * 1e6)
    out = {r: {p: float(np.median(v)) for p, v in ps.items()} for r, ps in times.items()}
    for route in NATIVE:
        if route in routes:
            try:
                out[route] = native(route, robot, q, qd, qdd, tau, repeats)[0]
            except NativeUnavailable as e:
                skipped[route] = str(e)
            except EngineError as e:                # the engine it drives cannot load the robot
                skipped[route] = str(e)
    return out


def latency(robot, calls=20000, repeats=7, seed=0):
    """One call with one state, µs: lagdyn's API against Pinocchio from Python, interleaved."""
    import timeit

    import pinocchio as pin

    from . import engine
    eng = engine("pinocchio", robot)
    q, qd, qdd, _ = states(robot, 1, seed)
    x, v, a = q[0], qd[0], qdd[0]
    X, V, A = eng.to_engine_q(q)[0], eng.to_engine_v(qd)[0], eng.to_engine_v(qdd)[0]
    m, d = eng.model, eng.data
    pairs = {"M": (lambda: robot.mass_matrix(x), lambda: pin.crba(m, d, X)),
             "G": (lambda: robot.gravity(x), lambda: pin.computeGeneralizedGravity(m, d, X)),
             "tau": (lambda: robot.inverse_dynamics(x, v, a), lambda: pin.rnea(m, d, X, V, A))}
    out = {}
    for part, (ours, theirs) in pairs.items():
        ours(), theirs()
        t_ours, t_theirs = [], []
        for _ in range(repeats):
            t_ours.append(timeit.timeit(ours, number=calls) / calls * 1e6)
            t_theirs.append(timeit.timeit(theirs, number=calls) / calls * 1e6)
        out[part] = {"lagdyn": float(np.median(t_ours)), "pinocchio": float(np.median(t_theirs))}
    return out


def sweep(robot, sizes=SWEEP, parts=("M", "tau"), repeats=5, seed=0, native_times=None):
    """fast's µs per sample at each batch size, and the break-even batch against each peer: the
    smallest size at which fast costs no more per sample than the peer (None: never)."""
    cost: dict = {p: {} for p in parts}
    for B in sizes:
        q, qd, qdd, tau = states(robot, B, seed)
        calls = _fast_calls(robot, q, qd, qdd, tau)
        for p in parts:
            calls[p]()
            reps = max(1, 20000 // B)
            ts = []
            for _ in range(repeats):
                t = time.perf_counter()
                for _ in range(reps):
                    calls[p]()
                ts.append((time.perf_counter() - t) / (reps * B) * 1e6)
            cost[p][B] = float(np.median(ts))
    peers = measure(robot, 2000, repeats, ("pinocchio",), seed=seed)     # empty: Pinocchio refused it
    if native_times:
        peers.update(native_times)
    even = {peer: {p: next((B for B in sizes if cost[p][B] <= per[p]), None) for p in parts if p in per}
            for peer, per in peers.items()}
    return {"us_per_sample": {p: {str(B): c for B, c in by.items()} for p, by in cost.items()},
            "break_even": even}


def chain(n: int, seed: int = 0) -> lagdyn.Robot:
    """A synthetic serial chain of n revolute joints with random, physically valid links."""
    rng = np.random.default_rng(seed)
    joints = []
    for i in range(n):
        a, d = rng.uniform(0.05, 0.3), rng.uniform(0.0, 0.1)
        m = rng.uniform(0.5, 2.0)
        ix, iy, iz = rng.uniform(0.01, 0.05, 3)
        joints.append({"name": f"j{i + 1}", "type": "revolute", "a": a, "d": d,
                       "alpha": float(rng.choice([-math.pi / 2, 0.0, math.pi / 2])),
                       "link": {"mass": m, "com": [-a / 2, 0, 0],
                                "inertia": {"ixx": ix + iy, "iyy": iy + iz, "izz": iz + ix}}})
    return robot_from_dict({"name": f"chain{n}", "joints": joints}, f"<chain {n}>")


def scaling(sizes=(2, 4, 8, 16, 32, 64), literal_sizes=(2, 3, 4, 6, 8, 12, 16), batch=SCALING_BATCH, repeats=5,
            routes=ROUTES, progress=None, skipped=None, part="MCG", also=None):
    """Cost of `part` (M+C+G by default) vs n on synthetic chains, and the exponent of each route:
    the slope of log(cost) against log(n) over the larger half of the sizes it was measured on.
    A route that cannot run on a chain is left out of both (rtb: a chain is built in memory, and
    rtb reads the robot file itself), its reason on the first chain it skipped put in `skipped`
    when given. `also` (a dict: part -> {}) receives the same for other parts, from the same
    measurements (e.g. {"Cmat": {}}: the Christoffel C matrix, for the routes that have it)."""
    costs: dict = {r: {} for r in routes}
    extra = {p: {r: {} for r in routes} for p in (also or {})}
    skipped = {} if skipped is None else skipped
    for n in sorted(set(sizes) | set(literal_sizes)):
        rs = [r for r in routes if n in (literal_sizes if r == "literal" else sizes)]
        if not rs:
            continue
        # at most ~8 MB of M per call: beyond that a fresh output array costs page faults that
        # swamp the arithmetic being compared
        B = max(50, min(batch, 1_000_000 // (n * n)))
        why: dict = {}
        res = measure(chain(n), batch=B, repeats=repeats, routes=rs, literal_samples=3, skipped=why)
        for r, parts in res.items():
            costs[r][n] = parts[part]
            for p in extra:
                if p in parts:
                    extra[p][r][n] = parts[p]
        for r, reason in why.items():
            skipped.setdefault(r, reason)
        if progress:
            progress(n)
    for p, by_route in extra.items():
        also[p] = _fitted(by_route)
    return _fitted(costs)


def _fitted(costs: dict) -> tuple[dict, dict]:
    """(costs without empty routes, route -> exponent fitted over the larger half of its sizes)."""
    costs = {r: by_n for r, by_n in costs.items() if by_n}
    exponents = {}
    for r, by_n in costs.items():
        ns = sorted(by_n)
        if len(ns) >= 2:
            top = ns[len(ns) // 2:] if len(ns) >= 4 else ns    # the larger half: past the constant costs
            exponents[r] = float(np.polyfit(np.log(top), np.log([by_n[k] for k in top]), 1)[0])
    return costs, exponents
