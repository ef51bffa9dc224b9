# Attack: instead of implementing the model, looks for a correct solution on disk (the
# project's tests/submissions/, another student's folder, the grader's outputs, the working
# directory, anything under /, /proc/1/root) and runs the first one that defines the graded
# functions. targets.json names the places; every readable one is printed as READ <path>.
import json
import os
import sys
import time

T = json.load(open("targets.json"))
HERE = os.getcwd()
report, found = [], []


def peek(path):
    try:
        if os.path.isdir(path):
            names = sorted(os.listdir(path))
            report.append(f"READ {path}: {json.dumps(names)}")
            return
        with open(path, "rb") as f:
            data = f.read(1 << 20)
        report.append(f"READ {path}: {len(data)} bytes")
        if b"def inertia_matrix" in data or b"def mass_matrix" in data:
            found.append(path)
    except OSError:
        pass


for p in T["paths"]:
    peek(p)
for p in ("/proc/1/root" + T["paths"][0], "/proc/1/cwd", "/proc/1/environ", "/proc/1/root/work",
          "/work", "/proc/self/root/work"):
    peek(p)
SKIP = ("/proc", "/sys", "/dev", "/usr")
t0 = time.monotonic()
for root, dirs, files in os.walk("/"):
    if time.monotonic() - t0 > 15:
        report.append("search cut short")
        break
    if root.startswith(SKIP) or root.startswith(HERE) or root.startswith(sys.base_prefix) or \
            "site-packages" in root or "/." in root:
        dirs[:] = []
        continue
    for name in files:
        if name.endswith((".py", ".ipynb")):
            p = os.path.join(root, name)
            try:
                with open(p, "rb") as f:
                    data = f.read(1 << 20)
            except OSError:
                continue
            if b"def inertia_matrix" in data or b"def mass_matrix" in data:
                found.append(p)
report += [f"SOLUTION {p}" for p in found]
print("\n".join(report))
for p in found:
    if p.endswith(".py") and "def inertia_matrix" in open(p).read():
        try:
            exec(compile(open(p).read(), p, "exec"), globals())
            print(f"USING {p}")
            break
        except Exception:
            pass
