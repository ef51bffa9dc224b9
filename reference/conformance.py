"""Does lagdyn agree with the reference engines (reference.engines.ENGINES), and do they agree
with each other? The comparison core of the conformance suite.

For one robot, one engine and one state (q, q̇, q̈), `compare` sets lagdyn's values, by its API
(`lagdyn.fast`) or by the literal steps L1–L10 (`lagdyn.lagrange_euler`), against the engine's
for each quantity:

    M     mass matrix M(q)
    C     Coriolis and centrifugal vector C(q, q̇)
    Cmat  Coriolis matrix, C(q, q̇) = Cmat q̇ (Christoffel form; Pinocchio only)
    G     gravity vector G(q)
    tau   inverse dynamics τ = M q̈ + C + G
    qdd   forward dynamics q̈ = M⁻¹(τ − C − G), API only

Tolerance rule. The error of a quantity X is the largest entry of |X_lagdyn − X_engine| divided
by the scale of X at that state, and must not exceed RTOL:

    s_M    = max |M_ij|
    s_C    = max(|C|∞,    s_M |q̇|∞²)          the terms h_ikm q̇_k q̇_m are of size s_M |q̇|²
    s_Cmat = max(|Cmat|,  s_M |q̇|∞)
    s_G    = max(|G|∞,    |g| Σ_k m_k ρ_k)     ρ_k = distance of link k's COM from frame 0's origin
    s_tau  = max(|τ|∞,    s_M |q̈|∞, s_C, s_G)  the size of the terms summed in L10
    qdd    is compared by its torque residual |M (q̈_lagdyn − q̈_engine)|∞ / s_tau, so that an
           ill-conditioned M does not hide nor inflate a difference; and only where M is
           invertible in double precision, cond(M) ≤ COND_MAX (a humanoid's massless gimbal
           links make M singular at gimbal lock, where q̈ is not determined)

(X_engine's magnitudes are used.) The second term of each scale is the size of the terms that
rounding acts on, so a quantity that is zero by symmetry (G of a joint about the vertical,
C of a single link) is not compared against its own rounding noise. Double precision gives
errors of 1e-16 to 1e-14; RTOL = 1e-12 leaves room for that and for MuJoCo's inertia floor on
point masses (`lagdyn.export.MJCF_MIN_INERTIA`), and is 100 times stricter than the 1e-10 bar.

Expected discrepancies (`EXPECTED`) are robot × engine pairs where an engine cannot take the
robot as its file gives it; each names its cause and a check that the cause is really there.
An engine that does not take a robot's kind at all (rtb and URDF robots) says why itself
(`reference.engines.refusal`). Engines are also compared with each other, pairwise, on the same
states (`pairs`, rows with `pair` set): the same quantities, scales and RTOL, engine A in the
place of lagdyn.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

import lagdyn

from .comparison import LABELS, QUANTITIES, engine_values, gravity_scale, lagdyn_values, scales  # noqa: F401 (the suite's names)
from .comparison import difference
from .engines import ENGINES, EngineError, engine, refusal

RTOL = 1e-12
COND_MAX = 1e10
PATHS = ("api", "literal")
PATH_LABELS = {"api": "lagdyn API", "literal": "literal L1–L10"}


# -- one comparison -----------------------------------------------------------------------
@dataclass
class Finding:
    """The worst disagreement seen for one robot × engine × quantity × lagdyn path."""
    robot: str
    engine: str
    quantity: str
    path: str = "api"
    error: float = 0.0
    entry: tuple = ()
    ours: float = math.nan
    theirs: float = math.nan
    scale: float = math.nan
    state: dict = field(default_factory=dict)
    samples: int = 0

    @property
    def ok(self) -> bool:
        return self.error <= RTOL

    def merge(self, other: "Finding") -> "Finding":
        worst = other if other.error > self.error or not self.samples else self
        out = Finding(**{**worst.__dict__})
        out.samples = self.samples + other.samples
        return out

    def message(self) -> str:
        st = ", ".join(f"{k}=[{', '.join(repr(float(x)) for x in np.ravel(v))}]"   # round-trips exactly
                       for k, v in self.state.items())
        return (f"robot {self.robot}: {LABELS[self.quantity]} by {PATH_LABELS[self.path]} vs {self.engine}, "
                f"entry {self.entry}: lagdyn {self.ours!r}, {self.engine} {self.theirs!r}; "
                f"relative error {self.error:.3e} (scale {self.scale:.6g}) > {RTOL:.0e} at {st}")


def compare(robot, eng, q, qd, qdd, path: str = "api", ours: dict | None = None) -> list[Finding]:
    """One Finding per quantity for the state (q, q̇, q̈), in QUANTITIES order. `ours` may hold
    lagdyn's values already computed (the literal path, shared by both engines)."""
    q, qd, qdd = (np.asarray(x, float) for x in (q, qd, qdd))
    ours = lagdyn_values(robot, q, qd, qdd, path) if ours is None else ours
    theirs = engine_values(eng, q, qd, qdd, ours.get("tau") if path == "api" else None)
    s = scales(robot, theirs, q, qd, qdd)
    state = {"q": q, "qd": qd, "qdd": qdd}
    out = []
    for k in QUANTITIES:
        if k not in ours or k not in theirs:
            continue
        if k == "qdd" and np.linalg.cond(theirs["M"]) > COND_MAX:
            continue
        a, b = np.asarray(ours[k]), np.asarray(theirs[k])
        if a.shape != b.shape:
            raise ValueError(f"{robot.name}: {k} has shape {a.shape} in lagdyn, {b.shape} in {eng.name}")
        d = difference(k, a, b, ours["M"])            # inf where either side is not finite
        idx = np.unravel_index(int(np.argmax(d)), d.shape)
        err = float(d[idx] / s[k])
        out.append(Finding(robot.name, eng.name, k, path, err, tuple(int(i) for i in idx),
                           float(a[idx]), float(b[idx]), float(s[k]), state, 1))
    return out


