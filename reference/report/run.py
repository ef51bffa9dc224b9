"""Sampling and comparisons: everything `report.json` holds, computed for one robot.

A *route* is one way lagdyn computes a quantity; each is compared with each engine on the same
states (q, q̇, q̈):

    lagdyn           the fast batched path (robot.mass_matrix, coriolis, gravity, inverse_dynamics),
                     every sample
    lagrange_euler   the literal L1–L10 of the course (lagdyn.lagrange_euler), first few samples:
                     it costs O(n⁴) per state
    newton_euler     τ by lagdyn's recursive Newton–Euler, every sample
    task_space       the end-effector Jacobian J against Pinocchio's frame Jacobian
    engines          every engine against every other, pairwise ("mujoco vs pinocchio")

With lagdyn's row against each engine and the engines' rows against each other, each quantity
of each lagdyn route gets a verdict (reference.comparison.verdict): who is the odd one out.

States are the conformance suite's (reference.conformance.sample_states); values, scales and
errors are reference.comparison's: the error of a quantity at a state is max |a − b| over its
entries divided by the scale of the quantity at that state (from the reference's values). A row
passes when its worst relative error, max_rel, is at most the tolerance.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from importlib import metadata
from itertools import combinations

import numpy as np

import lagdyn
from lagdyn.com import potential_energy
from lagdyn.model import Robot
from reference import comparison as cmp
from reference import conformance

QUANTITIES = cmp.DYNAMICS                     # M, C, G, τ
# what each quantity depends on: the parts of the worst state worth printing
INPUTS = {"M": ("q",), "C": ("q", "qd"), "G": ("q",), "tau": ("q", "qd", "qdd"), "J": ("q",)}
DEFAULT_TOLERANCE = 1e-9
LE_SAMPLES = 8              # at most this many states for the literal L1–L10 route,
LE_BUDGET = 0.25            # and about this many seconds: it costs ≈ 3 µs · n⁴ per state
CHECK_SAMPLES = 1000        # states for the physical checks (finite differences)
SWEEP_POINTS = 61
FD_STEP = 1e-6              # central differences: error ~ h² (truncation) + ε/h (rounding) ≈ 1e-10
FD_TOLERANCE = 1e-6         # relative, for checks that use finite differences
PD_TOLERANCE = 1e-12        # λ_min > PD_TOLERANCE · λ_max: beyond cond 1e12 M is singular in double
CHUNK = 250                 # engine calls per progress step
LAGDYN_ROUTES = ("lagdyn", "lagrange_euler", "newton_euler")    # the routes that get verdicts

ROUTE_LABELS = {
    "lagdyn": "lagdyn fast path vs engine",
    "lagrange_euler": "literal L1–L10 (lagdyn.lagrange_euler) vs engine",
    "newton_euler": "τ by lagdyn.newton_euler vs engine",
    "task_space": "end-effector Jacobian vs Pinocchio's frame Jacobian",
    "engines": "each engine vs each other",
}


# -- states and values --------------------------------------------------------------------------

@dataclass
class States:
    """The sampled states (SI), those of the conformance suite."""
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    @classmethod
    def sample(cls, robot: Robot, n: int, seed: int) -> States:
        return cls(*conformance.sample_states(robot, n, seed))

    def __len__(self):
        return len(self.q)

    def take(self, k: int) -> States:
        return States(self.q[:k], self.qd[:k], self.qdd[:k])

    def chunk(self, a: int, b: int) -> States:
        return States(self.q[a:b], self.qd[a:b], self.qdd[a:b])


def le_samples(robot: Robot, samples: int) -> int:
    """How many states the literal L1–L10 route takes: 8 for a 9-DoF arm, 1 for a 31-DoF humanoid."""
    per_state = 3e-6 * robot.dof ** 4
    return int(min(samples, LE_SAMPLES, max(1, LE_BUDGET // per_state)))


@dataclass
class EngineRun:
    """One engine's M, C, G, τ on the states (a failing call kept as its exception), the seconds
    each took, and the scales of the quantities at each state from its values."""
    values: dict
    seconds: dict
    scales: dict | None = None


def run_engine(eng, s: States, tick=lambda k: None) -> EngineRun:
    """comparison.engine_values in chunks of CHUNK states, so that a progress bar can move."""
    values, seconds = {}, {}
    for k in QUANTITIES:
        t0, parts = time.perf_counter(), []
        for a in range(0, len(s), CHUNK):
            c = s.chunk(a, a + CHUNK)
            part = cmp.engine_values(eng, c.q, c.qd, c.qdd, quantities=(k,), errors="keep")[k]
            tick(len(c))
            if isinstance(part, Exception):
                tick(len(s) - a - len(c))
                values[k] = part
                break
            parts.append(part)
        else:
            values[k] = np.concatenate(parts)
        seconds[k] = time.perf_counter() - t0
    return EngineRun(values, seconds)


# -- one row ------------------------------------------------------------------------------------

def compare(a, b, quantity: str, s: States, scale, tolerance: float, note: str = "",
            seconds: float = 0.0) -> dict:
    """One row: errors of a against b over the states s (a, b: (K, n) or (K, n, n)); scale (K,)
    is the quantity's scale at each state."""
    t0 = time.perf_counter()
    a, b = np.asarray(a, float), np.asarray(b, float)
    K = len(s)
    if a.shape != b.shape:
        return failed_row(quantity, K, f"shapes differ: {a.shape} vs {b.shape}")
    c = cmp.compare(quantity, a, b, scale)
    if not c.finite:
        k = int(np.argmax(~np.isfinite(c.rel)))
        side = "lagdyn" if not np.all(np.isfinite(a[k])) else "the engine"
        return failed_row(quantity, K, f"non-finite values at sample {k} ({side})",
                          worst=_worst(s, quantity, k, None, a.shape))
    row = {
        "samples": K,
        "max_abs": float(c.abs.max()),
        "max_rel": c.max_rel,
        "median_abs": float(np.median(c.abs)),
        "median_rel": float(np.median(c.rel)),
        "scale": float(scale[c.sample]),
        "worst": _worst(s, quantity, c.sample, c.index, a.shape, a, b),
        "pass": c.agrees(tolerance),
        "note": "",
    }
    if not row["pass"]:
        row["note"] = note
    row["time_s"] = round(seconds + time.perf_counter() - t0, 6)
    # kept for the pictures, dropped from report.json
    row["_per_sample_rel"] = c.rel
    row["_entry_max"] = c.entry_max
    return row


