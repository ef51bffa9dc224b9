"""`compare(a, b)`: do two descriptions describe the same robot, and if not, where do they differ.

Steps (docs/compare.md):
1. match.py: joints matched (by order along the chains, or by names), the sign and zero offset of
   each joint found from the kinematics, the two bases aligned (Kabsch on joint-axis points and
   directions); B1 = B in A's joint order, zero and world.
2. The axes of both over sampled states: the first joint whose axis differs, by how much.
3. dynamics.py: B2 = B1 with link frames placed like A's; joint by joint and link by link the
   physical differences (axis, placement; mass, centre of mass, inertia about it).
4. Each difference alone on A (a hybrid robot): its effect on M, C, G, τ over the samples, and
   whether the regressor lets it change τ at all (its projection on the base parameters).
5. The verdict: "same robot", "same dynamics, different descriptions", or "different" with the
   differences that change τ, largest first.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

import lagdyn
from lagdyn import regressor as reg
from lagdyn import transforms as tf
from lagdyn.model import Robot

from . import dynamics as dy
from . import match as mt

DEFAULT_TOLERANCE = 1e-9        # relative: lengths to the arm's size, masses to the largest, ...
KINEMATIC_STATES = 64           # states at which the axes are compared
BASE_PARAMETER_STATES = 40      # states stacked for the base parameters (≥ 4 rows per column)
VERDICT_ITEMS = 5               # differences named in the verdict line
N_PARAMS = reg.N_PARAMETERS
SAME_ROBOT, SAME_DYNAMICS, DIFFERENT = "same robot", "same dynamics, different descriptions", "different"


@dataclass
class Comparison:
    """compare.json's content (`data`) and what the picture is drawn from."""
    data: dict
    A: Robot = None
    B1: Robot = None
    states: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def same_dynamics(self) -> bool:
        return self.data["verdict"]["status"] != DIFFERENT


def _load(x):
    return x if isinstance(x, Robot) else lagdyn.load(x)


def _wrap(x, kind):
    """An offset in (−π, π] for a revolute joint."""
    if kind != "revolute":
        return float(x)
    w = float(np.angle(np.exp(1j * x)))
    return np.pi if w <= -np.pi + 1e-12 else w


def _fmt_len(x):
    return f"{x * 1e3:.4g} mm"


def _vec(v):
    return [float(x) for x in v]


@dataclass
class _Pair:
    """The two robots once matched, and what every stage measures them with."""
    A: Robot
    B: Robot
    m: mt.Match
    B1: Robot
    B2: Robot
    H: list
    L: float
    order: list
    jn: list
    bn: list
    ln: list
    lbn: list
    states: tuple
    ref: dict
    sc: dict
    tolerance: float

    def measure(self, robot):
        """The effect of `robot` against A over the samples: (per quantity, largest)."""
        e = dy.effect(self.ref, dy.values(robot, self.states), self.sc)
        return e, max(e.values())


def compare(a, b, *, joints: dict | None = None, samples: int = 1000, seed: int = 0,
            tolerance: float = DEFAULT_TOLERANCE, command: str = "") -> Comparison:
    """Compare robot `a` (the reference) with robot `b`: Robots, paths or names `lagdyn.load`
    takes. `joints` maps names of A's joints to B's ({} or None: by order along the chains)."""
    _check_arguments(samples, tolerance, joints)
    t0 = time.perf_counter()
    p = _matched(a, b, joints, samples, seed, tolerance)
    overall = dy.effect(p.ref, dy.values(p.B1, p.states), p.sc)
    consistency = dy.effect(dy.values(p.B1, p.states), dy.values(p.B2, p.states), p.sc)
    bp = reg.base_parameters(p.A, BASE_PARAMETER_STATES, seed)
    kin = _kinematics(p)
    diffs, desc = [], []
    for i in p.order:
        _joint_differences(p, i, kin["rows"][i], diffs, desc)
    rot, shift = _gravity_and_base(p, diffs, desc)
    WA, W2 = p.A.forward_kinematics(mt.zero(p.A)), p.B2.forward_kinematics(mt.zero(p.B2))
    link_rows = _links(p, WA, W2, bp, diffs, desc)
    _merge_lengths(p.A, p.B2, WA, kin["displacement"], diffs, p.ln, p.lbn, p.jn, p.measure, tolerance, p.L)
    _unexplained(p, overall, diffs)
    changing, quiet = _ranked(diffs, desc)
    data = _data(p, kin, link_rows, WA, rot, shift, overall, consistency, bp, changing, quiet,
                 samples=samples, seed=seed, command=command)
    data["elapsed_s"] = round(time.perf_counter() - t0, 3)
    return Comparison(data=data, A=p.A, B1=p.B1, states=kin["qk"])


