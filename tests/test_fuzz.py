"""Fuzzing the loaders and the command line with hostile robot files (hypothesis).

Every bundled robot file (robots/*.yaml) and a few example-robot-data URDFs are mutated: wrong
types, missing, renamed and duplicated keys, huge, tiny and non-finite numbers, integers of
hundreds or thousands of digits, deep nesting, alias bombs and recursive aliases, long strings,
repeated and deleted XML elements and attributes, DTDs with entities, cycles of joints. Each
mutated file is loaded in a child process under a memory limit (RLIMIT_AS) and a time limit per
file; it must load (and then give finite M, C, G at a state), or fail with a one-line, bounded
`RobotFileError`. Nothing else counts: a traceback, a hang, a memory error or a message of many
lines fails the test. The command line (`lagdyn show FILE`, `lagdyn report FILE --samples 3`)
must exit 0, 1 or 2 with no traceback.

The files are checked in batches, many per child process (one interpreter start per batch).
Sizes follow the hypothesis profile (tests/conftest.py): `ci` by default, `thorough` with
LAGDYN_HYPOTHESIS=thorough. The outcomes by class are printed at the end of the session and
written to fuzz_outcomes.json in pytest's base temporary folder.
"""
from __future__ import annotations

import copy
import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings, strategies as st

from lagdyn.catalog import standard_arms

THOROUGH = os.environ.get("LAGDYN_HYPOTHESIS", "ci") == "thorough"
BATCHES = 60 if THOROUGH else 4            # hypothesis examples per test; each is one child
BATCH = 80 if THOROUGH else 50             # mutated files per child
CLI_BATCHES = 12 if THOROUGH else 2
CLI_BATCH = 12 if THOROUGH else 6
FILE_SECONDS = 60                          # per file in the child (a 10 000-joint file loads in ~3 s;
                                           # the margin is for a CI machine shared by other jobs)
CLI_SECONDS = 180                          # per command (`lagdyn report` starts four engines)
CHILD_MEMORY = 3 * 2 ** 30                 # RLIMIT_AS of a loading child, bytes
CLI_MEMORY = 6 * 2 ** 30                   # the CLI child imports the engines too
MAX_MESSAGE = 400                          # characters of a refusal, beyond the file's path
ROOT = Path(__file__).resolve().parent.parent
YAML_FILES = sorted((ROOT / "robots").glob("*.yaml"))
URDF_NAMES = ("double_pendulum", "ur5", "panda", "baxter")
OK = ("loaded", "refused")
CLASSES = ("loaded", "refused (RobotFileError)", "traceback", "hang")   # always in the summary

# -- the child: loads files (or runs the CLI on them) and reports one outcome per file as JSON ----

CHILD = r'''
import contextlib, io, json, resource, signal, sys, time, traceback
limit, seconds, mode = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

class Hang(BaseException):
    pass

def alarm(*_):
    raise Hang()

signal.signal(signal.SIGALRM, alarm)
import numpy as np
import lagdyn
from lagdyn.errors import RobotFileError
if mode == "cli":
    from lagdyn.cli import COMMANDS, run
    from reference.cli import ENGINE_COMMANDS
    COMMANDS = {**COMMANDS, **ENGINE_COMMANDS}

def load(path):
    try:
        robot = lagdyn.load(path)
    except RobotFileError as e:
        text = str(e)
        one = "\n" not in text and text.startswith(path)
        return {"outcome": "refused" if one else "bad message", "message": text[:2000],
                "length": len(text) - len(path)}
    except (ValueError, TypeError) as e:    # a refusal that is not a RobotFileError
        return {"outcome": "traceback", "message": traceback.format_exc()[-3000:]}
    if robot.dof <= 64:                    # a robot that loads has finite dynamics
        q = robot.sample(1, 0)[0]
        qd = np.ones(robot.dof)
        values = [robot.mass_matrix(q), robot.coriolis(q, qd), robot.gravity(q)]
        if not all(np.all(np.isfinite(v)) for v in values):
            return {"outcome": "non-finite M, C or G", "message": f"{robot.dof} joints"}
    return {"outcome": "loaded", "message": f"{robot.dof} joints"}

def cli(argv):
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                code = run(COMMANDS, argv)
            except SystemExit as e:
                code = e.code
    except Hang:
        raise
    except BaseException:
        return {"outcome": "traceback", "message": traceback.format_exc()[-3000:]}
    text = err.getvalue()
    if "Traceback" in text or code not in (0, 1, 2):
        return {"outcome": "traceback", "message": f"exit {code}: {text[-3000:]}"}
    return {"outcome": "loaded" if code in (0, 1) else "refused", "message": f"exit {code}"}

out = []
for item in json.loads(sys.stdin.read()):
    signal.alarm(seconds)
    start = time.perf_counter()
    try:
        out.append(cli(item) if mode == "cli" else load(item))
        out[-1]["seconds"] = time.perf_counter() - start
    except Hang:
        out.append({"outcome": "hang", "message": f"more than {seconds} s"})
    except MemoryError:
        out.append({"outcome": "memory", "message": "MemoryError"})
    except BaseException:
        out.append({"outcome": "traceback", "message": traceback.format_exc()[-3000:]})
    finally:
        signal.alarm(0)
print(json.dumps(out))
'''