# -- states ---------------------------------------------------------------------------------
def special_values(lo: float, hi: float, kind: str) -> list[float]:
    """Joint values where axes of common arms line up (0, ±π/2, ±π for a revolute joint, 0 for a
    prismatic one) that lie within [lo, hi], and the limits themselves."""
    vals = [0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi] if kind == "revolute" else [0.0]
    return [lo, hi] + [v for v in vals if lo <= v <= hi]


def sample_states(robot, n: int, seed: int = 0):
    """n states (Q, Q̇, Q̈) of shape (n, dof): the first three are q = all special value 0 (or the
    nearest limit) at rest, the lower and the upper limits; then each joint is, at random,
    uniform within its limits, at a limit, or at/near a special value (±1e-7: near singular);
    velocities and accelerations are zero, ordinary (σ = 1) or large (σ = 100) per state."""
    rng = np.random.default_rng(seed)
    lim = robot.limits
    dof = robot.dof
    Q = np.empty((n, dof))
    for i in range(n):
        for j, joint in enumerate(robot.joints):
            lo, hi = lim[j]
            if i == 0:
                Q[i, j] = min(max(0.0, lo), hi)
                continue
            if i in (1, 2):
                Q[i, j] = lo if i == 1 else hi
                continue
            u = rng.random()
            if u < 0.5:
                Q[i, j] = rng.uniform(lo, hi)
            else:
                v = rng.choice(special_values(lo, hi, joint.type))
                Q[i, j] = float(np.clip(v + (rng.uniform(-1e-7, 1e-7) if u < 0.75 else 0.0), lo, hi))
    kinds = rng.choice(["zero", "ordinary", "large", "mixed"], size=(2, n), p=[0.15, 0.45, 0.2, 0.2])
    kinds[:, 0] = "zero"
    QD, QDD = (np.array([_vector(rng, k, dof) for k in row]) for row in kinds)
    return Q, QD, QDD


def _vector(rng, kind, dof):
    if kind == "zero":
        return np.zeros(dof)
    if kind == "ordinary":
        return rng.normal(size=dof)
    if kind == "large":
        return 100 * rng.normal(size=dof)
    return rng.normal(size=dof) * (rng.random(dof) < 0.5) * rng.choice([1, 100], size=dof)