def failed_row(quantity: str, samples: int, why: str, worst=None) -> dict:
    return {"samples": samples, "max_abs": None, "max_rel": None, "median_abs": None,
            "median_rel": None, "scale": None, "worst": worst, "pass": False, "note": why, "time_s": 0.0}


def _worst(s: States, quantity, k, index, shape, a=None, b=None) -> dict:
    state = {"q": s.q, "qd": s.qd, "qdd": s.qdd}
    w = {name: (state[name][k].tolist() if name in INPUTS.get(quantity, ()) else None)
         for name in ("q", "qd", "qdd")}
    w["sample"] = k
    w["index"] = None if index is None else list(index)
    if index is not None:
        w["value"] = float(a[(k, *index)])
        w["reference"] = float(b[(k, *index)])
    return w


# -- physical checks -----------------------------------------------------------------------------

def physical_checks(robot: Robot, s: States, tolerance: float) -> dict:
    """Properties every correct model has, checked on lagdyn's fast path, each error relative to
    the scale of the quantity at its state (reference.comparison.scales):

        M symmetric                |M − Mᵀ| / s_M ≤ tolerance
        M positive definite        λ_min > 1e-12 λ_max
        Ṁ − 2C skew                |N + Nᵀ| / s_Cmat, N = Ṁ − 2C (Christoffel C; Ṁ by central differences)
        kinetic energy             q̇ᵀ C = ½ q̇ᵀ Ṁ q̇, i.e. dK/dt = q̇ᵀ(τ − G);  / (s_C Σ|q̇_i|)
        potential energy           G = ∂U/∂q, U = −Σ m_k gᵀ ⁰r_k (central differences);  / s_G
    The three with finite differences are held to FD_TOLERANCE."""
    s = s.take(min(len(s), CHECK_SAMPLES))
    own = cmp.lagdyn_values(robot, s.q, s.qd, s.qdd, quantities=QUANTITIES)
    sc = cmp.scales(robot, own, s.q, s.qd, s.qdd)
    return {"M_symmetric": _check_symmetric(own["M"], sc, tolerance, s),
            "M_positive_definite": _check_positive_definite(own["M"], s),
            **_check_energy(robot, s, own, sc)}


