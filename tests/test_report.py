"""`lagdyn report`: the files it writes, what report.json holds (against its JSON Schema and
against live Pinocchio, MuJoCo and the course's closed form), how it fails, and its exit codes."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from rich.cells import cell_len

import lagdyn
import reference
from reference.engines import engines_for
from lagdyn.cli import COMMANDS, run as cli_run
from lagdyn.export import MJCF_MIN_INERTIA
from reference.cli import ENGINE_COMMANDS
from reference.report import render, schema, validate, write, write_folder
from reference.report import plots as plots_module
from reference.report import render_html as render_html_module
from reference.report.run import build
from strategies import examples

FILES = ("report.md", "report.html", "report.json")
BAD_INERTIA = """<robot name="bad_inertia">
  <link name="base"/>
  <link name="l1">
    <inertial><origin xyz="0 0 0.2"/><mass value="1.0"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="l2">
    <inertial><origin xyz="0.15 0 0"/><mass value="0.5"/>
      <inertia ixx="0.002" iyy="0.003" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
</robot>
"""
# l1's principal moments 0.01 + 0.01 < 0.05 break the triangle inequality: MuJoCo refuses the body
MASSLESS_TIP = BAD_INERTIA.replace(
    """<inertia ixx="0.01" iyy="0.01" izz="0.05" ixy="0" ixz="0" iyz="0"/>""",
    """<inertia ixx="0.01" iyy="0.01" izz="0.015" ixy="0" ixz="0" iyz="0"/>""").replace(
    """<inertial><origin xyz="0.15 0 0"/><mass value="0.5"/>
      <inertia ixx="0.002" iyy="0.003" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial>""", "")


def lagdyn_cli(*argv) -> int:
    """The `lagdyn` command line, in this process."""
    return cli_run({**COMMANDS, **ENGINE_COMMANDS}, list(map(str, argv)))


def lagdyn_exe() -> list[str]:
    exe = Path(sys.executable).with_name("lagdyn")
    return [str(exe)] if exe.exists() else [sys.executable, "-c", "from reference.cli import main; main()"]


def strict(text: str) -> dict:
    """json.loads refusing NaN, Infinity and -Infinity (Python's json accepts them by default)."""
    def refuse(name):
        raise ValueError(f"not strict JSON: {name}")
    return json.loads(text, parse_constant=refuse)


def read(folder: Path) -> dict:
    return strict((folder / "report.json").read_text())


def untimed(quantities: dict) -> dict:
    """The rows without their time_s, which differs from run to run."""
    return {k: {e: {f: v for f, v in row.items() if f != "time_s"} for e, row in rows.items()}
            for k, rows in quantities.items()}


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """`lagdyn report` with no robot, as a user runs it first: the installed script, default
    output folder reports/ in the working directory."""
    cwd = tmp_path_factory.mktemp("default")
    env = {k: v for k, v in os.environ.items() if k not in ("COLUMNS", "LINES")}     # a CI log
    p = subprocess.run([*lagdyn_exe(), "report", "--samples", "40"], cwd=cwd, capture_output=True,
                       text=True, timeout=120, env=env)
    return cwd / "reports", p


@pytest.fixture(scope="module")
def bad_inertia(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    urdf = d / "bad_inertia.urdf"
    urdf.write_text(BAD_INERTIA)
    status = lagdyn_cli("report", urdf, "--samples", "30", "--out", d / "out", "--junit", d / "junit.xml")
    return d, status


# -- a fresh run on the default robots -----------------------------------------------------

def test_default_run_writes_three_files_for_each_default_robot(default_run):
    out, p = default_run
    assert p.returncode == 0, p.stdout + p.stderr
    for name in ("course_rp", "panda"):
        for f in FILES:
            assert (out / name / f).stat().st_size > 0, f"{name}/{f}"
        assert not [x for x in out.iterdir() if x.name.startswith(".")], "temporary files left behind"
    assert "Traceback" not in p.stderr
    # the terminal summary: one table per robot, with its verdict
    assert "course-rp: 2 DoF, 40 samples" in p.stdout and "panda: 9 DoF, 40 samples" in p.stdout
    assert p.stdout.count("— PASS") == 2


def test_schema_is_a_valid_json_schema_shipped_in_the_package():
    jsonschema.Draft202012Validator.check_schema(schema())
    shipped = Path(reference.report.__file__).with_name("schema.json")
    assert json.loads(shipped.read_text()) == schema()


def test_report_json_follows_the_schema(default_run):
    out, _ = default_run
    for name in ("course_rp", "panda"):
        data = read(out / name)
        validate(data)
        # the fields the issue names, with their meaning
        assert data["samples"] == 40 and data["seed"] == 0 and data["tolerance"] == 1e-9
        assert data["dof"] == len(data["joint_names"]) == lagdyn.load(name).dof
        assert data["pass"] is True and data["failures"] == []
        assert list(data["engines"]) == engines_for(lagdyn.load(name))       # the default
        for k in ("M", "C", "G", "tau"):
            for e in data["engines"]:
                row = data["quantities"][k][e]
                assert row["pass"] and row["max_rel"] <= data["tolerance"]
                assert set(row["worst"]) >= {"q", "qd", "qdd", "index"}


def test_schema_rejects_what_is_not_a_report(default_run):
    """The schema constrains: a report missing `pass`, or with a string error, does not validate."""
    data = read(default_run[0] / "course_rp")
    for broken in (
        {k: v for k, v in data.items() if k != "pass"},
        {**data, "quantities": {**data["quantities"], "M": {"pinocchio": {
            **data["quantities"]["M"]["pinocchio"], "max_abs": "small"}}}},
        {**data, "quantities": {**data["quantities"], "X": {}}},
    ):
        with pytest.raises(jsonschema.ValidationError):
            validate(broken)


def test_versions_and_command_reproduce_the_report(default_run, tmp_path):
    out, _ = default_run
    data = read(out / "panda")
    assert data["versions"]["lagdyn"] == lagdyn.__version__
    assert data["versions"]["numpy"] == np.__version__
    assert data["versions"]["pin"] == metadata.version("pin")
    assert data["versions"]["mujoco"] == metadata.version("mujoco")
    # the command, run again, gives the same numbers
    argv = data["command"].split()
    assert argv[:3] == ["lagdyn", "report", "panda"]
    assert lagdyn_cli(*argv[1:], "--out", tmp_path, "--format", "json") == 0
    again = read(tmp_path / "panda")
    assert untimed(again["quantities"]) == untimed(data["quantities"])


def test_the_model_as_read_and_the_engines_used(default_run):
    data = read(default_run[0] / "course_rp")
    model = data["model"]
    assert [j["type"] for j in model["joints"]] == ["revolute", "prismatic"]
    assert [l["mass"] for l in model["links"]] == [2.0, 1.5]                 # m1, m2 of docs/course.md §4
    assert model["links"][0]["com"] == [0.0, 0.0, 0.5]                       # L1
    assert data["engines"]["pinocchio"]["source"].startswith("URDF exported by lagdyn.export.to_urdf")
    assert data["engines"]["mujoco"]["source"].startswith("MJCF exported by lagdyn.export.to_mjcf")
    md = (default_run[0] / "course_rp" / "report.md").read_text()
    for text in ("theta1", "prismatic", "URDF exported by lagdyn.export.to_urdf", "Physical checks",
                 data["command"]):
        assert text in md


# -- the numbers are right ------------------------------------------------------------------

def test_worst_case_is_where_the_error_is(default_run):
    """The worst entry and state of a row, recomputed live in lagdyn and in the engine."""
    data = read(default_run[0] / "panda")
    robot = lagdyn.load("panda")
    for k, f in (("M", lambda x, w: x.mass_matrix(w["q"])),
                 ("C", lambda x, w: x.coriolis(w["q"], w["qd"])),
                 ("tau", lambda x, w: x.inverse_dynamics(w["q"], w["qd"], w["qdd"]))):
        for name in data["engines"]:
            row = data["quantities"][k][name]
            w = {key: np.array(v) if v is not None else None for key, v in row["worst"].items()}
            idx = tuple(row["worst"]["index"])
            ours = f(robot, w)[idx]
            theirs = f(reference.engine(name, robot), w)[idx]
            assert ours == pytest.approx(row["worst"]["value"], rel=1e-12, abs=1e-12)
            assert theirs == pytest.approx(row["worst"]["reference"], rel=1e-12, abs=1e-12)
            assert row["max_abs"] >= abs(row["worst"]["value"] - row["worst"]["reference"]) * (1 - 1e-12)


def test_course_example_matches_the_closed_form(default_run):
    """docs/course.md §4: M = [[m1 L1² + m2 d2², 0], [0, m2]], G = 0, at the states the report names."""
    data = read(default_run[0] / "course_rp")
    m1, L1, m2 = 2.0, 0.5, 1.5
    for route in (data["quantities"], data["routes"]["lagrange_euler"]["quantities"]):
        for name in data["engines"]:
            w = route["M"][name]["worst"]
            d2 = w["q"][1]
            closed = np.array([[m1 * L1 ** 2 + m2 * d2 ** 2, 0], [0, m2]])
            assert w["value"] == pytest.approx(closed[tuple(w["index"])], abs=1e-14)
    assert data["quantities"]["G"]["pinocchio"]["max_abs"] < 1e-13


def test_every_route_is_in_the_report(default_run):
    data = read(default_run[0] / "panda")
    assert set(data["routes"]) == {"lagrange_euler", "newton_euler", "task_space", "engines"}
    assert set(data["routes"]["newton_euler"]["quantities"]) == {"tau"}
    assert set(data["routes"]["task_space"]["quantities"]["J"]) == {"pinocchio"}
    assert set(data["routes"]["engines"]["quantities"]) == {"M", "C", "G", "tau"}
    assert 1 <= data["routes"]["lagrange_euler"]["samples"] <= data["samples"]
    assert all(c["pass"] for c in data["checks"].values())


# -- where it fails, it says why ---------------------------------------------------------------

def test_an_inertia_mujoco_refuses_fails_the_report_and_says_why(bad_inertia):
    d, status = bad_inertia
    assert status == 1
    data = read(d / "out" / "bad_inertia")
    validate(data)
    assert data["pass"] is False
    assert any("triangle inequality" in w for w in data["model"]["warnings"])      # lagdyn saw it
    mj = data["engines"]["mujoco"]
    assert mj["loaded"] is False and "inertia must satisfy A + B >= C" in mj["error"]
    assert "mujoco could not load the robot" in data["failures"][0] and "'l1'" in data["failures"][0]
    for k in ("M", "C", "G", "tau"):
        assert data["quantities"][k]["mujoco"]["pass"] is False
        assert "inertia must satisfy" in data["quantities"][k]["mujoco"]["note"]
        assert data["quantities"][k]["pinocchio"]["pass"] is True                 # takes it as written
    assert "engines" not in data["routes"]
    for f in FILES:
        text = (d / "out" / "bad_inertia" / f).read_text()
        assert "FAIL" in text or '"pass": false' in text
        assert "inertia must satisfy A + B" in text


def test_junit_has_a_testcase_per_quantity_and_engine(bad_inertia):
    d, _ = bad_inertia
    data = read(d / "out" / "bad_inertia")
    suite = ET.parse(d / "junit.xml").getroot().find("testsuite")
    cases = {c.get("name"): c for c in suite.findall("testcase")}
    for k in ("M", "C", "G", "tau"):
        for e in ("pinocchio", "mujoco"):
            case = cases[f"lagdyn.{k}.{e}"]
            assert (case.find("failure") is not None) == (e == "mujoco")
    for case in cases.values():                 # a time and the measured value against its bound
        assert float(case.get("time")) >= 0
        props = {p.get("name"): p.get("value") for p in case.find("properties")}
        assert ("max_rel" in props and "tolerance" in props) or ("value" in props and "bound" in props)
    passing = {p.get("name"): p.get("value") for p in cases["lagdyn.M.pinocchio"].find("properties")}
    row = data["quantities"]["M"]["pinocchio"]
    assert float(passing["max_rel"]) == row["max_rel"] and float(passing["tolerance"]) == data["tolerance"]
    rows = [r for q in [data["quantities"], *(v["quantities"] for v in data["routes"].values())]
            for per in q.values() for r in per.values()]
    assert int(suite.get("tests")) == len(cases) == len(rows) + len(data["checks"])
    assert int(suite.get("failures")) == sum(not r["pass"] for r in rows) + sum(
        not c["pass"] for c in data["checks"].values())


def test_engines_disagreeing_with_lagdyn_and_with_each_other(tmp_path):
    """MuJoCo needs every moving body to have some inertia, so lagdyn's MJCF export raises each
    point-mass link of the course example by MJCF_MIN_INERTIA; both links turn with joint 1,
    so MuJoCo's M₀₀ is 2·MJCF_MIN_INERTIA larger. A tolerance below that exposes it."""
    status = lagdyn_cli("report", "course_rp", "--samples", "20", "--tolerance", "1e-15",
                        "--out", tmp_path, "--format", "json")
    assert status == 1
    data = read(tmp_path / "course_rp")
    pairs = data["routes"]["engines"]["quantities"]["M"]
    for row in (data["quantities"]["M"]["mujoco"], pairs["mujoco vs pinocchio"]):
        assert row["pass"] is False and row["worst"]["index"] == [0, 0]
        assert row["max_abs"] == pytest.approx(2 * MJCF_MIN_INERTIA, abs=2e-15)
        assert "raised by 1e-14" in row["note"]
    assert any(f.startswith("M (lagdyn fast path vs mujoco)") for f in data["failures"])
    assert any(f.startswith("M (mujoco vs pinocchio)") for f in data["failures"])
    # the verdict names MuJoCo and its cause; the other engines agree with lagdyn
    v = data["verdicts"]["lagdyn"]["M"]
    assert (v["kind"], v["odd"]) == ("engine", "mujoco") and "raised by 1e-14" in v["cause"]
    assert v["text"].startswith("engine mujoco disagrees with lagdyn and the other engines")
    assert v["agree"]["lagdyn vs pinocchio"] and not v["agree"]["lagdyn vs mujoco"]
    assert data["verdicts"]["lagdyn"]["C"]["kind"] == "agree"
    # the note shared by the failing rows is kept once, with every row it concerns
    assert [n["text"] for n in data["notes"]] == [data["quantities"]["M"]["mujoco"]["note"]]
    assert "M (lagdyn fast path vs mujoco)" in data["notes"][0]["rows"]
    assert not any("raised by" in f for f in data["failures"])
    # every failure line matches a row above the tolerance, and the other way round
    rows = [r for q in [data["quantities"], *(v["quantities"] for v in data["routes"].values())]
            for per in q.values() for r in per.values()]
    assert sum(not r["pass"] for r in rows) == len(data["failures"])
    assert all((r["max_rel"] <= 1e-15) == r["pass"] for r in rows)


def test_a_singular_mass_matrix_fails_the_physical_check(tmp_path):
    """A moving tip link without <inertial>: lagdyn and Pinocchio take it as massless, so M has a
    zero row and column; MuJoCo refuses it."""
    urdf = tmp_path / "massless_tip.urdf"
    urdf.write_text(MASSLESS_TIP)
    assert lagdyn_cli("report", urdf, "--samples", "10", "--out", tmp_path, "--format", "json") == 1
    data = read(tmp_path / "massless_tip")
    assert data["checks"]["M_positive_definite"]["pass"] is False
    assert data["checks"]["M_positive_definite"]["value"] <= 1e-12
    assert any(f.startswith("physical check M_positive_definite") for f in data["failures"])
    assert data["engines"]["mujoco"]["loaded"] is False
    assert data["quantities"]["M"]["pinocchio"]["pass"] is True


# -- bad input: exit 2, one line, nothing written ----------------------------------------------

def test_malformed_file_exits_2_with_one_line(tmp_path):
    bad = tmp_path / "broken.urdf"
    bad.write_text('<robot name="x"><link name="a"')
    p = subprocess.run([*lagdyn_exe(), "report", str(bad), "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0] and "not valid XML" in lines[0]
    assert "Traceback" not in p.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("content, name, problem", [
    ("name: x\njoints: [", "broken.yaml", "not valid YAML"),
    ("name: x\nconvention: dh\njoints:\n  - name: j\n    type: revolute\n", "nolink.yaml", "link"),
    (None, "no_such_robot", "no such file"),
])
def test_bad_robots_exit_2_before_anything_is_written(tmp_path, capsys, content, name, problem):
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    # the good robot first: still nothing is written, the bad input is found before any work
    assert lagdyn_cli("report", "course_rp", path, "--out", tmp_path / "out") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and problem in err[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("option", [["--samples", "0"], ["--engines", "bullet"], ["--format", "pdf"],
                                    ["--tolerance", "-1"]])
def test_bad_options_exit_2(option, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        lagdyn_cli("report", "course_rp", *option, "--out", tmp_path)
    assert e.value.code == 2
    assert option[0] in capsys.readouterr().err


# -- options and atomic writes --------------------------------------------------------------

def test_format_and_engines_options(tmp_path):
    assert lagdyn_cli("report", "course_rp", "--samples", "5", "--engines", "pinocchio",
                      "--format", "json,md", "--out", tmp_path) == 0
    files = sorted(p.name for p in (tmp_path / "course_rp").iterdir())
    assert files == ["report.json", "report.md"]
    data = read(tmp_path / "course_rp")
    assert list(data["engines"]) == ["pinocchio"] and data["samples"] == 5
    assert set(data["quantities"]["M"]) == {"pinocchio"} and "engines" not in data["routes"]


@pytest.fixture(scope="module")
def previous():
    """A small report and its three files, rendered once."""
    report = build(lagdyn.load("course_rp"), samples=5, seed=3)
    return report, render(report)


@pytest.mark.parametrize("module, function, error", [
    (render_html_module, "render", RuntimeError("renderer crashed")),
    (plots_module, "figures", KeyboardInterrupt()),
])
def test_a_failing_renderer_leaves_the_previous_report_intact(previous, tmp_path, monkeypatch,
                                                              module, function, error):
    report, files = previous
    folder = tmp_path / "course_rp"
    write_folder(folder, files)

    def crash(*a, **k):
        raise error
    monkeypatch.setattr(module, function, crash)
    with pytest.raises(type(error)):
        write(report, folder)
    assert {f: (folder / f).read_bytes() for f in FILES} == files
    assert sorted(p.name for p in tmp_path.iterdir()) == ["course_rp"]       # no temporary folder


def test_log_axis_labels_are_unicode_powers_of_ten():
    """The labels of a log axis read as LogFormatterSciNotation's mathtext would draw them."""
    label = plots_module.Powers(base=10)
    assert [label(x) for x in (1e-16, 1.0, 1e3, 1e12)] == ["10⁻¹⁶", "10⁰", "10³", "10¹²"]
    assert [label(x) for x in (2e-16, 5e-19, 3e4)] == ["2×10⁻¹⁶", "5×10⁻¹⁹", "3×10⁴"]
    assert plots_module.Powers(base=10, labelOnlyBase=True)(2e-16) == ""     # decades only


def test_figures_draw_no_mathtext(previous):
    """Every tick label of the three figures (colorbar included) is plain text, and the log axes
    are labelled with powers of ten."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    drawn = plots_module.drawings(previous[0])
    assert set(drawn) == {"heatmap_M", "errors", "sweep"}
    for name, (draw, _) in drawn.items():
        fig = draw()
        FigureCanvasAgg(fig).draw()
        labels = [t.get_text() for ax in fig.axes for axis in (ax.xaxis, ax.yaxis)
                  for t in axis.get_ticklabels(which="both") if t.get_text()]
        assert labels and not [t for t in labels if "$" in t], name
        assert any("10⁻" in t for t in labels), name


def test_the_engines_load_before_lagdyn_computes():
    """The engines' imports and parsers run before lagdyn's first kernel call (where a first
    run waits for lagdyn's kernels to compile)."""
    stages = []
    build(lagdyn.load("course_rp"), samples=5, seed=0, engines=["pinocchio"],
          progress=lambda stage, total=None: stages.append(stage) or (lambda k=1: None))
    assert stages[:3] == ["sampling states", "loading the engines", "lagdyn: M, C, G, τ"]


def test_the_report_command_leaves_the_garbage_collector_on(tmp_path):
    """`lagdyn report` pauses the collector while it computes and draws, and turns it back on,
    after a report and after a report that cannot be written."""
    import gc
    assert gc.isenabled()
    assert lagdyn_cli("report", "course_rp", "--samples", "5", "--engines", "pinocchio",
                      "--format", "json", "--out", tmp_path) == 0
    assert gc.isenabled()
    (tmp_path / "file").write_text("")
    assert lagdyn_cli("report", "course_rp", "--samples", "5", "--engines", "pinocchio",
                      "--format", "json", "--out", tmp_path / "file" / "out") == 2
    assert gc.isenabled()


def test_an_interrupted_write_leaves_no_half_written_file(previous, tmp_path, monkeypatch):
    """Interrupted between moving the files into place: each file is either the old one or the
    new one, complete."""
    folder = tmp_path / "course_rp"
    write_folder(folder, previous[1])
    new_report = build(lagdyn.load("course_rp"), samples=6, seed=4)
    formats = ("json", "md")
    new = render(new_report, formats)
    moved = []
    real_replace = os.replace

    def replace_then_stop(src, dst):
        if moved:
            raise KeyboardInterrupt
        real_replace(src, dst)
        moved.append(dst)
    monkeypatch.setattr(os, "replace", replace_then_stop)
    with pytest.raises(KeyboardInterrupt):
        write(new_report, folder, formats)
    now = {f: (folder / f).read_bytes() for f in FILES}
    assert now["report.html"] == previous[1]["report.html"]
    for f in new:
        assert now[f] in (previous[1][f], new[f])
    assert sum(now[f] == new[f] for f in new) == 1 and new["report.json"] != previous[1]["report.json"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["course_rp"]


def test_romeo_small_fails_on_mujoco_and_names_the_link(tmp_path):
    """example-robot-data's romeo_small: inertias that break the triangle inequality, which
    MuJoCo refuses and Drake would silently replace (its engine refuses); the report names the
    link, and lagdyn's reading of the file shows the cause."""
    assert lagdyn_cli("report", "romeo_small", "--samples", "5", "--out", tmp_path, "--format", "json") == 1
    data = read(tmp_path / "romeo_small")
    error = data["engines"]["mujoco"]["error"]
    link = error.split("Element name '")[1].split("'")[0]
    assert "inertia must satisfy A + B >= C" in error
    assert any(f"link '{link}'" in w and "triangle inequality" in w for w in data["model"]["warnings"])
    assert all(data["quantities"][k]["pinocchio"]["pass"] for k in ("M", "C", "G", "tau"))
    drake_error = data["engines"]["drake"]["error"]       # Drake would replace that inertia
    assert f"link '{link}'" in drake_error and "triangle inequality" in drake_error
    assert data["failures"] == [f"mujoco could not load the robot: {error}",
                                f"drake could not load the robot: {drake_error}"]


# -- the terminal summary and --help ------------------------------------------------------------

def test_summary_in_a_ci_log_uses_its_full_width_and_says_where_it_wrote(default_run):
    """No terminal and no COLUMNS: the tables are as wide as their content, none of their rows
    wraps, the physical checks are a table of their own, and the last line names the folders."""
    out, p = default_run
    lines = p.stdout.splitlines()
    panda = lines[next(i for i, line in enumerate(lines) if line.startswith("panda:")):]
    table = [line for line in panda[1:] if line[:1] in "┏┃┡│└"]
    first = table[:next(i for i, line in enumerate(table) if line.startswith("└")) + 1]
    assert len({cell_len(line) for line in first}) == 1 and cell_len(first[0]) > 80   # wider than 80, unwrapped
    assert "Newton–Euler" in p.stdout and "…" not in p.stdout
    header = first[1]
    assert "vs pinocchio" in header and "mujoco vs pinocchio" in header and "verdict" in header
    assert not any("PASS" in line or "FAIL" in line for line in first)         # no check under an engine
    assert "physical checks of lagdyn's model" in p.stdout
    assert lines[-1] == "written: report.json, report.md, report.html into reports/course_rp/, reports/panda/"


def test_help_names_defaults_and_ends_with_examples(capsys):
    with pytest.raises(SystemExit):
        lagdyn_cli("report", "--help")
    text = capsys.readouterr().out
    tail = text.rstrip().splitlines()
    assert tail[-4] == "examples:" and all(line.startswith("  lagdyn report") for line in tail[-3:])
    assert "default: every engine that accepts the robot" in " ".join(text.split())
    assert "default: course_rp and panda" in text and "(default 1000)" in text


# -- verdicts -----------------------------------------------------------------------------------

def planted(robot, joint: int, shift: float):
    """A copy of `robot` whose joint `joint` sits `shift` metres further along x in its parent:
    lagdyn misreading one row of the file (the robot itself is not changed)."""
    import dataclasses
    pre = robot.joints[joint].pre.copy()
    pre[0, 3] += shift
    joints = list(robot.joints)
    joints[joint] = dataclasses.replace(joints[joint], pre=pre)
    return lagdyn.Robot(name=robot.name, joints=joints, links=list(robot.links), g=robot.g, base=robot.base,
                        source=robot.source, kind=robot.kind)


def test_a_planted_lagdyn_mistake_is_named_by_the_verdict(tmp_path):
    """Panda's URDF read by Pinocchio and MuJoCo from the original file; lagdyn's reading moved
    by 5 cm at joint 4: both engines agree with each other and not with lagdyn."""
    robot = lagdyn.load("panda")
    wrong = planted(robot, 3, 0.05)
    assert np.abs(wrong.mass_matrix(np.zeros(robot.dof)) - robot.mass_matrix(np.zeros(robot.dof))).max() > 1e-3
    data = build(wrong, samples=12, seed=0, engines=("pinocchio", "mujoco")).data
    validate(data)
    assert data["pass"] is False
    for route, k in (("lagdyn", "M"), ("lagdyn", "G"), ("lagdyn", "tau"), ("lagrange_euler", "M"),
                     ("newton_euler", "tau")):
        v = data["verdicts"][route][k]
        assert (v["kind"], v["odd"], v["text"]) == ("lagdyn", "lagdyn", "lagdyn disagrees with every engine")
        assert v["agree"] == {"lagdyn vs pinocchio": False, "lagdyn vs mujoco": False, "mujoco vs pinocchio": True}
    # the same robot, read right, agrees
    assert all(v["kind"] == "agree" for v in build(robot, samples=12, seed=0, engines=("pinocchio", "mujoco"))
               .data["verdicts"]["lagdyn"].values())


# -- odd but valid robots: always a full report, strict JSON -----------------------------------

ODD_ROBOTS = {
    # a single point mass (no inertia), on its joint's axis: M = C = G = 0
    "point_mass.yaml": """name: point-mass
convention: dh
joints:
  - {name: j1, type: revolute, theta: 0, d: 0, a: 0, alpha: 0, link: {mass: 1}}
""",
    # a massless tip link
    "massless_link.yaml": """name: massless-link
convention: dh
joints:
  - {name: j1, type: revolute, theta: 0, d: 0, a: 0.5, alpha: 0,
     link: {mass: 2, com: [-0.25, 0, 0], inertia: [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.01]]}}
  - {name: j2, type: revolute, theta: 0, d: 0, a: 0.3, alpha: 0, link: {mass: 0}}
""",
    # negative zeros everywhere a number goes
    "negative_zero.yaml": """name: negative-zero
convention: dh
gravity: [-0.0, -0.0, -9.81]
joints:
  - {name: j1, type: revolute, theta: -0.0, d: -0.0, a: 0.5, alpha: -0.0, limits: [-0.0, 3.0],
     link: {mass: 1.0, com: [-0.0, -0.0, -0.0]}}
  - {name: j2, type: prismatic, theta: -0.0, d: -0.0, a: -0.0, alpha: -0.0, limits: [-0.0, 0.5],
     link: {mass: -0.0}}
""",
}


def test_odd_but_valid_robots_get_a_full_report(tmp_path):
    """One `lagdyn report` (the installed script, this tree on PYTHONPATH) on the three files."""
    for name, text in ODD_ROBOTS.items():
        (tmp_path / name).write_text(text)
    p = subprocess.run([*lagdyn_exe(), "report", *ODD_ROBOTS, "--samples", "20", "--junit", "junit.xml"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=180, env=dict(os.environ))
    assert p.returncode in (0, 1), p.stderr
    assert "Traceback" not in p.stderr and "Error" not in p.stderr
    for name in ODD_ROBOTS:
        folder = tmp_path / "reports" / Path(name).stem
        data = read(folder)                                   # strict JSON
        validate(data)
        assert sorted(x.name for x in folder.iterdir()) == sorted(FILES)
        assert set(data["quantities"]) == {"M", "C", "G", "tau"}
        for per in data["quantities"].values():
            for row in per.values():
                assert row["max_rel"] is not None and np.isfinite(row["max_rel"])
    point = read(tmp_path / "reports" / "point_mass")
    # M = 0 exactly: a moving body without mass; MuJoCo's 1e-14 inertia floor, measured against
    # the robot's own floor, is MuJoCo's disagreement, and the verdict says so
    assert point["checks"]["M_positive_definite"]["pass"] is False
    assert point["checks"]["M_positive_definite"]["value"] == 0.0
    assert point["verdicts"]["lagdyn"]["M"]["odd"] == "mujoco"
    assert point["quantities"]["M"]["pinocchio"]["pass"] is True
    assert read(tmp_path / "reports" / "negative_zero")["model"]["links"][1]["mass"] == 0.0
    ET.parse(tmp_path / "junit.xml")


def test_nonfinite_values_are_written_as_null_with_where_they_were():
    from reference.report.run import json_safe
    data = json_safe({"a": {"b": [1.0, float("nan")]}, "c": float("-inf"), "d": 2})
    assert data["a"]["b"] == [1.0, None] and data["c"] is None and data["d"] == 2
    assert data["nonfinite"] == [{"path": "a.b[1]", "value": "nan"}, {"path": "c", "value": "-inf"}]


def test_markdown_shows_html_like_text_as_written(tmp_path):
    """MuJoCo drops a mesh it cannot find and says so with `<visual>/<collision>`: report.md
    must keep the words (a Markdown renderer would take them for HTML tags)."""
    urdf = tmp_path / "meshy.urdf"
    sound = BAD_INERTIA.replace('izz="0.05"', 'izz="0.015"')          # within the triangle inequality
    urdf.write_text(sound.replace('<link name="base"/>', '<link name="base"><visual><geometry>'
                                  '<mesh filename="missing.stl"/></geometry></visual></link>'))
    report = build(lagdyn.load(str(urdf)), samples=5, seed=0, engines=("mujoco",))
    assert any("<visual>/<collision>" in w for w in report.data["engines"]["mujoco"]["warnings"])
    md = render(report, ("md",))["report.md"].decode()
    assert "&lt;visual&gt;/&lt;collision&gt; elements removed" in md and "<visual>" not in md


# -- any small valid robot file: report.json validates and is strict JSON -------------------------

def _number(lo, hi):
    return st.one_of(st.sampled_from([0.0, -0.0, lo, hi]), st.floats(lo, hi, allow_nan=False))


@st.composite
def robot_files(draw):
    """Small robot files: 1–3 DH rows of either type, masses and lengths that may be zero (or
    -0.0), with or without a centre of mass and a diagonal inertia, any gravity (zero too)."""
    joints = []
    for i in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["revolute", "prismatic"]))
        link = {"mass": draw(_number(0.0, 5.0))}
        if draw(st.booleans()):
            link["com"] = [draw(_number(-0.5, 0.5)) for _ in range(3)]
        if draw(st.booleans()):
            a, b = draw(_number(0.0, 0.1)), draw(_number(0.0, 0.1))
            c = draw(st.floats(abs(a - b), a + b)) if a + b > 0 else 0.0      # principal moments
            link["inertia"] = [[a, 0, 0], [0, b, 0], [0, 0, c]]
        row = {"name": f"j{i}", "type": kind, "theta": draw(_number(-3.0, 3.0)), "d": draw(_number(-0.5, 0.5)),
               "a": draw(_number(-0.5, 0.5)), "alpha": draw(_number(-3.0, 3.0)), "link": link}
        if kind == "prismatic":
            lo = draw(_number(-0.5, 0.4))
            row["limits"] = [lo, lo + draw(st.floats(0.01, 0.5))]
        joints.append(row)
    g = draw(st.sampled_from([[0, 0, -9.81], [0.0, -0.0, 0.0], [0, -9.81, 0]]))
    return {"name": "random", "convention": draw(st.sampled_from(["dh", "mdh"])), "angles": "rad",
            "gravity": g, "joints": joints}


@settings(max_examples=examples(0.2, at_least=6))
@given(robot_files())
def test_any_small_robot_gets_a_valid_strict_report(tmp_path_factory, content):
    import yaml

    from lagdyn.errors import RobotFileError
    path = tmp_path_factory.mktemp("random") / "random.yaml"
    path.write_text(yaml.safe_dump(content))
    try:
        robot = lagdyn.load(str(path))
    except RobotFileError:                      # refused in one line: the loader's concern, not ours
        assume(False)
    files = render(build(robot, samples=4, seed=0), ("json", "md"))          # "json" validates
    data = strict(files["report.json"].decode())
    validate(data)
    assert data["failures"] or data["pass"]
    assert set(data["verdicts"]["lagdyn"]) == {"M", "C", "G", "tau"}