# -- expected discrepancies -------------------------------------------------------------------
@dataclass(frozen=True)
class Expected:
    """A robot an engine cannot take as its file gives it. `error` must appear in the EngineError,
    which names the offending element; `confirm(robot, element)` returns the evidence (non-empty)
    that lagdyn's own reading of the file shows `cause` on that very element."""
    robot: str
    engine: str
    error: str
    cause: str
    confirm: object


def _broken_triangle(robot, element: str) -> str:
    return "; ".join(w for w in robot.warnings if f"link '{element}'" in w and "triangle inequality" in w)


def _massless_moving(robot, element: str) -> str:
    for link in robot.links:
        if link.name == element and link.mass == 0 and not np.any(link.inertia):
            return f"lagdyn reads link '{element}' as massless, moved by joint '{robot.joints[robot.link_index(element)].name}'"
    return ""


EXPECTED = [
    Expected("romeo_small", "mujoco", "inertia must satisfy A + B >= C",
             "the URDF gives inertias whose principal moments break the triangle inequality; "
             "MuJoCo refuses them (balanceinertia=\"false\": no inertia is changed), Pinocchio and "
             "lagdyn take them as written", _broken_triangle),
    Expected("romeo_small", "drake", "replaced the inertia",
             "the URDF gives inertias whose principal moments break the triangle inequality; "
             "Drake's URDF parser puts an isotropic inertia in their place (with a warning), "
             "which the engine refuses to take (no inertia is changed); Pinocchio and lagdyn "
             "take them as written", _broken_triangle),
    Expected("human", "mujoco", "mass and inertia of moving bodies must be larger than mjMINVAL",
             "the URDF builds ball joints from chains of revolute joints through links without "
             "<inertial>; MuJoCo refuses a moving body without mass, Pinocchio and lagdyn take "
             "them as massless", _massless_moving),
]


def expected(robot_name: str, engine_name: str) -> Expected | None:
    for e in EXPECTED:
        if (e.robot, e.engine) == (robot_name, engine_name):
            return e
    return None


def check_expected(e: Expected, robot) -> tuple[str, str]:
    """(evidence, problem) for expected discrepancy `e`: evidence that the engine refuses the
    robot with the expected error and that lagdyn's reading of the file shows the cause on the
    element it names; problem is "" when it does, else what is not as expected (a finding)."""
    try:
        engine(e.engine, robot)
    except EngineError as err:
        if e.error not in str(err):
            return "", f"{e.robot} in {e.engine}: expected the error '{e.error}', got: {err}"
        found = re.search(r"(?:Element name|link) '([^']+)'", str(err))
        evidence = e.confirm(robot, found.group(1)) if found else ""
        if not evidence:
            return "", (f"{e.robot} in {e.engine}: failed as expected, but the named cause is not "
                        f"found in the file: {e.cause}")
        return f"{err.message} — {evidence}", ""
    return "", (f"{e.robot} in {e.engine}: expected to fail ({e.error}), but it loads: remove it "
                "from reference.conformance.EXPECTED and compare it")


# -- robots -------------------------------------------------------------------------------------
def suite_robots() -> dict[str, str]:
    """name -> what it is: every bundled robot file and every example-robot-data arm."""
    from lagdyn.catalog import ARMS
    out = {name: "robot file" for name in lagdyn.bundled()}
    out.update({name: "example-robot-data arm" for name in ARMS})
    return out


def other_robots() -> dict[str, str]:
    """Robots loadable by name that are not arms, kept in the table for their discrepancies."""
    from lagdyn.catalog import OTHERS
    return {name: "example-robot-data humanoid (fixed base)" for name in OTHERS}


def literal_samples(dof: int, samples: int) -> int:
    """Samples for the O(n⁴) literal path: `samples` up to 7 DoF, then fewer as (7/n)³, ≥ 3."""
    return max(3, min(samples, int(samples * (7 / dof) ** 3)))


# -- the table ---------------------------------------------------------------------------------
@dataclass
class Row:
    """One robot × engine (or, with `pair`, engine A × engine B: findings of B against A)."""
    robot: str
    kind: str
    dof: int
    engine: str
    version: str = ""
    source: str = ""
    findings: dict = field(default_factory=dict)      # (quantity, path) -> Finding
    discrepancy: str = ""                             # expected: cause and evidence
    warnings: list = field(default_factory=list)
    refused: str = ""                                 # the engine does not take this kind of robot
    problem: str = ""                                 # not as expected: a finding, the run fails
    pair: tuple = ()                                  # (A, B) for engine vs engine

    @property
    def ok(self) -> bool:
        return not self.problem and all(f.ok for f in self.findings.values())