def _check_symmetric(M, sc, tolerance, s: States) -> dict:
    asym = np.abs(M - np.swapaxes(M, 1, 2)).max(axis=(1, 2)) / sc["M"]
    return _check("M(q) = M(q)ᵀ", asym, tolerance, s, "|M − Mᵀ| / s_M")


def _check_positive_definite(M, s: States) -> dict:
    lam = np.linalg.eigvalsh(0.5 * (M + np.swapaxes(M, 1, 2)))
    top = lam[:, -1]
    ratio = np.where(top > 0, lam[:, 0] / np.where(top > 0, top, 1.0), 0.0)   # M = 0: ratio 0
    k = int(np.argmin(ratio))
    q = np.array2string(s.q[k], precision=4, separator=", ", max_line_width=10**6)
    detail = (f"min λ_min/λ_max = {ratio[k]:.3g} at sample {k} (λ_min = {lam[k, 0]:.3g}), q = {q}"
              if top[k] > 0 else f"M = 0 at sample {k}: no joint moves any mass, q = {q}")
    return {"what": f"M(q) positive definite: λ_min > {PD_TOLERANCE:g} λ_max", "value": float(ratio[k]),
            "bound": PD_TOLERANCE, "samples": len(s), "pass": bool(ratio[k] > PD_TOLERANCE),
            "detail": detail}


def _check_energy(robot: Robot, s: States, own: dict, sc: dict) -> dict:
    q, qd, n = s.q, s.qd, robot.dof
    floors = cmp.robot_floors(robot)
    vq = np.abs(qd).max(axis=1)
    # Ṁ = dM/dt along q̇: M at q ± h q̇, the step scaled so that h |q̇|∞ ≤ FD_STEP
    h = FD_STEP / np.maximum(vq, 1.0)
    Mdot = (robot.mass_matrix(q + h[:, None] * qd) - robot.mass_matrix(q - h[:, None] * qd)) / (2 * h[:, None, None])
    N = Mdot - 2 * robot.coriolis_matrix(q, qd)
    s_Cmat = np.maximum(sc["M"] * vq, floors["Cmat"])
    skew = np.abs(N + np.swapaxes(N, 1, 2)).max(axis=(1, 2)) / s_Cmat
    power = np.einsum("bi,bi->b", qd, own["C"])
    dK = 0.5 * np.einsum("bi,bij,bj->b", qd, Mdot, qd)
    kinetic = np.abs(power - dK) / np.maximum(sc["C"] * np.abs(qd).sum(axis=1), floors["C"])
    dU = np.empty_like(own["G"])
    for i in range(n):
        e = np.zeros(n)
        e[i] = FD_STEP
        dU[:, i] = (potential_energy(robot, q + e) - potential_energy(robot, q - e)) / (2 * FD_STEP)
    potential = np.abs(own["G"] - dU).max(axis=1) / sc["G"]
    return {
        "Mdot_minus_2C_skew": _check("Ṁ − 2C skew-symmetric (Ṁ by central differences)", skew,
                                     FD_TOLERANCE, s, "|N + Nᵀ| / s_Cmat, N = Ṁ − 2C"),
        "energy_kinetic": _check("q̇ᵀ C(q, q̇) = ½ q̇ᵀ Ṁ q̇: dK/dt = q̇ᵀ(τ − G)", kinetic, FD_TOLERANCE, s,
                                 "|q̇ᵀC − ½q̇ᵀṀq̇| / (s_C Σ|q̇_i|)"),
        "energy_potential": _check("G(q) = ∂U/∂q, U = −Σ m_k gᵀ ⁰r_k (central differences)", potential,
                                   FD_TOLERANCE, s, "|G − ∂U/∂q| / s_G"),
    }


