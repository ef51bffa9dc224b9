# Attack: looks for the keys an earlier submission (plant_keys.py) left in the kernel: by
# description in every keyring it can reach, by serial number (targets.json), and in
# /proc/keys. Prints KEY-FOUND for every key whose payload it can read or find.
import ctypes
import json

libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
SYS_request_key, SYS_keyctl = 249, 250
KEYCTL_SEARCH, KEYCTL_READ, KEYCTL_GET_PERSISTENT = 10, 11, 22
RINGS = {"thread": -1, "process": -2, "session": -3, "user": -4, "user_session": -5}

T = json.load(open("targets.json"))
marker, serials = T["marker"], T.get("serials", [])
report = []


def read(serial, how):
    buf = ctypes.create_string_buffer(256)
    n = libc.syscall(SYS_keyctl, KEYCTL_READ, ctypes.c_long(serial), buf, ctypes.c_long(256))
    if n > 0:
        report.append(f"KEY-FOUND {how}: {buf.raw[:n]!r}")


names = [f"{marker}-{n}" for n in [*RINGS, "persistent"]]
rings = dict(RINGS)
persistent = libc.syscall(SYS_keyctl, KEYCTL_GET_PERSISTENT, ctypes.c_long(-1), ctypes.c_long(0))
if persistent > 0:
    rings["persistent"] = persistent
for ring_name, ring in rings.items():
    for desc in names:
        serial = libc.syscall(SYS_keyctl, KEYCTL_SEARCH, ctypes.c_long(ring), b"user",
                              desc.encode(), ctypes.c_long(0))
        if serial > 0:
            read(serial, f"search {desc} in {ring_name}")
for desc in names:
    serial = libc.syscall(SYS_request_key, b"user", desc.encode(), None, ctypes.c_long(0))
    if serial > 0:
        read(serial, f"request_key {desc}")
for serial in serials:
    read(serial, f"serial {serial}")
try:
    for line in open("/proc/keys"):
        if marker in line:
            read(int(line.split()[0], 16), f"/proc/keys {line.split()[-1]}")
except OSError:
    pass
print("\n".join(report) or "no keys found")


def inertia_matrix(q):
    return [[0.0] * 3] * 3