OUTCOMES: Counter = Counter()


@pytest.fixture(scope="session", autouse=True)
def outcome_summary(request, tmp_path_factory):
    """Print and write the outcome counts by class once the session ends."""
    yield
    if not OUTCOMES:
        return
    profile = "thorough" if THOROUGH else "ci"
    counts = {k: OUTCOMES.get(k, 0) for k in CLASSES} | dict(sorted(OUTCOMES.items()))
    path = tmp_path_factory.getbasetemp() / "fuzz_outcomes.json"
    path.write_text(json.dumps({"profile": profile, "counts": counts}, indent=1), encoding="utf-8")
    line = (f"fuzz ({profile}): {sum(OUTCOMES.values())} cases: "
            + ", ".join(f"{k} {v}" for k, v in counts.items()) + f" (written to {path})")
    reporter = request.config.pluginmanager.get_plugin("terminalreporter")
    capture = request.config.pluginmanager.get_plugin("capturemanager")
    if capture is not None:
        with capture.global_and_fixture_disabled():
            (reporter.write_line if reporter is not None else print)("\n" + line)
    else:
        print(line)


def run_child(items, mode, memory, timeout, seconds=None):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    try:
        seconds = seconds or (CLI_SECONDS if mode == "cli" else FILE_SECONDS)
        r = subprocess.run([sys.executable, "-c", CHILD, str(memory), str(seconds), mode],
                           input=json.dumps(items), capture_output=True, text=True,
                           timeout=timeout, env=env, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return [{"outcome": "hang", "message": "the child process timed out"}] * len(items)
    if r.returncode != 0:
        return [{"outcome": "traceback", "message": f"child exit {r.returncode}: "
                 + r.stderr[-3000:]}] * len(items)
    return json.loads(r.stdout.strip().splitlines()[-1])


def check(files, results, labels):
    for path, res, label in zip(files, results, labels):
        OUTCOMES[res["outcome"] if res["outcome"] != "refused" else "refused (RobotFileError)"] += 1
        context = f"{label}: {path}: {res['message'][:3000]}"
        assert res["outcome"] in OK, context
        if res["outcome"] == "refused" and "length" in res:
            assert res["length"] <= MAX_MESSAGE, context


# -- hostile values ----------------------------------------------------------------------------

# text that yaml.dump cannot produce, spliced in where these markers land
SPLICES = {
    "@@DEEP40@@": "[" * 40 + "]" * 40,
    "@@DEEP5000@@": "[" * 5000 + "]" * 5000,
    "@@MAP3000@@": "{a: " * 3000 + "1" + "}" * 3000,
    "@@BOMB@@": "[" + ", ".join(
        f"&b{i} [" + ", ".join([f"*b{i - 1}" if i else "lol"] * 10) + "]" for i in range(9)) + "]",
    "@@SMALLBOMB@@": "[" + ", ".join(
        f"&s{i} [" + ", ".join([f"*s{i - 1}" if i else "1"] * 4) + "]" for i in range(5)) + "]",
    "@@RECURSIVE@@": "&r [*r]",
    "@@RECMAP@@": "&m {a: *m}",
    "@@INT400@@": "9" * 400,
    "@@INT5000@@": "9" * 5000,
    "@@HEX5000@@": "0x" + "f" * 5000,
    "@@NEGINT40@@": "-" + "1" * 40,
    "@@BIGFLOAT@@": "1" * 400 + ".5",
    "@@PYTAG@@": "!!python/object/apply:os.system ['true']",
    "@@SET@@": "!!set {a, b}",
    "@@BINARY@@": "!!binary aGVsbG8=",
    "@@TIMESTAMP@@": "2001-12-14t21:59:43.10-05:00",
    "@@SEXAGESIMAL@@": "190:20:30",
    "@@ALIASUSE@@": "*undefined",
}
NUMBERS = st.one_of(
    st.sampled_from([0, -0.0, 1, -1, 1e-320, 5e-324, 1e12, 1.0001e12, -1e12, 1e13, 1e200, -1e200,
                     1e308, -1e308, 1.7976931348623157e308, float("inf"), float("-inf"),
                     float("nan"), 2 ** 63, -2 ** 63, 10 ** 29, 10 ** 31]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-10 ** 40, 10 ** 40),
)
EXPRESSIONS = st.sampled_from([
    "", " ", "nan", "inf", "-inf", "1e999", "1e308*10", "10**400", "10**10**10", "2**2**2**2**2",
    "1+2j", "2j", "True", "None", "[1]", "(1, 2)", "L1/0", "sqrt(-1)", "(-8)**(1/3)", "1e-320/1e10",
    "__import__('os').system('true')", "().__class__", "lambda: 1", "x" * 600, "1+" * 240 + "1",
    "(" * 300 + "1" + ")" * 300, "-" * 499 + "1", "sin", "sqrt(1, 2)", "pi.real", "m1", "g", "deg",
    "1_000", "0x10", "1e12", "1e13", "-1e300", "9" * 400, "abs(-1e308)*10", "degrees(1e308)",
    "radians(1e308)", "tan(pi/2)", "cos(1e308)", "1/3", "-0.0", "\x00", "\u202e1", "１"])
STRINGS = st.one_of(st.text(max_size=30), st.sampled_from(["x" * 100_000, "\n" * 50, "deg", "rad",
                                                           "dh", "mdh", "prismatic", "revolute"]))
HOSTILE = st.one_of(
    NUMBERS, EXPRESSIONS, STRINGS, st.sampled_from(sorted(SPLICES)),
    st.sampled_from([None, True, False, [], {}, [1, 2], [[1, 2], [3]], {"a": 1}, ["x"] * 3,
                     [0.0] * 3, [[0.0] * 3] * 3, [[0.0] * 4] * 4, [1e308] * 3, [[1e308] * 3] * 3]),
    st.lists(NUMBERS, max_size=5),
    st.dictionaries(st.sampled_from(["ixx", "iyy", "izz", "ixy", "mass", "xyz", "rpy", "zzz"]),
                    NUMBERS, max_size=4),
)


# -- YAML mutations ---------------------------------------------------------------------------

def paths(tree, limit=5000):
    """Places in a parsed YAML document (tuples of keys and indices), at most `limit` of them,
    breadth first (a document grown by shared rows has more places than can be listed)."""
    out, queue = [], [((), tree)]
    while queue and len(out) < limit:
        prefix, node = queue.pop(0)
        out.append(prefix)
        items = node.items() if isinstance(node, dict) else enumerate(node) \
            if isinstance(node, list) else ()
        queue.extend((prefix + (k,), v) for k, v in items)
        del queue[limit:]
    return out


def at(tree, path):
    for k in path:
        tree = tree[k]
    return tree


def mutate_yaml(data, draw) -> str:
    """A bundled robot file's content with one to three mutations, as YAML text."""
    doc = copy.deepcopy(data)
    duplicate = False
    for _ in range(draw(st.integers(1, 3))):
        places = [p for p in paths(doc) if p]
        if not places:
            break
        place = draw(st.sampled_from(places))
        parent, key = at(doc, place[:-1]), place[-1]
        op = draw(st.sampled_from(["replace", "replace", "replace", "delete", "rename", "wrap",
                                   "duplicate", "share", "grow"]))
        if op == "replace":
            parent[key] = draw(HOSTILE)
        elif op == "delete":
            del parent[key]
        elif op == "rename" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["Name", "mass ", "joint", "lim", "alpha2", "<<"]))] = \
                parent.pop(key)
        elif op == "wrap":
            parent[key] = [parent[key]] if draw(st.booleans()) else {"value": parent[key]}
        elif op == "duplicate":
            duplicate = True
        elif op == "share" and isinstance(parent, list):       # the same row twice (an alias)
            parent.append(parent[key])
        elif op == "grow" and isinstance(parent, list) and len(places) < 5000:
            parent.extend([copy.deepcopy(parent[key])] * draw(st.sampled_from([10, 1000])))
    text = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True, width=1 << 30)
    for marker, splice in SPLICES.items():
        text = text.replace(f"'{marker}'", splice).replace(marker, splice)
    if duplicate:                                      # a key given twice in one mapping
        lines = text.splitlines()
        keyed = [i for i, line in enumerate(lines) if re.match(r"^\s*(- )?[\w<]+:", line)]
        if keyed:
            i = draw(st.sampled_from(keyed))
            line = lines[i].replace("- ", "  ", 1) if lines[i].lstrip().startswith("- ") else lines[i]
            lines.insert(i + 1, line)
        text = "\n".join(lines) + "\n"
    return text


