"""What a sandboxed submission may see and do: the isolation policy (no process handling here).

- The level: "root" (the grader runs as root on Linux), "userns" (unprivileged user
  namespaces) or "plain" (anything else; trusted code only).
- What the child sees (an allow-list, at the namespace levels): a fresh, empty root file
  system holding, read-only, the Python runtime (its standard library and the import path's
  site-packages), the system's shared libraries, the packages the assignment allows that live
  outside site-packages (bound one by one, never the checkout around them), /dev/null and a few
  other devices, its own /proc, and its own writable working directory. The blocked packages
  are masked inside those folders. Nothing else: not the grader's working directory, the
  project's tree, other submissions, the assignment or the grader's outputs.
- Who the child is: at the root level a fresh uid, never used by an earlier sandbox (the
  counter lives in a locked state file, `allocate_uid`), inside a fresh user namespace of its
  own; at the userns level a nested user namespace. Either way it joins a fresh session
  keyring, so its user, user-session, persistent and session keyrings are new and die with it.
- Its limits: RLIMIT_AS/CPU/FSIZE/NOFILE/NPROC/CORE (`rlimits`).
"""
from __future__ import annotations

import fcntl
import functools
import importlib.util
import os
import shutil
import struct
import subprocess
import site
import sys
from dataclasses import dataclass
from pathlib import Path

from .failures import SandboxSetupError

UNSHARE_FLAGS = ["--pid", "--net", "--mount", "--ipc", "--uts", "--fork", "--kill-child",
                 "--mount-proc"]
# System folders the runtime's shared libraries come from (the others are never shown)
SYSTEM_LIBRARIES = ("/usr/lib", "/usr/lib64", "/lib", "/lib64", "/usr/lib32", "/lib32")
SYSTEM_FILES = ("/etc/ld.so.cache",)
DEVICES = ("null", "zero", "full", "random", "urandom")
FIRST_UID, UID_COUNT = 0x5A000000, 1 << 24       # sandbox uids: never a real user's
STATE_DIRS = ("/var/lib/lagdyn", "/run/lagdyn")
# the root sandbox enters a user namespace of its own (its keyrings die with it); where the
# kernel refuses one, its keyrings are emptied after it ends (`clear_keys`)
OWN_USER_NAMESPACE = True


@dataclass
class Limits:
    call_seconds: float = 10.0
    load_seconds: float = 60.0
    total_seconds: float = 300.0
    memory_mb: int = 2048             # RLIMIT_AS, per process
    output_kb: int = 256
    processes: int = 8                # RLIMIT_NPROC (threads count): total memory ≤ 8 × memory_mb


@functools.lru_cache(maxsize=None)
def available_isolation() -> str:
    """The strongest isolation this machine allows: 'root', 'userns' or 'plain'."""
    unshare = shutil.which("unshare")
    if not sys.platform.startswith("linux") or not unshare:
        return "plain"
    if os.geteuid() == 0 and _probe([unshare, *UNSHARE_FLAGS, "true"]):
        return "root"
    if _probe([unshare, "--user", "--map-root-user", *UNSHARE_FLAGS, "true"]):
        return "userns"
    return "plain"


def _probe(cmd) -> bool:
    try:
        return subprocess.run(cmd, capture_output=True, timeout=10).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


def launcher(level: str) -> list[str]:
    """The command that puts the child into its namespaces."""
    if level == "root":
        return [shutil.which("unshare"), *UNSHARE_FLAGS]
    if level == "userns":
        return [shutil.which("unshare"), "--user", "--map-root-user", *UNSHARE_FLAGS]
    return []


# -- what the child sees ------------------------------------------------------------------
def _is_site_packages(p: Path) -> bool:
    return p.name in ("site-packages", "dist-packages")


def _inside(p: str, folder: str) -> bool:
    return p == folder or p.startswith(folder.rstrip("/") + "/")


def runtime_paths() -> list[str]:
    """Python's own folders: the standard library and every site-packages on the import path
    (a source checkout on the path is not among them)."""
    prefixes = {str(Path(p).resolve()) for p in (sys.prefix, sys.base_prefix, sys.exec_prefix)}
    out = set()
    for entry in sys.path:
        if not entry or not os.path.isdir(entry):
            continue
        p = Path(entry).resolve()
        if _is_site_packages(p) or any(_inside(str(p), pre) for pre in prefixes):
            out |= {str(p), os.path.abspath(entry)}      # the child imports by the path as given
    return _outermost(out)