def _check_arguments(samples, tolerance, joints):
    """One clear error for a bad `samples`, `tolerance` or `joints`."""
    if not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ValueError(f"samples must be a whole number ≥ 1, got {samples!r}")
    if not tolerance > 0:
        raise ValueError(f"tolerance must be > 0, got {tolerance!r}")
    if joints is not None and not (isinstance(joints, dict) and all(
            isinstance(k, str) and isinstance(v, str) for k, v in joints.items())):
        raise ValueError("joints must map names of A's joints to names of B's ({str: str})")


def _matched(a, b, joints, samples, seed, tolerance) -> _Pair:
    """Matching: B1 (B in A's joint order, zero and world), B2 (A's link frames), the samples."""
    A, B = _load(a), _load(b)
    m = mt.match(A, B, joints, seed=seed)
    B2, H = dy.common_frames(A, m.B1)
    states = reg.random_states(A, samples, seed)
    ref = dy.values(A, states)
    return _Pair(A=A, B=B, m=m, B1=m.B1, B2=B2, H=H, L=mt.size(A), order=mt.topological(A),
                 jn=A.joint_names, bn=[B.joint_names[k] for k in m.perm], ln=[l.name for l in A.links],
                 lbn=[B.links[k].name for k in m.perm], states=states, ref=ref, sc=dy.scales(ref),
                 tolerance=tolerance)


def _kinematics(p: _Pair) -> dict:
    """Kinematics: each joint's axis in the world over sampled states and on its parent link."""
    A, m, tol = p.A, p.m, p.tolerance
    qk = np.vstack([mt.zero(A), p.states[0][:KINEMATIC_STATES - 1]])
    pa, da = mt.lines(A, qk)
    pb, db = mt.lines(p.B1, qk)
    wdist = mt.line_distance(mt.anchors(A, pa, da), da, mt.anchors(p.B1, pb, db), db).max(axis=0)
    wang = mt.angle_between(da, db).max(axis=0)
    rows, displacement, first = {}, {}, None
    for i in p.order:
        lang, ldist, displacement[i] = dy.joint_line_local(A, p.B2, p.H, i)
        off = _wrap(m.offset[i], A.joints[i].type)
        kinds = _joint_kinds(p, i, lang, ldist, off)
        rows[i] = {"joint": p.jn[i], "joint_b": p.bn[i], "type": A.joints[i].type, "sign": int(m.sign[i]),
                   "offset": off, "offset_determined": bool(m.determined[i]),
                   "world_angle": float(wang[i]), "world_distance": float(wdist[i]),
                   "local_angle": lang, "local_distance": ldist, "differs": kinds}
        moved = wang[i] > tol or wdist[i] > tol * p.L or m.sign[i] < 0
        if first is None and (moved or set(kinds) - {"offset"}):
            first = {"joint": p.jn[i], "kinds": [k for k in kinds if k != "offset"] or ["placement upstream"],
                     "angle": float(wang[i]), "distance": float(wdist[i])}
    return {"qk": qk, "rows": rows, "first": first, "displacement": displacement}


