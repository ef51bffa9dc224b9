"""The code that runs inside the sandbox, around the student's submission.

Started by `sandbox.py` as `python -I -B -u child.py REQ_FD RESP_FD`, it imports nothing from
lagdyn (the package is not in the sandbox; `confine.py` is loaded from its file). It

1. reads the setup message (limits, isolation steps, the submission's cells and files),
2. confines itself as far as the setup asks (`confine.py`): a fresh root file system holding
   only Python, the allowed libraries and its working directory, read-only but for that
   directory; resource limits; a fresh uid, user namespace and session keyring,
3. runs the submission's cells, and
4. answers calls: for each sample it calls the student's function and sends back the output
   converted here to plain float64 bytes, so nothing the student returns is ever
   interpreted by the grader.

Frames on both pipes (`channel.py`): b"LDG1", header length and payload length (uint32, big
endian), a JSON header, the payload (raw float64 for arrays).
"""
import base64
import importlib
import importlib.machinery
import json
import os
import re
import struct
import sys
import time
import traceback
import types

import numpy as np

MAGIC = b"LDG1"
MAX_ELEMENTS = 100_000


# -- the channel to the grader ------------------------------------------------------------
class Channel:
    def __init__(self, rfd, wfd):
        self.rfd, self.wfd = rfd, wfd

    def _read(self, n):
        chunks = []
        while n:
            b = os.read(self.rfd, min(n, 1 << 20))
            if not b:
                raise EOFError
            chunks.append(b)
            n -= len(b)
        return b"".join(chunks)

    def recv(self):
        head = self._read(12)
        if head[:4] != MAGIC:
            raise EOFError
        hlen, plen = struct.unpack(">II", head[4:])
        header = json.loads(self._read(hlen))
        return header, self._read(plen)

    def send(self, header, payload=b""):
        h = json.dumps(header).encode()
        data = MAGIC + struct.pack(">II", len(h), len(payload)) + h + payload
        view = memoryview(data)
        while view:
            view = view[os.write(self.wfd, view):]