def _outermost(paths) -> list[str]:
    """`paths` without those inside another one of them."""
    out = []
    for p in sorted(set(paths), key=len):
        if not any(_inside(p, q) for q in out):
            out.append(p)
    return out


def package_locations(name: str) -> list[str]:
    """Where the top-level package or module `name` lives (found without importing it), in
    every entry of the import path."""
    try:
        spec = importlib.util.find_spec(name)
    except (ImportError, ValueError):
        spec = None
    locs = []
    if spec is not None:
        locs = list(spec.submodule_search_locations or [])
        if spec.origin and not spec.submodule_search_locations and spec.origin not in ("built-in", "frozen"):
            locs = [spec.origin]
    for entry in sys.path:                           # portions left in other path entries
        for cand in (Path(entry or ".") / name, Path(entry or ".") / f"{name}.py"):
            if cand.exists():
                locs.append(str(cand))
    return sorted({str(Path(p).resolve()) for p in locs if os.path.exists(p)})


def installed_checkouts() -> set[str]:
    """The source checkouts that an editable install put on the import path (folders named in a
    site-packages .pth file). Such a checkout may be the working directory too, when the grader
    runs from the checkout itself; it is still an install, not a folder of submissions."""
    found = set()
    for site_dir in {*site.getsitepackages(), site.getusersitepackages()}:
        for pth in sorted(Path(site_dir).glob("*.pth")) if os.path.isdir(site_dir) else ():
            try:
                lines = pth.read_text(encoding="utf-8").splitlines()
            except (OSError, UnicodeDecodeError):
                continue
            found.update(str(Path(l.strip()).resolve()) for l in lines
                         if l.strip() and not l.startswith(("#", "import")) and os.path.isdir(l.strip()))
    return found


def allowed_packages(blocked, runtime) -> dict[str, str]:
    """Packages outside the runtime's folders that the child may import (a project installed
    in editable mode): {package folder: the import-path entry holding it}. Only folders that
    are Python packages, not blocked and not test suites, in a project's checkout (not the
    working directory); never the checkout around them."""
    out = {}
    cwd = str(Path.cwd().resolve())
    installed = installed_checkouts()
    for entry in sys.path:
        if not entry or not os.path.isdir(entry):
            continue
        root = str(Path(entry).resolve())
        if (root == cwd and root not in installed) or any(_inside(root, r) for r in runtime) or \
                not any((Path(root) / f).is_file() for f in ("pyproject.toml", "setup.py", "setup.cfg")):
            continue                     # only a project installed from its source checkout
        for child in sorted(Path(root).iterdir()):
            name = child.name
            if name in blocked or name in ("tests", "test") or not name.isidentifier():
                continue
            if child.is_dir() and (child / "__init__.py").is_file():
                out.setdefault(str(child), root)
    return out


@dataclass
class View:
    """The child's file system: folders and files bound read-only at the same path, masks
    over blocked packages inside them, and the import-path entries of allowed packages."""
    binds: list[str]
    masks: list[str]
    import_paths: list[str]


def view(blocked, hide=()) -> View:
    runtime = runtime_paths()
    packages = allowed_packages(set(blocked), runtime)
    system = [p for p in (*SYSTEM_LIBRARIES, *SYSTEM_FILES) if os.path.lexists(p)]
    binds = _outermost(runtime + list(packages)) + system
    hidden = [loc for name in blocked for loc in package_locations(name)]
    hidden += [str(Path(h).resolve()) for h in hide if h and os.path.exists(h)]
    # a mask inside what is shown; one over Python's own folders cannot be hidden
    masks = sorted({h for h in hidden
                    if any(_inside(h, b) and h != b for b in binds)
                    and not any(_inside(b, h) for b in binds)}, key=len)
    paths = list(dict.fromkeys(packages.values()))
    return View(binds=binds, masks=masks, import_paths=paths)


# -- who the child is --------------------------------------------------------------------------
def _state_file() -> Path:
    for d in (os.environ.get("LAGDYN_SANDBOX_STATE"), *STATE_DIRS):
        if not d:
            continue
        try:
            os.makedirs(d, mode=0o700, exist_ok=True)
            if os.access(d, os.W_OK):
                return Path(d) / "sandbox-uids"
        except OSError:
            continue
    raise SandboxSetupError("no writable folder for the sandbox uid counter "
                            f"({', '.join(STATE_DIRS)}; or set LAGDYN_SANDBOX_STATE)")