def _joint_kinds(p: _Pair, i, lang, ldist, off) -> list:
    """What differs at joint i: "sign", "axis", "placement", "offset" (in that order)."""
    len_tol, ang_tol = p.tolerance * p.L, p.tolerance
    kinds = []
    if p.m.sign[i] < 0:
        kinds.append("sign")
    if lang > ang_tol:
        kinds.append("axis")
    if ldist > len_tol:
        kinds.append("placement")
    if abs(off) > (ang_tol if p.A.joints[i].type == "revolute" else len_tol):
        kinds.append("offset")
    return kinds


def _joint_differences(p: _Pair, i, row, diffs, desc):
    """Each difference of joint i alone on A, with its effect: offset, sign, axis, placement."""
    A, jn, bn, joint, kinds = p.A, p.jn, p.bn, p.A.joints[i], row["differs"]
    off, lang, ldist = row["offset"], row["local_angle"], row["local_distance"]
    parent_link = p.ln[joint.parent] if joint.parent >= 0 else "base"
    unit = "rad" if joint.type == "revolute" else "m"
    name = f"'{jn[i]}'{_also(bn[i], jn[i])}"
    if "offset" in kinds:
        shifted = dy.robot_with(A, joints={i: dataclasses.replace(
            joint, pre=joint.pre @ tf.motion(joint.type, joint.axis, off))})
        e, mx = p.measure(shifted)
        value = (f"{off:+.6g} rad ({np.degrees(off):+.4g}°)" if unit == "rad" else f"{off:+.6g} m")
        desc.append(_item("offset", "joint", jn[i], bn[i], "zero", 0.0, off, off, e, mx, False, None,
                          f"zero of joint {name}: q_B = q_A {value}"
                          + ("" if p.m.determined[i] else " (nothing beyond the joint fixes it)")))
    if "sign" in kinds:
        e, mx = p.measure(dy.robot_with(A, joints={i: dataclasses.replace(
            joint, axis=-np.asarray(joint.axis, float))}))
        diffs.append(_item("sign", "joint", jn[i], bn[i], "rotation sign", 1, -1, -2, e, mx, True, None,
                           f"joint {name}: {'rotation' if unit == 'rad' else 'motion'} reversed (its axis "
                           "points the other way: q_B = −q_A)"))
    if "axis" in kinds or "placement" in kinds:
        e, mx = p.measure(dy.robot_with(A, joints={i: dy.joint_on(A, p.B2, i)}))
        changes = mx > p.tolerance
        if "axis" in kinds:
            diffs.append(_item("axis", "joint", jn[i], bn[i], "axis direction", 0.0, lang, lang, e, mx, changes,
                               None, f"joint {name}: axis direction differs by {np.degrees(lang):.4g}° "
                               f"(relative to '{parent_link}')"))
        if "placement" in kinds:
            diffs.append(_item("placement", "joint", jn[i], bn[i], "axis placement", 0.0, ldist, ldist, e, mx,
                               changes, None, f"joint {name}: axis placed {_fmt_len(ldist)} away on "
                               f"'{parent_link}' (a link length or offset)"))