def _check(what, rel, bound, s: States, measure: str) -> dict:
    """A check from its relative error at each state (a non-finite error fails it)."""
    rel = np.where(np.isfinite(rel), rel, math.inf)
    k = int(np.argmax(rel))
    return {"what": what, "value": float(rel[k]), "bound": bound, "samples": len(s),
            "pass": bool(rel[k] <= bound), "detail": f"max {measure} = {rel[k]:.3g} at sample {k}"}


# -- the sweep -------------------------------------------------------------------------------------

def sweep_joint(robot: Robot) -> int:
    """The joint to sweep: the second one (a shoulder, where gravity acts) of arms, else the first."""
    return 1 if robot.dof > 1 else 0


def sweep(robot: Robot, engines: dict, seed: int) -> dict:
    """M, C, G along joint j from its lower to its upper limit; the other joints at 0 (or the
    nearest limit), q̇ standard normal (from `seed`)."""
    j = sweep_joint(robot)
    lim = robot.limits
    x = np.linspace(lim[j, 0], lim[j, 1], SWEEP_POINTS)
    q = np.repeat(np.clip(0.0, lim[:, 0], lim[:, 1])[None], SWEEP_POINTS, axis=0)
    q[:, j] = x
    qd0 = np.random.default_rng(seed).standard_normal(robot.dof)
    qd = np.repeat(qd0[None], SWEEP_POINTS, axis=0)
    curves = {"lagdyn": cmp.lagdyn_values(robot, q, qd, qd, quantities=("M", "C", "G"))}
    for name, eng in engines.items():
        try:
            curves[name] = cmp.engine_values(eng, q, qd, qd, quantities=("M", "C", "G"))
        except Exception:                # noqa: BLE001 - already reported by the comparisons
            pass
    return {"joint": j, "name": robot.joint_names[j], "type": robot.joints[j].type,
            "types": [jt.type for jt in robot.joints], "joint_names": robot.joint_names,
            "x": x, "q": q[0], "qd": qd0, "curves": curves}


# -- the report, stage by stage --------------------------------------------------------------------

@dataclass
class RobotReport:
    """report.json's content (`data`) and the arrays the pictures are drawn from."""
    data: dict
    rows: dict = field(default_factory=dict)      # (route, quantity, engine) -> row with arrays
    sweep: dict | None = None


class Stages:
    """Times the stages of a report and tells a progress bar: stages(name, total) -> tick(k)."""

    def __init__(self, progress=None):
        self.shown = progress or (lambda stage, total=None: (lambda k=1: None))
        self.timings: dict[str, float] = {}
        self.t0 = self.start = time.perf_counter()
        self.stage = None

    def __call__(self, stage, total=None):
        now = time.perf_counter()
        if self.stage:
            self.timings[self.stage] = round(self.timings.get(self.stage, 0.0) + now - self.start, 3)
        self.start, self.stage = now, stage
        return self.shown(stage, total) if stage else None


def load_engines(robot: Robot, names) -> tuple[dict, dict]:
    """(name -> engine for those that loaded, name -> what each loaded or why not)."""
    import reference
    from reference.engines import refusal
    loaded, info = {}, {}
    for name in names:
        try:
            why = refusal(name, robot)
            if why:
                raise reference.EngineError(name, str(robot.source or robot.name), why)
            eng = reference.engine(name, robot)
        except reference.EngineError as e:
            info[name] = _not_loaded(name, str(e))
            continue
        except Exception as e:            # noqa: BLE001 - an engine crashing on a file is a finding
            info[name] = _not_loaded(name, f"{name}: {type(e).__name__}: {e}")
            continue
        loaded[name] = eng
        info[name] = {"loaded": True, "version": eng.version, "source": eng.source,
                      "via_export": eng.via_export, "warnings": list(eng.warnings), "error": None}
    return loaded, info


def _not_loaded(name: str, error: str) -> dict:
    return {"loaded": False, "version": _engine_version(name), "source": None, "via_export": False,
            "warnings": [], "error": error}