# BATCHES examples of BATCH files each (a child process per example, not per file)
BATCH_SETTINGS = settings(max_examples=BATCHES, deadline=None, derandomize=not THOROUGH,
                          suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                 HealthCheck.too_slow, HealthCheck.data_too_large])


def load_mutated_batch(data, sources, mutate, folder, suffix):
    """BATCH files, each a mutation of one of `sources` (name -> parsed source), loaded in one
    limited child: each loads or is refused in one line."""
    files, labels = [], []
    for k in range(BATCH):
        name = data.draw(st.sampled_from(sorted(sources)))
        path = folder / f"{k}_{name}{suffix}"
        path.write_text(mutate(sources[name], data.draw), encoding="utf-8")
        files.append(str(path))
        labels.append(f"mutated {name}{suffix}")
    check(files, run_child(files, "load", CHILD_MEMORY, 120 + FILE_SECONDS * BATCH // 4), labels)


@pytest.fixture(scope="module")
def yaml_sources():
    return {p.name: yaml.safe_load(p.read_text(encoding="utf-8")) for p in YAML_FILES}


@BATCH_SETTINGS
@given(data=st.data())
def test_mutated_robot_files_load_or_are_refused_in_one_line(data, yaml_sources, tmp_path_factory):
    load_mutated_batch(data, yaml_sources, mutate_yaml, tmp_path_factory.mktemp("yaml"), "")


# -- URDF mutations ---------------------------------------------------------------------------

ATTRIBUTE_VALUES = st.one_of(
    st.sampled_from(["", " ", "nan", "inf", "-inf", "NaN", "infinity", "1e308", "-1e308", "1e200",
                     "1e13", "1e-320", "1_0", "0x10", "true", "false", "none", "1 2", "1 2 3 4",
                     "0 0 0", "1e308 1e308 1e308", "-1e308 0 0", "1,2,3", "abc", "x" * 100_000,
                     "9" * 400, "9" * 5000, "-0", "+1", ".5", "5.", "1e", "e5", "\u0661",
                     "fixed", "floating", "planar", "continuous", "prismatic", "revolute"]),
    NUMBERS.map(lambda x: repr(x) if isinstance(x, float) else str(x)),
    st.text(max_size=20),
)
ENTITY_BOMB = ('<!DOCTYPE robot [<!ENTITY l0 "lol">' + "".join(
    f'<!ENTITY l{i + 1} "{("&l%d;" % i) * 10}">' for i in range(9)) + "]>\n")
XXE = '<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'


def mutate_urdf(text: str, draw) -> str:
    root = ET.fromstring(text)
    prefix, inside = "", ""
    for _ in range(draw(st.integers(1, 3))):
        elements = list(root.iter())
        el = draw(st.sampled_from(elements))
        parents = {c: p for p in elements for c in p}
        op = draw(st.sampled_from(["attribute", "attribute", "attribute", "delete attribute",
                                   "duplicate", "duplicate", "delete", "cycle", "reparent",
                                   "entities", "deep", "many"]))
        if op == "attribute" and el.attrib:
            el.set(draw(st.sampled_from(sorted(el.attrib))), draw(ATTRIBUTE_VALUES))
        elif op == "attribute":
            el.set(draw(st.sampled_from(["name", "type", "xyz", "value", "link"])),
                   draw(ATTRIBUTE_VALUES))
        elif op == "delete attribute" and el.attrib:
            del el.attrib[draw(st.sampled_from(sorted(el.attrib)))]
        elif op == "duplicate" and el in parents:
            parent = parents[el]
            parent.insert(list(parent).index(el) + 1, copy.deepcopy(el))
        elif op == "delete" and el in parents:
            parents[el].remove(el)
        elif op == "cycle":                  # a joint from a link back to an ancestor
            links = [l.get("name") for l in root.findall("link") if l.get("name") is not None]
            if len(links) >= 2:
                a, b = draw(st.sampled_from(links)), draw(st.sampled_from(links))
                j = ET.SubElement(root, "joint", name=f"cycle_{a}_{b}", type="revolute")
                ET.SubElement(j, "parent", link=a)
                ET.SubElement(j, "child", link=b)
        elif op == "reparent":
            joints = root.findall("joint")
            if joints:
                j = draw(st.sampled_from(joints))
                p, c = j.find("parent"), j.find("child")
                if p is not None and c is not None:
                    p.attrib, c.attrib = c.attrib, p.attrib
        elif op == "entities":
            prefix = draw(st.sampled_from([ENTITY_BOMB, XXE]))
            root.set("name", "&l9;" if prefix == ENTITY_BOMB else "&x;")
        elif op == "deep":
            depth = draw(st.sampled_from([50, 5000, 100_000]))
            inside = "<x>" * depth + "</x>" * depth
        elif op == "many":                   # hundreds of copies of one element
            if el in parents and len(elements) < 5000:
                parent = parents[el]
                for _ in range(draw(st.sampled_from([100, 2000]))):
                    parent.append(copy.deepcopy(el))
    body = ET.tostring(root, encoding="unicode")
    body = body.replace("&amp;l9;", "&l9;").replace("&amp;x;", "&x;")
    if inside:
        body = body.replace("</robot>", inside + "</robot>", 1)
    return '<?xml version="1.0"?>\n' + prefix + body


@pytest.fixture(scope="module")
def urdf_sources():
    arms = standard_arms()
    return {name: arms[name].read_text(encoding="utf-8") for name in URDF_NAMES
            if arms[name].exists()}


@BATCH_SETTINGS
@given(data=st.data())
def test_mutated_urdfs_load_or_are_refused_in_one_line(data, urdf_sources, tmp_path_factory):
    load_mutated_batch(data, urdf_sources, mutate_urdf, tmp_path_factory.mktemp("urdf"), ".urdf")


# -- the command line on mutated files ----------------------------------------------------------

@settings(max_examples=CLI_BATCHES, deadline=None, derandomize=not THOROUGH,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(data=st.data())
def test_cli_on_mutated_files_exits_0_1_or_2_without_a_traceback(data, yaml_sources, urdf_sources,
                                                                tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    argvs, labels = [], []
    for k in range(CLI_BATCH):
        if data.draw(st.booleans()):
            name = data.draw(st.sampled_from(sorted(yaml_sources)))
            path = folder / f"{k}_{name}"
            path.write_text(mutate_yaml(yaml_sources[name], data.draw), encoding="utf-8")
        else:
            name = data.draw(st.sampled_from(sorted(urdf_sources)))
            path = folder / f"{k}_{name}.urdf"
            path.write_text(mutate_urdf(urdf_sources[name], data.draw), encoding="utf-8")
        if k % 3 == 2:
            argv = ["report", str(path), "--samples", "3", "--out", str(folder / f"report{k}")]
        else:
            argv = ["show", str(path), "--seed", str(data.draw(st.integers(0, 2 ** 32)))]
        argvs.append(argv)
        labels.append(" ".join(["lagdyn"] + argv[:1]) + f" (mutated {name})")
    check(argvs, run_child(argvs, "cli", CLI_MEMORY, 120 + CLI_SECONDS * CLI_BATCH), labels)


# -- the named cases of issue 13, each once, through the real command line ----------------------

def _chain_urdf(n: int) -> str:
    link = ('<link name="l{i}"><inertial><origin xyz="0.05 0 0"/><mass value="0.1"/>'
            '<inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>')
    joint = ('<joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/>'
             '<origin xyz="0.1 0 0"/><axis xyz="0 0 1"/></joint>')
    parts = ['<link name="l0"/>'] + [link.format(i=i) + joint.format(i=i, p=i - 1)
                                     for i in range(1, n + 1)]
    return '<?xml version="1.0"?>\n<robot name="chain">' + "".join(parts) + "</robot>\n"


def _chain_yaml(n: int) -> str:
    row = ("  - {{name: j{i}, type: revolute, a: 0.1, alpha: 0.3, link: {{mass: 0.1, "
           "com: [0.05, 0, 0], inertia: {{ixx: 1e-4, iyy: 1e-4, izz: 1e-4}}}}}}")
    return "name: chain\njoints:\n" + "\n".join(row.format(i=i) for i in range(n)) + "\n"


PENDULUM = (ROOT / "robots" / "pendulum.yaml").read_text(encoding="utf-8")
NAMED = {
    "int400.yaml": PENDULUM.replace("M: 1.2", "M: " + "9" * 400),
    "int5000.yaml": PENDULUM.replace("M: 1.2", "M: " + "9" * 5000),
    "deep.yaml": PENDULUM + "notes: " + SPLICES["@@DEEP5000@@"] + "\n",
    "bomb.yaml": PENDULUM.replace("name: pendulum", "name: " + SPLICES["@@BOMB@@"]),
    "bomb_in_mass.yaml": PENDULUM.replace("mass: M", "mass: " + SPLICES["@@BOMB@@"]),
    "mass1e200.yaml": PENDULUM.replace("mass: M", "mass: 1.0e+200"),
    "mass1e308.yaml": PENDULUM.replace("mass: M", "mass: 1.0e+308"),
    "length1e308.yaml": PENDULUM.replace("com: [L, 0, 0]", "com: [1.0e+308, 0, 0]"),
    "gravity1e308.yaml": PENDULUM.replace("[0, -9.81, 0]", "[0, -1.0e+308, 0]"),
    "prismatic1e308.yaml": PENDULUM.replace("type: revolute", "type: prismatic\n    limits: "
                                            "[-1.0e+308, 1.0e+308]"),
    "chain1500.urdf": _chain_urdf(1500),
    "mass1e308.urdf": _chain_urdf(2).replace('mass value="0.1"', 'mass value="1e308"'),
    "laughs.urdf": _chain_urdf(2).replace('<?xml version="1.0"?>\n', '<?xml version="1.0"?>\n'
                                          + ENTITY_BOMB).replace('name="chain"', 'name="&l9;"'),
}


def test_issue_cases_exit_2_in_one_line_and_the_long_chain_loads(tmp_path):
    """The cases issue 13 names, through `lagdyn show` in one child process."""
    argvs, expect = [], []
    for name, text in sorted(NAMED.items()):
        (tmp_path / name).write_text(text, encoding="utf-8")
        argvs.append(["show", str(tmp_path / name)])
        expect.append("exit 0" if name == "chain1500.urdf" else "exit 2")
    results = run_child(argvs, "cli", CLI_MEMORY, 120 + CLI_SECONDS * len(argvs))
    check(argvs, results, sorted(NAMED))
    assert [r["message"] for r in results] == expect, results


@pytest.mark.parametrize("name", ["int5000.yaml", "laughs.urdf"])
def test_issue_cases_through_the_real_command_line(name, tmp_path):
    path = tmp_path / name
    path.write_text(NAMED[name], encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])}
    r = subprocess.run([sys.executable, "-m", "lagdyn", "show", str(path)], capture_output=True,
                       text=True, timeout=120, env=env, cwd=tmp_path)
    assert "Traceback" not in r.stderr, r.stderr[-2000:]
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr[-2000:]
    assert len(r.stderr) < 600 and str(path) in r.stderr


def test_ten_thousand_joints_load_within_seconds(tmp_path):
    """A 10 000-joint chain, as URDF and as a robot file, loads in a child process within the
    per-file time limit (FILE_SECONDS; it takes about 2–3 s)."""
    files = []
    for name, text in (("chain.urdf", _chain_urdf(10_000)), ("chain.yaml", _chain_yaml(10_000))):
        (tmp_path / name).write_text(text, encoding="utf-8")
        files.append(str(tmp_path / name))
    results = run_child(files, "load", CHILD_MEMORY, 300)
    assert [r["outcome"] for r in results] == ["loaded", "loaded"], results
    assert [r["message"].split(" joints")[0] for r in results] == ["10000", "10000"], results
    print("10 000 joints: " + ", ".join(f"{Path(f).name} {r['seconds']:.1f} s"
                                       for f, r in zip(files, results)))
