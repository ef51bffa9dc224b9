"""One comparison of dynamic models, used by the report, the conformance suite and the benchmark.

The values compared, by lagdyn (`lagdyn_values`) and by an engine (`engine_values`), at one state
(q, q̇, q̈ of shape (n,)) or a batch of states ((B, n) each):

    M     mass matrix M(q)
    C     Coriolis and centrifugal vector C(q, q̇)
    Cmat  Coriolis matrix, C(q, q̇) = Cmat q̇ (Christoffel form; not every engine offers it)
    G     gravity vector G(q)
    tau   inverse dynamics τ = M q̈ + C + G
    qdd   forward dynamics q̈ = M⁻¹(τ − C − G) from lagdyn's τ, API only

The error of a quantity X at a state (`relative_error`) is the largest entry of |X_a − X_b|
divided by the scale of X at that state (`scales`):

    s_M    = max(|M_ij|,  f_M)
    s_C    = max(|C|∞,    s_M |q̇|∞²,  f_C)       the terms h_ikm q̇_k q̇_m are of size s_M |q̇|²
    s_Cmat = max(|Cmat|,  s_M |q̇|∞,   f_Cmat)
    s_G    = max(|G|∞,    |g| Σ_k m_k ρ_k,  f_G) ρ_k = distance of link k's COM from frame 0's origin
    s_tau  = max(|τ|∞,    s_M |q̈|∞, s_C, s_G, f_tau)   the size of the terms summed in L10
    s_qdd  = s_tau: q̈ is compared by its torque residual |M (q̈_a − q̈_b)|∞, so that an
             ill-conditioned M neither hides nor inflates a difference

(the reference's magnitudes are used). The second term of each scale is the size of the terms
that rounding acts on, so a quantity zero by symmetry (G of a joint about the vertical, C of a
single link) is not compared against its own rounding noise.

The floors f_X (`robot_floors`) make the error defined where every term is zero (a point mass
on its joint's axis, a massless link, q̇ = 0): FLOOR_FRACTION of the robot's own magnitude of X,

    m* = Σ_k m_k                 (1 kg for a robot without mass)
    ℓ* = Σ_j |offsets of joint j| + max_k |ᵏr_k| + Σ_prismatic max |limit|   (1 m if zero)
                                 an upper bound of any centre of mass's distance from frame 0
    M* = m* ℓ*² + Σ_k tr I_k,  f_M = FLOOR_FRACTION M*,  f_C = f_M · 1 s⁻², f_Cmat = f_M · 1 s⁻¹,
    f_G = FLOOR_FRACTION |g|* m* ℓ*  (|g|* = |g|, or standard gravity where g = 0),
    f_tau = f_qdd = max(f_M · 1 s⁻², f_C, f_G).

FLOOR_FRACTION = 1e-6 is far below any state's scale on a sound robot (the floors never act on
the bundled robots or the example-robot-data arms), so they loosen nothing there; where every
term is zero, a difference is measured against a millionth of the robot's own size.

A value that is NaN or infinite on either side is never agreed: its error is infinite.

Who is wrong (`verdict`): given which pairs of lagdyn and the engines agree on a quantity, the
odd one out is named when all the others agree with each other and it agrees with none of them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lagdyn.com import centres_of_mass

QUANTITIES = ("M", "C", "Cmat", "G", "tau", "qdd")
DYNAMICS = ("M", "C", "G", "tau")           # what every engine offers: the report's quantities
LABELS = {"M": "M(q)", "C": "C(q, q̇)", "Cmat": "C matrix", "G": "G(q)", "tau": "τ", "qdd": "q̈ (forward)"}
FLOOR_FRACTION = 1e-6
STANDARD_GRAVITY = 9.80665                  # m/s², the gravity floor of a robot with g = 0
LAGDYN = "lagdyn"


# -- the values compared --------------------------------------------------------------------
def lagdyn_values(robot, q, qd, qdd, path: str = "api", quantities=QUANTITIES) -> dict:
    """lagdyn's values of `quantities` at one state or a batch: by its API (`path="api"`, the
    fast batched path; q̈ from its own τ) or by the literal L1–L10 (`path="literal"`, one state
    at a time; no q̈)."""
    if path == "literal":
        return _literal_values(robot, q, qd, qdd, quantities)
    if path != "api":
        raise ValueError(f"path must be 'api' or 'literal', not {path!r}")
    from lagdyn.fast import mcg
    out = {}
    M, C, G = mcg(robot, q, qd)                                      # one kinematics pass
    every = {"M": lambda: M, "C": lambda: C, "G": lambda: G,
             "Cmat": lambda: robot.coriolis_matrix(q, qd),
             "tau": lambda: robot.inverse_dynamics(q, qd, qdd)}
    for k in quantities:
        if k in every:
            out[k] = np.asarray(every[k](), float)
    if "qdd" in quantities:
        tau = out["tau"] if "tau" in out else robot.inverse_dynamics(q, qd, qdd)
        out["qdd"] = np.asarray(robot.forward_dynamics(q, qd, tau), float)
    return out


def _literal_values(robot, q, qd, qdd, quantities) -> dict:
    import lagdyn
    q, qd, qdd = (np.asarray(x, float) for x in (q, qd, qdd))
    single = q.ndim == 1
    states = zip(*(np.atleast_2d(x) for x in (q, qd, qdd)))
    out: dict = {k: [] for k in quantities if k != "qdd"}
    for q1, qd1, qdd1 in states:
        le = lagdyn.lagrange_euler(robot, q1, qd1, qdd1)
        one = {"M": le.M, "C": le.C, "G": le.G, "tau": le.tau}
        if "Cmat" in out:
            one["Cmat"] = np.einsum("ikm,m->ik", le.h, qd1)           # C_ik = Σ_m h_ikm q̇_m
        for k in out:
            out[k].append(one[k])
    return {k: np.asarray(v[0] if single else v, float) for k, v in out.items()}


def engine_values(eng, q, qd, qdd, tau_in=None, quantities=QUANTITIES, errors: str = "raise") -> dict:
    """The engine's values of `quantities` at the same states (q̈ only from τ_in, when given; the
    Coriolis matrix only where the engine offers one). errors="keep" keeps a failing call as its
    exception in place of the value, so that a report can say what went wrong."""
    calls = {"M": lambda: eng.mass_matrix(q), "C": lambda: eng.coriolis(q, qd),
             "Cmat": lambda: eng.coriolis_matrix(q, qd), "G": lambda: eng.gravity(q),
             "tau": lambda: eng.inverse_dynamics(q, qd, qdd),
             "qdd": lambda: eng.forward_dynamics(q, qd, tau_in)}
    out = {}
    for k in quantities:
        if k == "qdd" and tau_in is None:
            continue
        try:
            out[k] = np.asarray(calls[k](), float)
        except NotImplementedError:
            if k != "Cmat":
                raise
        except Exception as e:            # noqa: BLE001 - kept, named in the report
            if errors != "keep":
                raise
            out[k] = e
    return out


# -- scales -----------------------------------------------------------------------------------
def robot_floors(robot) -> dict[str, float]:
    """f_X for each quantity: FLOOR_FRACTION of the robot's own magnitude (module docstring)."""
    mass = sum(float(l.mass) for l in robot.links) or 1.0
    reach = sum(np.linalg.norm(j.pre[:3, 3]) + np.linalg.norm(j.post[:3, 3]) for j in robot.joints)
    reach += max((float(np.linalg.norm(l.com)) for l in robot.links), default=0.0)
    reach += sum(max(abs(j.limits[0]), abs(j.limits[1])) for j in robot.joints if j.type == "prismatic")
    reach = float(reach) or 1.0
    g = float(np.linalg.norm(robot.g)) or STANDARD_GRAVITY
    f_M = FLOOR_FRACTION * (mass * reach ** 2 + sum(float(np.trace(l.inertia)) for l in robot.links))
    f_G = FLOOR_FRACTION * g * mass * reach
    f = {"M": f_M, "C": f_M, "Cmat": f_M, "G": f_G}
    f["tau"] = f["qdd"] = max(f_M, f_G)
    return f