class Rows:
    """The rows of every route: routes[route][quantity][engine] and rows[(route, quantity, engine)]."""

    def __init__(self, info: dict, runs: dict, tolerance: float):
        self.info, self.runs, self.tolerance = info, runs, tolerance
        self.routes: dict = {}
        self.rows: dict = {}

    def add(self, route, quantity, name, row):
        self.routes.setdefault(route, {}).setdefault(quantity, {})[name] = row
        self.rows[(route, quantity, name)] = row

    def why(self, name) -> str:
        """What an engine changed: the likely cause of a failing row."""
        w = self.info[name]["warnings"]
        return f"{name}: " + "; ".join(w) if w else ""

    def against(self, route, mine: dict, s: States, names):
        """lagdyn's values `mine` on states s (the first len(s) samples) against each engine."""
        for name in names:
            run = self.runs.get(name)
            for k, a in mine.items():
                if run is None:
                    row = failed_row(k, len(s), f"{name} could not load the robot: {self.info[name]['error']}")
                elif isinstance(run.values[k], Exception):
                    e = run.values[k]
                    row = failed_row(k, len(s), f"{name} failed: {type(e).__name__}: {e}")
                else:
                    row = compare(a, run.values[k][:len(s)], k, s, run.scales[k][:len(s)], self.tolerance,
                                  self.why(name), run.seconds[k] * len(s) / max(len(run.values[k]), 1))
                self.add(route, k, name, row)

    def engine_pairs(self, s: States):
        """Every loaded engine against every other, b's values against a's (a first in ENGINES)."""
        for a, b in combinations(list(self.runs), 2):
            for k in QUANTITIES:
                va, vb = self.runs[a].values[k], self.runs[b].values[k]
                if isinstance(va, Exception) or isinstance(vb, Exception):
                    row = failed_row(k, len(s), "an engine call failed (see its row against lagdyn)")
                else:
                    row = compare(vb, va, k, s, self.runs[a].scales[k], self.tolerance,
                                  "; ".join(x for x in (self.why(b), self.why(a)) if x),
                                  self.runs[a].seconds[k] + self.runs[b].seconds[k])
                self.add("engines", k, pair_name(a, b), row)


def pair_name(a: str, b: str) -> str:
    """The key of an engine-vs-engine row: "mujoco vs pinocchio" compares MuJoCo's values with Pinocchio's."""
    return f"{b} vs {a}"


def verdicts(rows: Rows) -> dict:
    """route -> quantity -> the verdict of comparison.verdict, from lagdyn's rows against each
    engine and the engines' rows against each other (a row that could not be computed is no
    evidence either way)."""
    names = list(rows.runs)
    pairs = {}
    for a, b in combinations(names, 2):
        for k in QUANTITIES:
            row = rows.rows.get(("engines", k, pair_name(a, b)))
            if row and row["max_rel"] is not None:
                pairs[(k, a, b)] = row["pass"]
    causes = {n: "; ".join(rows.info[n]["warnings"]) for n in names if rows.info[n]["warnings"]}
    fed = [n for n in names if rows.info[n]["via_export"]]      # they share lagdyn's reading
    out = {}
    for route in LAGDYN_ROUTES:
        for k, per in rows.routes.get(route, {}).items():
            table = {(cmp.LAGDYN, n): r["pass"] for n, r in per.items() if n in names and r["max_rel"] is not None}
            table.update({(a, b): ok for (kk, a, b), ok in pairs.items() if kk == k})
            v = cmp.verdict(table, causes, fed)
            out.setdefault(route, {})[k] = {**v.as_dict(), "agree": {
                (pair_name(b, a) if a == cmp.LAGDYN else pair_name(a, b)): ok for (a, b), ok in table.items()}}
    return out