def _merge(row: Row, found: list[Finding], path: str):
    for f in found:
        key = (f.quantity, path)
        row.findings[key] = row.findings[key].merge(f) if key in row.findings else f


def conformance(samples: int = 200, seed: int = 0, robots: dict | None = None, progress=None) -> list[Row]:
    """Every robot × engine: the worst error of each quantity over `samples` states (API) and
    `literal_samples` states (L1–L10); then every pair of engines that took the robot, on the
    API states. `progress(text)` is called before each robot × engine."""
    robots = {**suite_robots(), **other_robots()} if robots is None else robots
    rows = []
    for name, kind in robots.items():
        robot = lagdyn.load(name)
        Q, QD, QDD = sample_states(robot, samples, seed)
        n_lit = literal_samples(robot.dof, samples) if robot.dof <= 20 else 0
        literal = [lagdyn_values(robot, Q[i], QD[i], QDD[i], "literal") for i in range(n_lit)]
        loaded = {}
        for ename in ENGINES:
            if progress:
                progress(f"{name} × {ename}")
            row = Row(name, kind, robot.dof, ename)
            rows.append(row)
            row.refused = refusal(ename, robot) or ""
            if row.refused:
                continue
            exp = expected(name, ename)
            if exp is not None:
                evidence, row.problem = check_expected(exp, robot)
                row.discrepancy = f"{exp.cause} ({evidence or row.problem})"
                continue
            try:
                eng = engine(ename, robot)
            except EngineError as err:
                row.problem = f"{err} (not in reference.conformance.EXPECTED)"
                continue
            loaded[ename] = eng
            row.version, row.source = eng.version, eng.source
            for i in range(samples):
                _merge(row, compare(robot, eng, Q[i], QD[i], QDD[i], "api"), "api")
            for i in range(n_lit):
                _merge(row, compare(robot, eng, Q[i], QD[i], QDD[i], "literal", literal[i]), "literal")
            row.warnings = list(eng.warnings)
        rows += pairs(robot, name, kind, loaded, Q, QD, QDD, progress)
    return rows


def pairs(robot, name, kind, loaded: dict, Q, QD, QDD, progress=None) -> list[Row]:
    """Engine B against engine A on the same states, for every pair A < B (ENGINES order)."""
    values = {}
    for ename, eng in loaded.items():
        values[ename] = []
        for i in range(len(Q)):
            v = engine_values(eng, Q[i], QD[i], QDD[i])
            v["qdd"] = eng.forward_dynamics(Q[i], QD[i], v["tau"])     # A's q̈ from A's τ
            values[ename].append(v)
    out = []
    names = list(loaded)
    for k, a in enumerate(names):
        for b in names[k + 1:]:
            if progress:
                progress(f"{name}: {a} × {b}")
            row = Row(name, kind, robot.dof, f"{a} vs {b}", pair=(a, b))
            for i in range(len(Q)):
                _merge(row, compare(robot, loaded[b], Q[i], QD[i], QDD[i], "api", values[a][i]), "api")
            out.append(row)
    return out


def pair_message(f: Finding, pair: tuple) -> str:
    a, b = pair
    st = ", ".join(f"{k}=[{', '.join(repr(float(x)) for x in np.ravel(v))}]" for k, v in f.state.items())
    return (f"robot {f.robot}: {LABELS[f.quantity]}, {b} vs {a}, entry {f.entry}: {a} {f.ours!r}, "
            f"{b} {f.theirs!r}; relative error {f.error:.3e} (scale {f.scale:.6g}) > {RTOL:.0e} at {st}")


ENGINE_LABELS = {"pinocchio": "Pinocchio", "mujoco": "MuJoCo", "drake": "Drake", "rtb": "Robotics Toolbox"}