def gravity_scale(robot, q):
    """|g| Σ_k m_k ρ_k, ρ_k the distance of link k's COM from the origin of frame 0; a float for
    one state, (B,) for a batch."""
    m = np.array([l.mass for l in robot.links], dtype=float)
    rho = np.linalg.norm(centres_of_mass(robot, q), axis=-1)
    return np.linalg.norm(robot.g) * np.einsum("k,...k->...", m, rho)


def scales(robot, ref: dict, q, qd, qdd, floors: dict | None = None) -> dict:
    """The scale of each quantity in `ref` at each state (module docstring): floats for one
    state, (B,) arrays for a batch. `floors` defaults to robot_floors(robot)."""
    f = robot_floors(robot) if floors is None else floors
    q, qd, qdd = (np.asarray(x, float) for x in (q, qd, qdd))
    batch = q.ndim - 1                                        # 0 for one state, 1 for a batch

    def size(x):                                             # max |entry| per state
        x = np.abs(np.asarray(x, float))
        return x.reshape(x.shape[:batch] + (-1,)).max(axis=-1, initial=0.0)
    vq, aq = size(qd), size(qdd)
    s = {"M": np.maximum(size(ref["M"]), f["M"])}
    s["C"] = np.maximum.reduce([size(ref["C"]) if "C" in ref else 0 * vq, s["M"] * vq ** 2, f["C"] + 0 * vq])
    s["Cmat"] = np.maximum.reduce([size(ref["Cmat"]) if "Cmat" in ref else 0 * vq, s["M"] * vq,
                                   f["Cmat"] + 0 * vq])
    s["G"] = np.maximum.reduce([size(ref["G"]) if "G" in ref else 0 * vq, gravity_scale(robot, q),
                                f["G"] + 0 * vq])
    s["tau"] = np.maximum.reduce([size(ref["tau"]) if "tau" in ref else 0 * vq, s["M"] * aq, s["C"],
                                  s["G"], f["tau"] + 0 * vq])
    s["qdd"] = s["tau"]
    return {k: (float(v) if batch == 0 else np.asarray(v, float)) for k, v in s.items()}