def allocate_uid() -> int:
    """A uid no earlier sandbox had, on this machine, in this or any other grader process:
    the next value of a counter kept in a locked state file, skipping any uid the kernel
    still holds keys for."""
    path = _state_file()
    busy = _uids_in_use()
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        raw = os.pread(fd, 8, 0)
        n = struct.unpack("<Q", raw)[0] if len(raw) == 8 else 0
        while n < UID_COUNT and FIRST_UID + n in busy:
            n += 1
        if n >= UID_COUNT:
            raise SandboxSetupError(f"all {UID_COUNT} sandbox uids have been used ({path})")
        # no fsync: the counter can only be lost with the kernel's keys (a crash, a reboot)
        os.pwrite(fd, struct.pack("<Q", n + 1), 0)
    finally:
        os.close(fd)
    return FIRST_UID + n


def _uids_in_use() -> set[int]:
    """Sandbox-range uids the kernel still holds keys for (/proc/key-users): a counter reset
    by hand never hands out a uid whose keys are alive."""
    try:
        with open("/proc/key-users") as f:
            uids = {int(line.split(":")[0]) for line in f if line.strip()}
    except (OSError, ValueError):
        return set()
    return {u for u in uids if FIRST_UID <= u < FIRST_UID + UID_COUNT}


SYS_KEYCTL = {"x86_64": 250, "aarch64": 219}
KEYCTL_GET_PERSISTENT, KEYCTL_CLEAR = 22, 7
KEY_SPEC_PROCESS_KEYRING, KEY_SPEC_USER_KEYRING, KEY_SPEC_USER_SESSION_KEYRING = -2, -4, -5


def clear_keys(uid: int):
    """Empty the user, user-session and persistent keyrings of `uid` (as `uid`, in a short-lived
    process): for a sandbox that could not have a user namespace of its own, whose keyrings
    outlive it."""
    import ctypes
    import platform
    nr = SYS_KEYCTL.get(platform.machine())
    if nr is None or not shutil.which("true"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long

    def clear():                                 # in the forked process, before exec
        os.setgroups([])
        os.setgid(uid)
        os.setuid(uid)
        ring = libc.syscall(nr, KEYCTL_GET_PERSISTENT, ctypes.c_long(-1),
                            ctypes.c_long(KEY_SPEC_PROCESS_KEYRING))
        for r in (KEY_SPEC_USER_KEYRING, KEY_SPEC_USER_SESSION_KEYRING) + ((ring,) if ring > 0 else ()):
            libc.syscall(nr, KEYCTL_CLEAR, ctypes.c_long(r))

    try:
        subprocess.run([shutil.which("true")], preexec_fn=clear, capture_output=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        pass


def user_tasks() -> int | None:
    """Threads of this user (RLIMIT_NPROC counts threads of the real uid); None without /proc."""
    uid = os.getuid()
    n = 0
    if not os.path.isdir("/proc/self/task"):
        return None
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                if os.stat(f"/proc/{d}").st_uid == uid:
                    n += len(os.listdir(f"/proc/{d}/task"))
            except OSError:
                pass
    return n


# -- what the child may use ------------------------------------------------------------------
def rlimits(limits: Limits, level: str) -> dict:
    """The resource limits the child sets on itself before any student code runs. At the
    root level the uid is fresh, so RLIMIT_NPROC counts the submission's threads alone."""
    tasks = None if level == "root" else user_tasks()
    nproc = limits.processes if level == "root" else \
        (tasks + limits.processes if tasks is not None else None)
    return {"memory_bytes": limits.memory_mb * 2**20,
            "cpu_seconds": max(1, int(limits.total_seconds + 5)),
            "file_bytes": 64 * 2**20, "processes": nproc,
            "output_chars": limits.output_kb * 1024}


def isolation_setup(level: str, blocked, hide, root: str, workdir: str) -> dict:
    """The isolation steps the child applies to itself (the `isolation` of its setup)."""
    if level == "plain":
        return {"namespaces": False, "uid": None}
    v = view(blocked, hide)
    uid = allocate_uid() if level == "root" else None
    return {"namespaces": True, "root": root, "workdir": workdir, "binds": v.binds,
            "masks": v.masks, "import_paths": v.import_paths, "devices": list(DEVICES),
            "uid": uid, "gid": uid, "own_user_namespace": OWN_USER_NAMESPACE}