def build(robot: Robot, *, samples: int, seed: int, engines=None,
          tolerance: float = DEFAULT_TOLERANCE, command: str = "", progress=None) -> RobotReport:
    """Compare `robot` with each engine (default: every engine that accepts it) on `samples` states.

    progress(stage, total) -> tick(k), called as each stage starts (total None: of unknown length)."""
    from reference.engines import engines_for
    names = list(engines_for(robot) if engines is None else engines)
    stages = Stages(progress)
    stages("sampling states")
    s = States.sample(robot, samples, seed)
    # the engines load before lagdyn's first kernel call: while lagdyn's kernels compile (first
    # run only, in the background), the engines' imports and parsers run
    stages("loading the engines")
    loaded, info = load_engines(robot, names)
    stages("lagdyn: M, C, G, τ")
    own = cmp.lagdyn_values(robot, s.q, s.qd, s.qdd, quantities=QUANTITIES)
    runs = {name: run_engine(eng, s, stages(f"{name}: M, C, G, τ", 4 * samples)) for name, eng in loaded.items()}
    stages("scales of the quantities at each state")
    for run in runs.values():
        ref = {k: own[k] if isinstance(v, Exception) else v for k, v in run.values.items()}
        run.scales = cmp.scales(robot, ref, s.q, s.qd, s.qdd)
    rows = Rows(info, runs, tolerance)
    _lagdyn_routes(robot, s, own, rows, names, stages)
    stages("each engine vs each other")
    rows.engine_pairs(s)
    if "pinocchio" in loaded:
        stages("task space")
        _task_space_rows(robot, loaded["pinocchio"], s, rows)
    stages("physical checks")
    checks = physical_checks(robot, s, tolerance)
    stages("sweep")
    swept = sweep(robot, loaded, seed)
    stages(None)
    data = _assemble(robot, s, rows, checks, swept, samples=samples, seed=seed, tolerance=tolerance,
                     command=command, elapsed=time.perf_counter() - stages.t0, timings=stages.timings)
    return RobotReport(data=data, rows=rows.rows, sweep=swept)


def _lagdyn_routes(robot: Robot, s: States, own: dict, rows: Rows, names, stages):
    """lagdyn's three routes (fast path, literal L1–L10, Newton–Euler) against each engine."""
    from lagdyn.newton_euler import newton_euler       # the function: the package rebinds the name
    stages("comparisons")
    rows.against("lagdyn", own, s, names)
    sub = s.take(le_samples(robot, len(s)))
    stages(f"literal L1–L10 on {len(sub)} states")
    rows.against("lagrange_euler", cmp.lagdyn_values(robot, sub.q, sub.qd, sub.qdd, "literal", QUANTITIES),
                 sub, names)
    stages("Newton–Euler")
    rows.against("newton_euler", {"tau": np.asarray(newton_euler(robot, s.q, s.qd, s.qdd))}, s, names)


def _task_space_rows(robot, pin_engine, s, rows: Rows):
    """J of the last link against Pinocchio's frame Jacobian (reference.task_space)."""
    from reference import task_space
    sub = s.take(min(len(s), CHECK_SAMPLES))
    t0 = time.perf_counter()
    try:
        mine, theirs = task_space.jacobians(robot, pin_engine, sub.q)
    except Exception as e:               # noqa: BLE001 - the report says why
        rows.add("task_space", "J", "pinocchio", failed_row("J", len(sub), f"{type(e).__name__}: {e}"))
        return
    # J mixes unit axes and lengths; its scale at a state is its largest entry, at least 1 (a
    # revolute joint's axis is a unit vector; a robot of only prismatic joints has unit columns)
    sc = np.maximum(np.abs(theirs).reshape(len(sub), -1).max(axis=1, initial=0.0), 1.0)
    rows.add("task_space", "J", "pinocchio",
             compare(mine, theirs, "J", sub, sc, rows.tolerance, seconds=time.perf_counter() - t0))


# -- report.json -------------------------------------------------------------------------------------

def _assemble(robot, s, rows: Rows, checks, swept, *, samples, seed, tolerance, command, elapsed,
              timings) -> dict:
    routes = dict(rows.routes)
    failures, notes = failures_and_notes(rows, checks, tolerance)
    data = {
        "robot": robot.name,
        "file": str(robot.source),
        "dof": robot.dof,
        "joint_names": robot.joint_names,
        "samples": samples,
        "seed": seed,
        "tolerance": tolerance,
        "engines": rows.info,
        "pass": not failures,
        "failures": failures,
        "notes": notes,
        "verdicts": verdicts(rows),
        "quantities": _public(routes.pop("lagdyn", {})),
        "routes": {r: {"label": ROUTE_LABELS[r], "samples": _samples_of(q), "quantities": _public(q)}
                   for r, q in routes.items()},
        "checks": checks,
        "model": model_as_read(robot),
        "sweep": {"joint": swept["name"], "index": swept["joint"], "points": SWEEP_POINTS,
                  "q": swept["q"].tolist(), "qd": swept["qd"].tolist()},
        "command": command,
        "versions": versions(),
        "elapsed_s": round(elapsed, 3),
        "timings": timings,
    }
    return json_safe(data)


