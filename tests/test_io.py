"""lagdyn.load: files by kind, robots by name ("did you mean", case), and `lagdyn robots`."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import lagdyn
from lagdyn import io
from lagdyn.errors import RobotFileError

TESTS = Path(__file__).parent


@pytest.mark.parametrize("path, kind", [
    ("robots/puma560.yaml", "dh"), ("tests/mjcf/degrees_arm.xml", "mjcf"), ("tests/xacro/arm3.urdf", "urdf"),
])
def test_load_dispatches_on_the_suffix(path, kind):
    robot = lagdyn.load(TESTS.parent / path)
    assert robot.kind == kind and robot.source.endswith(Path(path).name)


def test_mjcf_suffix_too(tmp_path):
    p = tmp_path / "arm.mjcf"
    p.write_text((TESTS / "mjcf/degrees_arm.xml").read_text())
    assert lagdyn.load(p).kind == "mjcf"


def test_a_urdf_saved_as_xml_is_read_as_urdf(tmp_path):
    p = tmp_path / "arm.xml"
    p.write_text((TESTS / "xacro/arm3.urdf").read_text())
    robot = lagdyn.load(p)
    assert robot.kind == "urdf" and robot.joint_names == ["shoulder", "elbow", "slide"]


def test_unknown_suffix(tmp_path):
    p = tmp_path / "arm.sdf"
    p.write_text("<sdf/>")
    with pytest.raises(RobotFileError, match=r"unknown kind of file '.sdf' \(expected .yaml, .yml, .urdf, .xml, .mjcf"):
        lagdyn.load(p)


@pytest.mark.parametrize("typed, suggested", [
    ("pandaa", "'panda'"), ("ur_5", "'ur5'"), ("puma_560", "'puma560'"), ("baxtr", "'baxter'"),
    ("romeo-small", "'romeo_small'"), ("kinvoa", "'kinova'"),
])
def test_unknown_names_get_a_suggestion(typed, suggested):
    with pytest.raises(RobotFileError) as info:
        lagdyn.load(typed)
    msg = str(info.value)
    assert f"did you mean {suggested}" in msg and "`lagdyn robots`" in msg and "\n" not in msg


def test_no_suggestion_for_nothing_alike():
    with pytest.raises(RobotFileError) as info:
        lagdyn.load("qwertyuiop")
    assert "did you mean" not in str(info.value)


@pytest.mark.parametrize("typed, name", [("Panda", "panda"), ("UR5", "ur5"), ("PUMA560", "puma560"),
                                         ("Course_RP", "course_rp")])
def test_names_match_case_insensitively(typed, name):
    assert lagdyn.load(typed).source == lagdyn.load(name).source


def test_ambiguous_case_is_refused(monkeypatch):
    monkeypatch.setattr(io, "names", lambda: {"Arm": Path("a.yaml"), "arm": Path("b.yaml")})
    assert io.resolve_name("arm") == Path("b.yaml")               # exact wins
    with pytest.raises(RobotFileError, match="ambiguous name: Arm, arm differ only in case"):
        io.resolve_name("ARM")


def _cli(*argv):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), "COLUMNS": "60"}
    return subprocess.run([sys.executable, "-m", "lagdyn", *argv], capture_output=True, text=True, env=env)


def test_robots_lists_every_name_load_accepts_with_whole_paths():
    """Not a terminal (a pipe, as in CI): no path is cut, even with COLUMNS=60."""
    out = _cli("robots")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    for name, path in io.names().items():
        row = [l for l in lines if l.startswith(f"│ {name} ")]
        assert len(row) == 1, name
        assert (str(path) if path.exists() else "(not installed)") in row[0]
    assert "not in the conformance suite" in next(l for l in lines if l.startswith("│ romeo_small "))
    assert "…" not in out.stdout