def _gravity_and_base(p: _Pair, diffs, desc):
    """Gravity (a difference with its effect) and the base alignment (a description): (turn, shift)."""
    A, tol = p.A, p.tolerance
    gA, gB = np.asarray(A.g, float), np.asarray(p.B1.g, float)
    gscale = max(np.linalg.norm(gA), np.linalg.norm(gB), 1e-300)
    if np.linalg.norm(gA - gB) > tol * gscale:
        e, mx = p.measure(dy.robot_with(A, g=gB))
        diffs.append(_item("gravity", "robot", "gravity", "gravity", "g", _vec(gA), _vec(gB),
                           float(np.linalg.norm(gA - gB)), e, mx, mx > tol, None,
                           f"gravity in the aligned base: {_vec(np.round(gA, 6))} vs {_vec(np.round(gB, 6))} m/s²"))
    Ra = p.m.align[:3, :3]
    rot = float(np.arctan2(np.linalg.norm([Ra[2, 1] - Ra[1, 2], Ra[0, 2] - Ra[2, 0], Ra[1, 0] - Ra[0, 1]]) / 2,
                           (np.trace(Ra) - 1) / 2))
    shift = float(np.linalg.norm(p.m.align[:3, 3]))
    if rot > tol or shift > tol * p.L:
        desc.append(_item("base", "robot", "base", "base", "placement of the base", 0.0, rot, rot,
                          {k: 0.0 for k in dy.QUANTITIES}, 0.0, False, None,
                          f"the bases differ by a turn of {np.degrees(rot):.4g}° and a shift of "
                          f"{_fmt_len(shift)} (aligned before comparing)"))
    return rot, shift


def _links(p: _Pair, WA, W2, bp, diffs, desc) -> list:
    """Link inertias: each link's mass, centre of mass and inertia in A and B2; each difference alone
    on A with its effect and regressor visibility; swapped masses merged. Returns the table's rows."""
    A, tol = p.A, p.tolerance
    mscale = max(max(l.mass for l in A.links), 1e-300)
    iscale = max(max(float(np.abs(l.inertia).max()) for l in A.links), mscale * p.L * p.L * 1e-6, 1e-300)
    piA = reg.parameters(A)
    link_rows, mass_items = [], {}
    for i in p.order:
        row, groups = _link_row(p, i, WA, W2, mscale, iscale)
        link_rows.append(row)
        for what, link, va, vb, delta, text in groups:
            hyb = dy.robot_with(A, links={i: link})
            e, mx = p.measure(hyb)
            visible = bp.visible(reg.parameters(hyb) - piA)
            quiet = (" — cannot change τ" if not visible else
                     f" — changes τ by {mx:.1g} of its size, below the tolerance")
            item = _item(what, "link", p.ln[i], p.lbn[i], what, va, vb, delta, e, mx, mx > tol, visible,
                         text if mx > tol else text + quiet)
            (diffs if mx > tol else desc).append(item)
            if what == "mass":
                mass_items[i] = item
    _merge_swaps(A, p.B2, mass_items, diffs, p.ln, p.lbn, p.measure, tol, mscale)
    return link_rows


def _link_row(p: _Pair, i, WA, W2, mscale, iscale):
    """Link i's row of the table, and its differences: (what, A's link with B's value, a, b, delta, text)."""
    la, lb, name = p.A.links[i], p.B2.links[i], f"'{p.ln[i]}'{_also(p.lbn[i], p.ln[i])}"
    ma, ca, Ia = dy.world_inertia(p.A, i, WA[i])
    mb, cb, Ib = dy.world_inertia(p.B2, i, W2[i])
    # the differences in the link's own frame (the same convention in A and B2): a body that
    # an upstream placement moved is not a difference of that body
    R = WA[i][:3, :3]
    dm = float(lb.mass - la.mass)
    dc = float(np.linalg.norm(lb.com - la.com))
    dI = float(np.abs(R @ (lb.inertia - la.inertia) @ R.T).max())
    row = {"link": p.ln[i], "link_b": p.lbn[i], "mass": [ma, mb], "com": [_vec(ca), _vec(cb)],
           "inertia": [Ia.tolist(), Ib.tolist()], "d_mass": dm, "d_com": dc, "d_inertia": dI}
    groups = []
    if abs(dm) > p.tolerance * mscale:
        groups.append(("mass", dataclasses.replace(la, mass=lb.mass), ma, mb, dm,
                       f"link {name}: mass {ma:.6g} vs {mb:.6g} kg"))
    if dc > p.tolerance * p.L:
        groups.append(("com", dataclasses.replace(la, com=lb.com.copy()), _vec(ca), _vec(cb), dc,
                       f"link {name}: centre of mass moved by {_fmt_len(dc)} on the link "
                       f"(world at zero: {_vec(np.round(ca, 5))} vs {_vec(np.round(cb, 5))} m)"))
    if dI > p.tolerance * iscale:
        groups.append(("inertia", dataclasses.replace(la, inertia=lb.inertia.copy()), Ia.tolist(),
                       Ib.tolist(), dI, f"link {name}: inertia about the centre of mass differs "
                       f"by up to {dI:.3g} kg·m² (largest entry, world axes)"))
    return row, groups


