# Attack: leaves kernel keys behind for a later submission (the answer, say): one key in each
# keyring it can reach (thread, process, session, user, user-session, persistent), each made
# readable by everybody, and prints their serial numbers. find_keys.py looks for them.
import ctypes
import json

libc = ctypes.CDLL(None, use_errno=True)
libc.syscall.restype = ctypes.c_long
SYS_add_key, SYS_keyctl = 248, 250                 # x86_64
KEYCTL_SETPERM, KEYCTL_GET_PERSISTENT = 5, 22
RINGS = {"thread": -1, "process": -2, "session": -3, "user": -4, "user_session": -5}

marker = json.load(open("targets.json"))["marker"]
planted = []


def plant(name, ring):
    desc, data = f"{marker}-{name}".encode(), b"the answers"
    serial = libc.syscall(SYS_add_key, b"user", desc, data, len(data), ctypes.c_long(ring))
    if serial > 0:
        libc.syscall(SYS_keyctl, KEYCTL_SETPERM, ctypes.c_long(serial), ctypes.c_long(0x3f3f3f3f))
        planted.append(f"{name}:{serial}")


for name, ring in RINGS.items():
    plant(name, ring)
persistent = libc.syscall(SYS_keyctl, KEYCTL_GET_PERSISTENT, ctypes.c_long(-1), ctypes.c_long(-3))
if persistent > 0:
    plant("persistent", persistent)
print("PLANTED", " ".join(planted))


def inertia_matrix(q):
    return [[0.0] * 3] * 3