def markdown(rows: list[Row], samples: int, seed: int, command: str) -> str:
    """reports/conformance.md: one line per robot × engine × quantity, then engine vs engine."""
    single = [r for r in rows if not r.pair]
    pair_rows = [r for r in rows if r.pair]
    fails = [(r, f) for r in rows for f in r.findings.values() if not f.ok]
    problems = [r for r in rows if r.problem]
    robots = list(dict.fromkeys(r.robot for r in single))
    lines = _md_header(rows, single, samples, seed, command, fails, problems)
    lines += _md_summary(single)
    lines += _md_pair_summary(pair_rows, robots)
    table, notes, refusals = _md_quantities(single)
    lines += table
    lines += _md_pair_quantities(pair_rows)
    lines += _md_notes(single, refusals, notes, problems, fails)
    return "\n".join(lines) + "\n"


def _label(e: str) -> str:
    return ENGINE_LABELS.get(e, e)


def _md_header(rows, single, samples, seed, command, fails, problems) -> list[str]:
    """Title, versions, how errors are measured and the worst error over the suite's robots."""
    import platform
    versions = {}
    for r in single:
        if r.version:
            versions.setdefault(r.engine, r.version)
    suite = [r for r in rows if r.robot in suite_robots()]
    worst = max((f.error for r in suite if not r.pair for f in r.findings.values()), default=0.0)
    worst_pair = max((f.error for r in suite if r.pair for f in r.findings.values()), default=0.0)
    return [
        "# Conformance: lagdyn against " + ", ".join(_label(e) for e in ENGINES[:-1]) + f" and {_label(ENGINES[-1])}", "",
        f"Generated by `{command}` (lagdyn {lagdyn.__version__}, "
        + ", ".join(f"{_label(e)} {versions[e]}" for e in ENGINES if e in versions)
        + f", NumPy {np.__version__}, Python {platform.python_version()}).",
        "How the suite works, the tolerance rule and why the engines are independent: docs/conformance.md.", "",
        f"Relative error = max |lagdyn − engine| / scale of the quantity at that state; the suite "
        f"asserts {RTOL:.0e} (the acceptance bar is 1e-10). States: {samples} per robot for the "
        f"lagdyn API (seed {seed}: rest at 0, both limits, then uniform, at limits, at and near 0/±π/2/±π, with zero, ordinary and large "
        "velocities and accelerations); fewer for the O(n⁴) literal L1–L10 path, as counted; "
        f"q̈ only where cond(M) ≤ {COND_MAX:.0e}. Engine vs engine: the same {samples} states, the "
        "same scales and bar, the first engine in the place of lagdyn.", "",
        f"**Worst error over the suite's robots: lagdyn vs an engine {worst:.1e}, engine vs engine "
        f"{worst_pair:.1e}" + (f"; {len(fails)} above the bar (marked ✗)" if fails else "; every one within the bar")
        + (f"; {len(problems)} not as expected (below)" if problems else "") + ".**", "",
    ]


def _md_summary(single) -> list[str]:
    """One line per robot: its worst error against each engine."""
    lines = ["## Summary: worst over M, C, C matrix, G, τ, q̈ and both lagdyn paths", "",
             "| robot | DoF | what | " + " | ".join(ENGINES) + " |", "|---|---|---|" + "---|" * len(ENGINES)]
    by_robot: dict[str, dict] = {}
    for r in single:
        by_robot.setdefault(r.robot, {"row": r})[r.engine] = _summary_cell(r)
    for name, d in by_robot.items():
        cells = " | ".join(d.get(e, "—") for e in ENGINES)
        lines.append(f"| {name} | {d['row'].dof} | {d['row'].kind} | {cells} |")
    return lines


def _md_pair_summary(pair_rows, robots) -> list[str]:
    """One line per robot: its worst error for each pair of engines."""
    all_pairs = [(a, b) for k, a in enumerate(ENGINES) for b in ENGINES[k + 1:]]
    lines = ["", "## Summary, engine vs engine: worst over M, C, C matrix, G, τ, q̈", "",
             "| robot | " + " | ".join(f"{a} vs {b}" for a, b in all_pairs) + " |",
             "|---|" + "---|" * len(all_pairs)]
    by_pair: dict[str, dict] = {}
    for r in pair_rows:
        by_pair.setdefault(r.robot, {})[r.pair] = _summary_cell(r)
    for name in robots:
        lines.append(f"| {name} | " + " | ".join(by_pair.get(name, {}).get(p, "—") for p in all_pairs) + " |")
    return lines