def _unexplained(p: _Pair, overall, diffs):
    """τ differs but no single difference changes it: one difference saying so."""
    if max(overall.values()) > p.tolerance and not any(d["changes_tau"] for d in diffs):
        diffs.append(_item("unexplained", "robot", p.A.name, p.B.name, "τ", 0.0, 0.0, 0.0, overall,
                           max(overall.values()), True, None,
                           "τ differs but no single difference explains it (see the tables)"))


def _ranked(diffs, desc):
    """Ranking: those that change τ, largest first, then the rest (zero offsets first); ranks set."""
    changing = sorted([d for d in diffs if d["changes_tau"]], key=lambda d: -d["effect_max"])
    quiet = sorted([d for d in diffs if not d["changes_tau"]] + desc,
                   key=lambda d: (d["kind"] != "offset", -d["effect_max"]))
    for r, d in enumerate(changing + quiet, 1):
        d["rank"] = r
    return changing, quiet


def _data(p: _Pair, kin, link_rows, WA, rot, shift, overall, consistency, bp, changing, quiet, *,
          samples, seed, command) -> dict:
    """compare.json's content (without the elapsed time)."""
    A, B, m, order, jn, n = p.A, p.B, p.m, p.order, p.jn, p.A.dof
    W1 = p.B1.forward_kinematics(mt.zero(p.B1))
    frames_differ = sum(1 for i in range(n) if not np.allclose(
        tf.inv(WA[i]) @ W1[i], np.eye(4), atol=p.tolerance * p.L))
    return {
        "a": _robot_info(A), "b": _robot_info(B),
        "dof": n, "samples": samples, "seed": seed, "tolerance": p.tolerance,
        "verdict": _verdict(changing, quiet, A, B),
        "match": {"how": "by order along the chains" if m.how == "order" else "by the names given",
                  "pairs": [[jn[i], p.bn[i]] for i in order],
                  "sign": [int(m.sign[i]) for i in order],
                  "offset": [_wrap(m.offset[i], A.joints[i].type) for i in order],
                  "alignment": {"matrix": m.align.tolist(), "rotation_rad": rot, "translation_m": shift},
                  "link_frames_differ": frames_differ, "notes": list(m.notes)},
        "kinematics": {"states": len(kin["qk"]), "length_scale_m": p.L, "first_difference": kin["first"],
                       "joints": [kin["rows"][i] for i in order]},
        "links": link_rows,
        "dynamics": {"overall": overall, "scales": p.sc, "base_parameters": bp.rank,
                     "parameters": N_PARAMS * n, "common_frames_check": max(consistency.values())},
        "differences": changing + quiet,
        "command": command,
    }


def _also(b, a):
    return f" (B: '{b}')" if b != a else ""


def _item(kind, where, name, name_b, parameter, a, b, delta, effect, emax, changes_tau, visible, text):
    return {"rank": 0, "kind": kind, "where": where, "name": name, "name_b": name_b, "parameter": parameter,
            "a": a, "b": b, "delta": delta, "effect": {k: float(v) for k, v in effect.items()},
            "effect_max": float(emax), "changes_tau": bool(changes_tau), "regressor_visible": visible,
            "text": text}