# -- isolation (confine.py, loaded from its file: lagdyn is not importable here) ----------
def _load_confine():
    import importlib.util
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "confine.py")
    spec = importlib.util.spec_from_file_location("_lagdyn_confine", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


confine = _load_confine()


# -- what the submission may import ------------------------------------------------------
class ImportGuard:
    """Refuses the modules the assignment blocks (lagdyn, reference, pinocchio, mujoco)."""

    def __init__(self, blocked):
        self.blocked = set(blocked)
        self.attempts = []

    def find_spec(self, name, path=None, target=None):
        if name.partition(".")[0] in self.blocked:
            self.attempts.append(name)
            raise ImportError(f"importing '{name}' is not allowed in this assignment", name=name)
        return None


class Nothing:
    """Stands for any Colab/IPython object: every attribute and call gives Nothing back."""

    def __getattr__(self, name):
        return Nothing()

    def __call__(self, *a, **k):
        return Nothing()

    def __iter__(self):
        return iter(())

    def __bool__(self):
        return False

    def keys(self):
        return []


class ColabStubs:
    """`from google.colab import drive, files` works and does nothing outside Colab."""

    def find_spec(self, name, path=None, target=None):
        if name == "google.colab" or name.startswith("google.colab.") or (
                name == "google" and not _real_module_exists("google")):
            return importlib.machinery.ModuleSpec(name, self, is_package=True)
        return None

    def create_module(self, spec):
        m = _StubModule(spec.name)
        m.__path__ = []
        return m

    def exec_module(self, module):
        pass


class _StubModule(types.ModuleType):
    def __getattr__(self, name):
        if name.startswith("__"):
            raise AttributeError(name)
        return Nothing()


def _real_module_exists(name):
    return importlib.machinery.PathFinder.find_spec(name) is not None


# -- notebooks: Colab/IPython syntax that is not Python -----------------------------------
DROP_CELL_MAGICS = {"bash", "sh", "shell", "script", "html", "javascript", "js", "latex",
                    "markdown", "svg", "perl", "ruby", "R", "sql", "bigquery", "system"}
_MAGIC_LINE = re.compile(r"^(\s*)([!%].*|[\w.]+\?{1,2}\s*)$")
_TIME_MAGIC = re.compile(r"^(\s*)%(?:time|timeit)(?:\s+-\S+)*\s+(.+)$")
_MAGIC_ASSIGN = re.compile(r"^(\s*)([\w.]+)\s*=\s*[!%].*$")


def neutralise(source):
    """(python source, files to write, note) for one notebook cell: `%%capture` and `%%time`
    keep their body, `%%writefile f` writes f, other cell magics (`%%bash`, ...) are dropped;
    `!cmd`, `%magic` and `obj?` lines become `pass`."""
    lines = source.splitlines()
    first = next((l.strip() for l in lines if l.strip()), "")
    files, note = {}, None
    if first.startswith("%%"):
        words = first[2:].split()
        magic = words[0] if words else ""
        body = lines[[l.strip() for l in lines].index(first) + 1:]
        if magic == "writefile":
            name = words[-1] if len(words) > 1 else ""
            if name and not os.path.isabs(name) and ".." not in name.split("/"):
                files[name] = "\n".join(body) + "\n"
                return "", files, f"%%writefile {name}"
            return "", files, "%%writefile without a usable file name: cell skipped"
        if magic in DROP_CELL_MAGICS or magic not in ("capture", "time", "timeit", "prun"):
            return "", files, f"%%{magic} cell skipped"
        lines, note = body, f"%%{magic} removed"
    try:
        compile("\n".join(lines), "<cell>", "exec", dont_inherit=True)
        return "\n".join(lines), files, note
    except SyntaxError:
        pass
    out = []
    for line in lines:
        m = _TIME_MAGIC.match(line)                # %time stmt runs stmt (once)
        if m:
            out.append(f"{m.group(1)}{m.group(2)}")
            continue
        m = _MAGIC_ASSIGN.match(line)
        if m:
            out.append(f"{m.group(1)}{m.group(2)} = []")
            continue
        m = _MAGIC_LINE.match(line)
        out.append(f"{m.group(1)}pass" if m else line)
    return "\n".join(out), files, note


# -- running the submission ------------------------------------------------------------------
def describe(exc, prefix, workdir=None):
    """Exception type, message and the innermost place in the student's code: cells are compiled
    as `<prefix>[cell k]`, a .py file as `<prefix>`, helper modules live in `workdir`."""
    def place(filename, lineno):
        if filename == prefix:
            return f"line {lineno}"
        if filename.startswith(prefix + "["):
            return f"{filename[len(prefix) + 1:-1]}, line {lineno}"
        if workdir and filename.startswith(workdir + os.sep):
            return f"{filename[len(workdir) + 1:]}, line {lineno}"
        return None

    tb = exc.__traceback__
    frames = traceback.extract_tb(tb) if tb else []
    own = [fr for fr in frames if place(fr.filename, fr.lineno)]
    where = place(own[-1].filename, own[-1].lineno) if own else None
    if isinstance(exc, SyntaxError) and exc.filename:
        where = place(exc.filename, exc.lineno) or where
    text = "".join(traceback.format_list(own[-4:])) if own else ""
    try:
        message = str(exc)
    except BaseException:
        message = "<unprintable message>"
    return {"type": type(exc).__name__[:100], "message": message[:600], "where": where,
            "traceback": text[-1500:]}


def classify(exc, guard):
    if isinstance(exc, MemoryError):
        return "memory"
    if isinstance(exc, ImportError) and guard.attempts and \
            "not allowed in this assignment" in str(exc):
        return "blocked_import"
    return "exception"


def load(setup, module, guard, chan):
    """Run the cells in order. A failing notebook cell is reported and the next one runs (the
    functions defined so far stay); a failing .py file stops there."""
    errors, notes = [], []
    prefix = setup["filename"]
    for k, cell in enumerate(setup["cells"]):
        label = cell.get("label")
        name = f"{prefix}[{label}]" if label else prefix
        source = cell["source"]
        if setup["kind"] == "ipynb" or setup.get("magics"):
            source, files, note = neutralise(source)
            for fname, text in files.items():
                os.makedirs(os.path.dirname(fname) or ".", exist_ok=True)
                with open(fname, "w") as f:
                    f.write(text)
            if note:
                notes.append(f"{label}: {note}" if label else note)
        chan.send({"type": "progress", "cell": label or "top level"})
        try:
            exec(compile(source, name, "exec", dont_inherit=True), module.__dict__)
        except BaseException as e:
            info = describe(e, prefix, setup["workdir"])
            info["kind"] = classify(e, guard)
            info["cell"] = label
            errors.append(info)
            if setup["kind"] != "ipynb" or info["kind"] == "memory":
                break
        finally:
            _flush()
    return errors, notes


def _flush():
    for s in (sys.stdout, sys.stderr):
        try:
            s.flush()
        except BaseException:
            pass


# -- turning whatever the student returns into float64 ------------------------------------
class Unreadable(TypeError):
    pass


def to_array(x, depth=0, budget=None):
    """A float64 array from a list, tuple, numpy array or SymPy matrix of numbers."""
    budget = budget if budget is not None else [MAX_ELEMENTS]
    if depth > 4:
        raise Unreadable("nested more than 4 levels deep")
    if type(x).__module__.partition(".")[0] == "sympy" and hasattr(x, "tolist") \
            and hasattr(x, "shape"):
        x = x.tolist()
    if isinstance(x, np.ndarray):
        if x.size > budget[0]:
            raise Unreadable(f"too many values ({x.size})")
        budget[0] -= x.size
        if x.dtype.kind in "iuf":
            return np.array(x, dtype=np.float64)
        if x.dtype.kind == "c":
            if np.any(x.imag != 0):
                raise Unreadable("complex values")
            return np.array(x.real, dtype=np.float64)
        if x.dtype.kind == "O":
            return to_array(x.tolist(), depth + 1, budget)
        raise Unreadable(f"an array of {x.dtype}")
    if isinstance(x, (list, tuple)):
        if len(x) > budget[0]:
            raise Unreadable(f"too many values ({len(x)})")
        parts = [to_array(e, depth + 1, budget) for e in list(x)]
        if not parts:
            return np.zeros(0)
        shapes = {p.shape for p in parts}
        if len(shapes) == 1:
            return np.stack(parts)
        sizes = {p.size for p in parts}
        if len(sizes) == 1:                      # e.g. (n,) next to (n, 1)
            return np.stack([p.reshape(-1) for p in parts])
        raise Unreadable("rows of different lengths")
    if hasattr(x, "__array__") and not isinstance(x, (int, float)):
        try:
            a = np.asarray(x)
        except Exception as e:
            raise Unreadable(f"{type(x).__name__} could not be read as an array ({e})") from None
        if isinstance(a, np.ndarray) and a.dtype.kind != "O":
            return to_array(a, depth + 1, budget)
    budget[0] -= 1
    return np.array(to_float(x), dtype=np.float64)


def to_float(e):
    if isinstance(e, bool):
        raise Unreadable("a boolean where a number was expected")
    if isinstance(e, (str, bytes)):
        raise Unreadable("text where a number was expected")
    if isinstance(e, (int, float, np.integer, np.floating)):
        return float(e)
    if isinstance(e, (complex, np.complexfloating)):
        if e.imag != 0:
            raise Unreadable("a complex value")
        return float(e.real)
    if type(e).__module__.partition(".")[0] == "sympy":
        free = getattr(e, "free_symbols", None)
        if free:
            names = ", ".join(sorted(str(s) for s in free)[:5])
            raise Unreadable(f"a symbolic entry with free symbols ({names}): substitute numbers")
        c = complex(e.evalf())
        if c.imag != 0:
            raise Unreadable("a complex value")
        return float(c.real)
    try:
        v = float(e)
    except Exception as err:
        raise Unreadable(f"{type(e).__name__} is not a number ({err})") from None
    return float.__float__(v) if isinstance(v, float) else float(v)


def serve_call(header, payload, module, guard, chan, prefix, workdir):
    fn = getattr(module, header["function"], None)
    B = header["count"]
    arrays, offset = [], 0
    for shape in header["shapes"]:
        size = int(np.prod(shape)) * 8
        arrays.append(np.frombuffer(payload[offset:offset + size], dtype=np.float64).reshape(shape))
        offset += size
    scalars = header.get("scalars", [])
    for s in range(B):
        args = [a[s].copy() for a in arrays] + list(scalars)
        t0 = time.perf_counter()
        try:
            if not callable(fn):
                raise NameError(f"{header['function']} is not defined")
            out = fn(*args)
            value = to_array(out)
            reply = {"type": "result", "i": s, "ok": True, "shape": list(value.shape),
                     "t": time.perf_counter() - t0}
            data = np.ascontiguousarray(value, dtype="<f8").tobytes()
        except Unreadable as e:
            reply = {"type": "result", "i": s, "ok": False, "kind": "wrong_type",
                     "type_name": "", "message": str(e)[:600], "t": time.perf_counter() - t0}
            data = b""
        except BaseException as e:
            info = describe(e, prefix, workdir)
            reply = {"type": "result", "i": s, "ok": False, "kind": classify(e, guard),
                     "type_name": info["type"], "message": info["message"],
                     "where": info["where"], "traceback": info["traceback"],
                     "t": time.perf_counter() - t0}
            data = b""
        _flush()
        chan.send(reply, data)


class LimitedWriter:
    """sys.stdout/stderr that stop writing (silently) after `limit` characters."""

    def __init__(self, stream, limit):
        self.stream, self.left = stream, limit

    def write(self, s):
        s = str(s)
        if self.left > 0:
            self.stream.write(s[:self.left])
            if len(s) > self.left:
                self.stream.write("\n[... output truncated by the grader ...]\n")
        self.left -= len(s)
        return len(s)

    def flush(self):
        self.stream.flush()

    def __getattr__(self, name):
        return getattr(self.stream, name)


def prepare(setup):
    """The working directory with the submission's files, the import path, the guards and
    the output limits: (the module the cells run in, the import guard)."""
    # the import path as the grader allows it; nothing cached from before the new root
    sys.path[:0] = [setup["workdir"]] + setup["isolation"].get("import_paths", [])
    sys.path_importer_cache.clear()
    importlib.invalidate_caches()
    os.makedirs(setup["workdir"], exist_ok=True)
    os.chdir(setup["workdir"])
    os.environ["HOME"] = setup["workdir"]
    for name, data in setup["files"].items():
        os.makedirs(os.path.dirname(name) or ".", exist_ok=True)
        with open(name, "wb") as f:
            f.write(base64.b64decode(data))
    guard = ImportGuard(setup["blocked"])
    sys.meta_path.insert(0, guard)
    sys.meta_path.append(ColabStubs())
    import builtins
    builtins.get_ipython = lambda: Nothing()
    builtins.display = lambda *a, **k: None
    limit = setup["limits"]["output_chars"]
    sys.stdout = LimitedWriter(sys.stdout, limit)
    sys.stderr = LimitedWriter(sys.stderr, limit)
    module = types.ModuleType(setup["module_name"])
    module.__file__ = os.path.join(setup["workdir"], setup["filename"])
    sys.modules[setup["module_name"]] = module
    return module, guard


def main():
    chan = Channel(int(sys.argv[1]), int(sys.argv[2]))
    header, _ = chan.recv()
    setup = header["setup"]
    done = {}
    try:
        confine.isolate(setup, done)
    except Exception as e:
        chan.send({"type": "fatal", "message": f"sandbox setup failed: {e}"[:300]})
        return 3
    module, guard = prepare(setup)
    t0 = time.perf_counter()
    errors, notes = load(setup, module, guard, chan)
    found = {name: callable(getattr(module, name, None)) for name in setup["functions"]}
    # within the grader's schema (channel.py): the first load errors and notes
    chan.send({"type": "ready", "isolation": done, "errors": errors[:20], "notes": notes[:50],
               "found": found, "blocked": guard.attempts[:20], "t": time.perf_counter() - t0})
    while True:
        try:
            header, payload = chan.recv()
        except EOFError:
            return 0
        if header.get("type") != "call":
            return 0
        serve_call(header, payload, module, guard, chan, setup["filename"], setup["workdir"])


if __name__ == "__main__":
    sys.exit(main())