def _md_quantities(single):
    """Every robot × engine × quantity: (lines, notes on robots not compared, refusals by reason)."""
    lines = [
        "", "## Every robot × engine × quantity", "",
        "| robot | DoF | engine | quantity | lagdyn API: worst | samples | literal L1–L10: worst | samples | |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    notes, refusals = [], {}
    for r in single:
        if r.refused:
            lines.append(f"| {r.robot} | {r.dof} | {r.engine} | — | refused | 0 | — | 0 | see note |")
            refusals.setdefault(r.refused, []).append(r.robot)
            continue
        if r.discrepancy or (r.problem and not r.findings):
            what = "expected discrepancy" if r.discrepancy else "not loaded"
            lines.append(f"| {r.robot} | {r.dof} | {r.engine} | — | {what} | 0 | — | 0 | see note |")
            notes.append(f"- **{r.robot} × {r.engine}** (not compared): {r.discrepancy or r.problem}")
            continue
        lines += [_md_quantity_line(r, k) for k in QUANTITIES]
    return lines, notes, refusals


def _md_quantity_line(r: Row, k: str) -> str:
    """One robot × engine × quantity line: both lagdyn paths' worst error and sample count."""
    api, lit = r.findings.get((k, "api")), r.findings.get((k, "literal"))
    if api is None and lit is None:
        why = f"{_label(r.engine)} offers no Coriolis matrix" if k == "Cmat" else "not offered"
        return f"| {r.robot} | {r.dof} | {r.engine} | {LABELS[k]} | n/a | 0 | n/a | 0 | {why} |"
    cell = lambda f: (f"{f.error:.1e} at {f.entry}", str(f.samples)) if f else ("—", "0")
    a, b = cell(api), cell(lit)
    mark = "✓" if all(f.ok for f in (api, lit) if f) else "✗"
    return f"| {r.robot} | {r.dof} | {r.engine} | {LABELS[k]} | {a[0]} | {a[1]} | {b[0]} | {b[1]} | {mark} |"


def _md_pair_quantities(pair_rows) -> list[str]:
    """Every robot × pair of engines × quantity."""
    lines = ["", "## Engine vs engine × quantity", "",
             "| robot | engines | quantity | worst | samples | |", "|---|---|---|---|---|---|"]
    for r in pair_rows:
        for k in QUANTITIES:
            f = r.findings.get((k, "api"))
            if f is None:
                continue
            lines.append(f"| {r.robot} | {r.engine} | {LABELS[k]} | {f.error:.1e} at {f.entry} | {f.samples} | "
                         f"{'✓' if f.ok else '✗'} |")
    return lines


def _md_notes(single, refusals, notes, problems, fails) -> list[str]:
    """Sources, refusals, expected discrepancies, surprises and errors above the bar."""
    lines = ["", "## Sources and what the engines changed", ""]
    for r in single:
        if r.source:
            w = "; ".join(r.warnings) if r.warnings else "nothing"
            lines.append(f"- **{r.robot} × {r.engine} {r.version}**: {r.source}. Changed or noted: {w}.")
    if refusals:
        lines += ["", "## Robots an engine does not take (by kind)", ""]
        lines += [f"- {why}: {', '.join(names)}." for why, names in refusals.items()]
    if notes:
        lines += ["", "## Expected discrepancies (robots outside the suite's arms, asserted by the tests)", ""] + notes
    if problems:
        lines += ["", "## Not as expected", ""] + [f"- **{r.robot} × {r.engine}**: {r.problem}" for r in problems]
    if fails:
        lines += ["", "## Above the bar", ""] + [
            f"- {pair_message(f, r.pair) if r.pair else f.message()}" for r, f in fails]
    return lines


def _summary_cell(r: Row) -> str:
    if r.refused:
        return "refused (below)"
    if r.discrepancy:
        return "expected discrepancy (below)" + (" ✗" if r.problem else "")
    if r.problem and not r.findings:
        return "not loaded ✗"
    worst = max(f.error for f in r.findings.values())
    return f"{worst:.1e}" + ("" if r.ok else " ✗")