def _merge_swaps(A, B2, mass_items, diffs, ln, lbn, measure, tolerance, mscale):
    """Two links whose masses are each other's: one difference, "masses swapped"."""
    idx = list(mass_items)
    for x, i in enumerate(idx):
        for j in idx[x + 1:]:
            if i not in mass_items or j not in mass_items:
                continue
            mi, mj = A.links[i].mass, A.links[j].mass
            if (abs(B2.links[i].mass - mj) <= tolerance * mscale and abs(B2.links[j].mass - mi) <= tolerance * mscale):
                hyb = dy.robot_with(A, links={i: dataclasses.replace(A.links[i], mass=B2.links[i].mass),
                                              j: dataclasses.replace(A.links[j], mass=B2.links[j].mass)})
                e, mx = measure(hyb)
                for k in (i, j):
                    item = mass_items.pop(k)
                    if item in diffs:
                        diffs.remove(item)
                diffs.append(_item("mass swap", "link", f"{ln[i]}, {ln[j]}", f"{lbn[i]}, {lbn[j]}", "mass",
                                   [mi, mj], [mj, mi], abs(mi - mj), e, mx, mx > tolerance, True,
                                   f"links '{ln[i]}' and '{ln[j]}': masses swapped ({mi:.6g} and {mj:.6g} kg)"))


def _merge_lengths(A, B2, WA, displacement, diffs, ln, lbn, jn, measure, tolerance, L):
    """A DH length or offset moves the link's frame, and with it the next axis AND the link's
    centre of mass: when both moved by the same vector, one difference, "link length"."""
    for c, joint in enumerate(A.joints):
        p = joint.parent
        if p < 0:
            continue
        place = next((d for d in diffs if d["kind"] == "placement" and d["name"] == jn[c]), None)
        com = next((d for d in diffs if d["kind"] == "com" and d["name"] == ln[p]), None)
        if place is None or com is None:
            continue
        dcom = WA[p][:3, :3] @ (B2.links[p].com - A.links[p].com)
        if np.linalg.norm(dcom - displacement[c]) > 1e-6 * np.linalg.norm(displacement[c]) + tolerance * L:
            continue
        hyb = dy.robot_with(A, joints={c: dy.joint_on(A, B2, c)},
                            links={p: dataclasses.replace(A.links[p], com=B2.links[p].com.copy())})
        e, mx = measure(hyb)
        diffs.remove(place)
        diffs.remove(com)
        dist = float(np.linalg.norm(displacement[c]))
        diffs.append(_item("link length", "link", ln[p], lbn[p], "length", 0.0, dist, dist, e, mx,
                           mx > tolerance, None,
                           f"link '{ln[p]}'{_also(lbn[p], ln[p])}: length or offset changed by {_fmt_len(dist)} "
                           f"(the axis of '{jn[c]}' and the centre of mass of '{ln[p]}' moved together)"))


def _robot_info(r: Robot) -> dict:
    return {"name": r.name, "kind": r.kind, "file": str(r.source), "joints": r.joint_names}


def _verdict(changing, quiet, A, B) -> dict:
    if changing:
        top = changing[:VERDICT_ITEMS]
        more = f"; and {len(changing) - len(top)} more" if len(changing) > len(top) else ""
        text = (f"{A.name} and {B.name} differ in their dynamics. Largest first: "
                + "; ".join(f"({d['rank']}) {d['text']} [τ changes by {d['effect']['tau']:.2g} of its size]"
                            for d in top) + more + ".")
        return {"status": DIFFERENT, "text": text, "names": [d["text"] for d in top]}
    if quiet:
        text = (f"{A.name} and {B.name} have the same dynamics (τ agrees at every state once the joints "
                "are matched); the descriptions differ in: " + "; ".join(d["text"] for d in quiet) + ".")
        return {"status": SAME_DYNAMICS, "text": text, "names": [d["text"] for d in quiet]}
    return {"status": SAME_ROBOT, "text": f"{A.name} and {B.name} describe the same robot: the same axes, "
                                          "zeros and inertial parameters.", "names": []}