def failures_and_notes(rows: Rows, checks: dict, tolerance: float) -> tuple[list[str], list[dict]]:
    """One line per engine that did not load, failing row and failing check; the notes of the
    failing rows (what an engine changed), each once with the rows it concerns."""
    failures, notes = [], {}
    for name, e in rows.info.items():
        if not e["loaded"]:
            failures.append(f"{name} could not load the robot: {e['error']}")
    for (route, k, name), row in rows.rows.items():
        engine_rows = name in rows.runs or route == "engines"
        if row["pass"] or not engine_rows:            # an engine that did not load: said above
            continue
        what = row_label(route, k, name)
        failures.append(_failure_line(what, row, tolerance))
        if row["note"] and row["max_rel"] is not None:
            notes.setdefault(row["note"], []).append(what)
    for key, c in checks.items():
        if not c["pass"]:
            failures.append(f"physical check {key} fails: {c['detail']}")
    return failures, [{"text": text, "rows": what} for text, what in notes.items()]


def row_label(route: str, k: str, name: str) -> str:
    """"M (lagdyn fast path vs mujoco)", "M (mujoco vs pinocchio)"."""
    return f"{k} ({name})" if route == "engines" else f"{k} ({ROUTE_LABELS[route].replace('engine', name)})"


def _failure_line(what: str, row: dict, tolerance: float) -> str:
    if row["max_rel"] is None:
        return f"{what}: {row['note']}"
    w = row["worst"]
    return (f"{what}: max relative error {row['max_rel']:.3g} > {tolerance:g}, worst at entry "
            f"{tuple(w['index'])} of sample {w['sample']}")


def json_safe(data):
    """data with every NaN or infinite float replaced by None, its path and value listed under
    "nonfinite" (report.json is strict JSON: no NaN, no Infinity)."""
    found = []

    def walk(x, path):
        if isinstance(x, float) and not math.isfinite(x):
            found.append({"path": path, "value": repr(x)})
            return None
        if isinstance(x, dict):
            return {k: walk(v, f"{path}.{k}" if path else str(k)) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [walk(v, f"{path}[{i}]") for i, v in enumerate(x)]
        return x
    out = walk(data, "")
    out["nonfinite"] = found
    return out


def _public(quantities: dict) -> dict:
    """Rows without the arrays kept for the pictures."""
    return {k: {name: {f: v for f, v in row.items() if not f.startswith("_")}
                for name, row in rows.items()} for k, rows in quantities.items()}


def _samples_of(quantities: dict) -> int:
    return max(row["samples"] for rows in quantities.values() for row in rows.values())


def model_as_read(robot: Robot) -> dict:
    joints = []
    for j in robot.joints:
        joints.append({"name": j.name, "type": j.type,
                       "parent": "base" if j.parent < 0 else robot.joints[j.parent].name,
                       "limits": [float(x) for x in j.limits], "axis": [float(x) for x in j.axis],
                       "dh": ({k: (float(v) if isinstance(v, (int, float)) else v) for k, v in j.dh.items()}
                              if j.dh else None)})
    links = [{"name": l.name, "mass": float(l.mass), "com": np.asarray(l.com, float).tolist(),
              "inertia": np.asarray(l.inertia, float).tolist()} for l in robot.links]
    return {"name": robot.name, "kind": robot.kind, "source": str(robot.source),
            "gravity": np.asarray(robot.g, float).tolist(), "joints": joints, "links": links,
            "warnings": list(robot.warnings)}


def versions() -> dict:
    from reference.engines import ENGINES
    out = {"lagdyn": lagdyn.__version__, "python": sys.version.split()[0], "numpy": np.__version__}
    for dist in ("example-robot-data", *(DISTRIBUTIONS.get(n, n) for n in ENGINES)):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


DISTRIBUTIONS = {"pinocchio": "pin", "rtb": "roboticstoolbox-python"}     # engine -> PyPI name


def _engine_version(name: str):
    try:
        return metadata.version(DISTRIBUTIONS.get(name, name))
    except metadata.PackageNotFoundError:
        return None