# -- the error ----------------------------------------------------------------------------------
def difference(quantity: str, a, b, M=None) -> np.ndarray:
    """|a − b| entry by entry; for q̈ the torque residual |M (a − b)| (M: the mass matrix)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"{quantity}: shapes differ: {a.shape} vs {b.shape}")
    with np.errstate(invalid="ignore", over="ignore"):
        d = a - b
        if quantity == "qdd":
            d = np.einsum("...ij,...j->...i", np.asarray(M, float), d)
        d = np.abs(d)
    d[~(np.isfinite(a) & np.isfinite(b))] = math.inf        # NaN or inf on either side: never agreed
    d[~np.isfinite(d)] = math.inf
    return d


@dataclass
class Comparison:
    """a against b on a batch of K states: per-state errors and where the worst one is."""
    abs: np.ndarray          # (K,) max over entries of the difference
    rel: np.ndarray          # (K,) abs / scale; inf where a value is not finite
    entry_max: np.ndarray    # max over states of the difference, per entry
    sample: int              # the state of the largest relative error
    index: tuple             # its entry

    @property
    def max_rel(self) -> float:
        return float(self.rel[self.sample])

    @property
    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.rel)))

    def agrees(self, tolerance: float) -> bool:
        return self.finite and self.max_rel <= tolerance


def relative_error(quantity: str, a, b, scale, M=None) -> np.ndarray:
    """Per state: max over entries of difference(quantity, a, b) / scale. a, b of one state
    give a float; of K states ((K, ...)) with scale (K,) give (K,)."""
    a = np.asarray(a, float)
    d = difference(quantity, a, b, M)
    batch = np.ndim(scale)
    per = d.reshape(d.shape[:batch] + (-1,)).max(axis=-1, initial=0.0)
    return per / np.asarray(scale, float)


def compare(quantity: str, a, b, scale, M=None) -> Comparison:
    """a against b over K states (a, b: (K, ...), scale: (K,))."""
    d = difference(quantity, a, b, M)
    K = d.shape[0]
    flat = d.reshape(K, -1)
    per = flat.max(axis=1, initial=0.0)
    rel = per / np.asarray(scale, float)
    k = int(np.argmax(rel)) if K else 0
    entry = int(np.argmax(flat[k])) if flat.size else 0
    index = tuple(int(i) for i in np.unravel_index(entry, d.shape[1:])) if d.ndim > 1 else ()
    return Comparison(per, rel, flat.max(axis=0).reshape(d.shape[1:]), k, index)


# -- who is wrong ---------------------------------------------------------------------------------
AGREE, LAGDYN_ODD, ENGINE_ODD, NO_MAJORITY = "agree", "lagdyn", "engine", "no_majority"


@dataclass(frozen=True)
class Verdict:
    """kind: "agree" (every pair compared agrees), "lagdyn" (lagdyn disagrees with every engine,
    which agree with each other), "engine" (engine `odd` disagrees with lagdyn and the other
    engines, which agree with each other) or "no_majority"; text: the verdict in words."""
    kind: str
    odd: str | None
    text: str
    cause: str | None = None       # the odd engine's known cause, as given to verdict()

    def as_dict(self) -> dict:
        return {"kind": self.kind, "odd": self.odd, "text": self.text, "cause": self.cause}


def verdict(agree: dict[tuple[str, str], bool], causes: dict[str, str] | None = None) -> Verdict:
    """Who is the odd one out, from which pairs agree: {(a, b): a and b agree} over lagdyn and the
    engines (a pair not in the table was not compared). One party is named when it disagrees with
    every other it was compared with, at least two others remain, and those all agree with each
    other; `causes` gives an engine's documented cause, added to its verdict."""
    table = {frozenset(p): bool(ok) for p, ok in agree.items() if p[0] != p[1]}
    seen = list(dict.fromkeys(x for p in agree for x in p))          # the table's order
    parties = [LAGDYN] * (LAGDYN in seen) + [x for x in seen if x != LAGDYN]
    if all(table.values()):
        return Verdict(AGREE, None, _and(parties) + " agree" if len(parties) > 1 else "nothing to compare")
    for x in parties:
        others = [y for y in parties if y != x]
        against = [table[frozenset((x, y))] for y in others if frozenset((x, y)) in table]
        rest = [table.get(frozenset((y, z))) for i, y in enumerate(others) for z in others[i + 1:]]
        if len(others) >= 2 and against and not any(against) and rest and all(r is True for r in rest):
            if x == LAGDYN:
                return Verdict(LAGDYN_ODD, x, "lagdyn disagrees with every engine")
            cause = (causes or {}).get(x)
            return Verdict(ENGINE_ODD, x, f"engine {x} disagrees with lagdyn and the other engines"
                           + (f" (known cause: {cause})" if cause else ""), cause or None)
    split = [" vs ".join(sorted(p, key=parties.index)) for p, ok in table.items() if not ok]
    return Verdict(NO_MAJORITY, None, "no majority (" + ", ".join(split) + " disagree"
                   + (", and no third computes it)" if len(parties) == 2 else ")"))


def _and(names: list[str]) -> str:
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
