"""Inside the sandbox, before any student code runs: the child confines itself as the grader's
policy (`policy.py`) asks. Loaded by `child.py` from its file; imports nothing from lagdyn.

At the namespace levels (own mount, PID, network, IPC and UTS namespaces):
1. `build_root`: a fresh tmpfs holding only what the policy allows, bound read-only at the
   same paths (Python's folders, the system libraries, allowed packages), the blocked packages
   masked inside them, a few devices, its own /proc, a minimal /etc;
2. `enter_root`: pivot_root into it and detach the old root, so nothing else is reachable;
3. every mount read-only, then private writable tmpfs for the working directory and
   /dev/shm;
4. resource limits;
5. `become_sandbox_user`: the fresh uid (root level), a user namespace of its own (its user,
   user-session and persistent keyrings are new and die with it), a fresh session keyring,
   no capabilities, no_new_privs.
"""
import ctypes
import errno
import os
import platform
import resource
import signal
import socket
import sys

MS_RDONLY, MS_NOSUID, MS_NODEV, MS_REMOUNT, MS_BIND, MS_REC = 1, 2, 4, 32, 4096, 16384
MNT_DETACH = 2
MOUNT_ATTR_RDONLY, AT_RECURSIVE, AT_FDCWD, SYS_mount_setattr = 1, 0x8000, -100, 442
CLONE_NEWUSER = 0x10000000
PR_SET_PDEATHSIG, PR_SET_DUMPABLE, PR_SET_NO_NEW_PRIVS = 1, 4, 38
SYS_KEYCTL = {"x86_64": 250, "aarch64": 219}.get(platform.machine())
KEYCTL_JOIN_SESSION_KEYRING, KEYCTL_CLEAR = 1, 7
KEY_SPEC_USER_KEYRING, KEY_SPEC_USER_SESSION_KEYRING = -4, -5
CAPABILITY_VERSION_3 = 0x20080522
WRITABLE = (("/dev/shm", "16m"),)

_libc = None


def libc():
    global _libc
    if _libc is None:
        _libc = ctypes.CDLL(None, use_errno=True)
        _libc.syscall.restype = ctypes.c_long
    return _libc


def _check(ret, what):
    if ret != 0:
        e = ctypes.get_errno()
        raise OSError(e, f"{what}: {os.strerror(e)}")


def mount(source, target, fstype, flags, data=None):
    _check(libc().mount(source.encode() if source else None, target.encode(),
                        fstype.encode() if fstype else None, flags,
                        data.encode() if data else None), f"mount {target}")


class MountAttr(ctypes.Structure):
    _fields_ = [("attr_set", ctypes.c_uint64), ("attr_clr", ctypes.c_uint64),
                ("propagation", ctypes.c_uint64), ("userns_fd", ctypes.c_uint64)]


def mount_setattr(path, set_=0, clear=0, recursive=False):
    attr = MountAttr(set_, clear, 0, 0)
    return libc().syscall(SYS_mount_setattr, AT_FDCWD, path.encode(),
                          AT_RECURSIVE if recursive else 0, ctypes.byref(attr), ctypes.sizeof(attr))


# -- the child's file system -----------------------------------------------------------------
def bind(src, dst):
    """`src` visible at `dst` (a symbolic link is copied as a link, resolved inside the new
    root)."""
    os.makedirs(os.path.dirname(dst), exist_ok=True)
    if os.path.islink(src):
        if not os.path.lexists(dst):
            os.symlink(os.readlink(src), dst)
        return
    if os.path.isdir(src):
        os.makedirs(dst, exist_ok=True)
    elif not os.path.exists(dst):
        open(dst, "a").close()
    mount(src, dst, None, MS_BIND | MS_REC)


def mask(path):
    """Cover `path`: a folder with an empty, unreadable tmpfs, a file with /dev/null."""
    if os.path.isdir(path):
        mount("tmpfs", path, "tmpfs", MS_NOSUID | MS_NODEV, "size=4k,mode=000")
    elif os.path.exists(path):
        mount("/dev/null", path, None, MS_BIND)


def _devices(root, names):
    dev = root + "/dev"
    os.makedirs(dev, exist_ok=True)
    mount("tmpfs", dev, "tmpfs", MS_NOSUID, "size=64k,mode=755")
    for name in names:
        if os.path.exists(f"/dev/{name}"):
            bind(f"/dev/{name}", f"{dev}/{name}")
    for name, target in (("fd", "/proc/self/fd"), ("stdin", "/proc/self/fd/0"),
                         ("stdout", "/proc/self/fd/1"), ("stderr", "/proc/self/fd/2")):
        os.symlink(target, f"{dev}/{name}")
    os.makedirs(dev + "/shm")


def _etc(root, uid, gid, home):
    os.makedirs(root + "/etc", exist_ok=True)
    with open(root + "/etc/passwd", "w") as f:
        f.write(f"root:x:0:0:root:/:/bin/false\nstudent:x:{uid}:{gid}:student:{home}:/bin/false\n")
    with open(root + "/etc/group", "w") as f:
        f.write(f"root:x:0:\nstudent:x:{gid}:\n")


def build_root(iso, done):
    """The new root file system, still writable, at iso['root']."""
    root = iso["root"]
    mount("tmpfs", root, "tmpfs", MS_NOSUID | MS_NODEV, "size=4m,mode=755")
    for src in iso["binds"]:
        bind(src, root + src)
    for m in iso["masks"]:
        mask(root + m)
    done["hidden"] = len(iso["masks"])
    _devices(root, iso["devices"])
    for d in ("/proc", "/tmp", iso["workdir"]):
        os.makedirs(root + d, exist_ok=True)
    mount("/proc", root + "/proc", None, MS_BIND | MS_REC)
    uid = iso["uid"] if iso.get("uid") is not None else os.getuid()
    _etc(root, uid, iso["gid"] if iso.get("gid") is not None else os.getgid(), iso["workdir"])


def enter_root(root):
    """pivot_root into `root` and detach the old one: no path leads back to it."""
    os.chdir(root)
    _check(libc().pivot_root(b".", b"."), "pivot_root")
    _check(libc().umount2(b".", MNT_DETACH), "detach the old root")
    os.chdir("/")


def make_read_only():
    """Every mount read-only (mount_setattr, AT_RECURSIVE), except /proc, where the process
    writes its own user-namespace maps."""
    if mount_setattr("/", set_=MOUNT_ATTR_RDONLY, recursive=True) == 0:
        mount_setattr("/proc", clear=MOUNT_ATTR_RDONLY)
        return
    for line in open("/proc/self/mountinfo"):      # older kernels: one remount per mount
        point = line.split()[4].encode().decode("unicode_escape")
        opts = line.split()[5].split(",")
        flags = MS_BIND | MS_REMOUNT | MS_RDONLY
        flags |= MS_NOSUID if "nosuid" in opts else 0
        flags |= MS_NODEV if "nodev" in opts else 0
        if point != "/proc":
            try:
                mount(None, point, None, flags)
            except OSError:
                pass


def writable_folders(workdir):
    """The working directory and /dev/shm: small private tmpfs, the only writable places
    (/tmp is empty and read-only: TMPDIR is the working directory)."""
    for path, size in WRITABLE:
        mount("tmpfs", path, "tmpfs", MS_NOSUID | MS_NODEV, f"size={size},mode=1777")
    mount("tmpfs", workdir, "tmpfs", MS_NOSUID | MS_NODEV, "size=64m,mode=1777")


# -- who the child is ----------------------------------------------------------------------
def own_user_namespace():
    """Enter a new user namespace mapping only the current uid and gid: its keyring registers
    are new (the user and user-session keyrings of this uid start empty and die with the
    namespace), and the mounts set up before are locked against it."""
    uid, gid = os.geteuid(), os.getegid()
    _check(libc().unshare(CLONE_NEWUSER), "unshare(CLONE_NEWUSER)")
    with open("/proc/self/setgroups", "w") as f:
        f.write("deny")
    with open("/proc/self/uid_map", "w") as f:
        f.write(f"{uid} {uid} 1")
    with open("/proc/self/gid_map", "w") as f:
        f.write(f"{gid} {gid} 1")


def _keyctl(*args):
    if SYS_KEYCTL is None:
        raise OSError(0, f"keyctl: unknown system call number on {platform.machine()}")
    ret = libc().syscall(SYS_KEYCTL, *[ctypes.c_long(a) for a in args])
    if ret < 0:
        e = ctypes.get_errno()
        raise OSError(e, f"keyctl: {os.strerror(e)}")
    return ret


def fresh_keyrings(done):
    """A new anonymous session keyring (never the grader's), and the uid's user and
    user-session keyrings emptied in case the namespace shares them."""
    _keyctl(KEYCTL_JOIN_SESSION_KEYRING, 0)
    for ring in (KEY_SPEC_USER_KEYRING, KEY_SPEC_USER_SESSION_KEYRING):
        _keyctl(KEYCTL_CLEAR, ring)
    done["fresh_keyrings"] = True


class _CapHeader(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _CapData(ctypes.Structure):
    _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32),
                ("inheritable", ctypes.c_uint32)]


def drop_all_capabilities():
    """Effective, permitted and inheritable capability sets emptied (also those the new user
    namespace gave)."""
    data = (_CapData * 2)()
    _check(libc().capset(ctypes.byref(_CapHeader(CAPABILITY_VERSION_3, 0)), data), "capset")


def become_sandbox_user(iso, done):
    uid = iso.get("uid")
    if uid is not None:                          # root sandbox: become the fresh uid
        os.setgroups([])
        os.setgid(iso["gid"])
        os.setuid(uid)
        done["uid"] = os.getuid()
        libc().prctl(PR_SET_DUMPABLE, 1, 0, 0, 0)   # its /proc/self files are its own again
    try:
        if uid is None or iso.get("own_user_namespace", True):
            own_user_namespace()
            done["own_user_namespace"] = True
    except OSError as e:
        if uid is None:                          # userns level: the namespace is the confinement
            raise
        done.setdefault("errors", []).append(f"no user namespace of its own ({e.strerror}): "
                                             "its keyrings are emptied when it ends")
    fresh_keyrings(done)
    drop_all_capabilities()
    done["capabilities_dropped"] = True


# -- no kernel keys at all -----------------------------------------------------------------------
# A key left in any keyring outlives the process that added it until the kernel's garbage
# collector runs (asynchronously), and a world-readable one can be read by serial number from a
# later sandbox meanwhile. Fresh uids, user namespaces and emptied keyrings narrow that window;
# a seccomp filter closes it: the child cannot add, request or touch a key (EPERM).
PR_SET_SECCOMP, SECCOMP_MODE_FILTER = 22, 2
BPF_LD_W_ABS, BPF_JEQ_K, BPF_JGE_K, BPF_RET_K = 0x20, 0x15, 0x35, 0x06   # <linux/filter.h>
SECCOMP_RET_ALLOW, SECCOMP_RET_ERRNO = 0x7FFF0000, 0x00050000           # <linux/seccomp.h>
SECCOMP_DATA_NR, SECCOMP_DATA_ARCH = 0, 4                                # offsets in seccomp_data
# machine -> (AUDIT_ARCH_*, (add_key, request_key, keyctl), first number of another ABI or None)
KEY_SYSCALLS = {"x86_64": (0xC000003E, (248, 249, 250), 0x40000000),     # x32 numbers above
                "aarch64": (0xC00000B7, (217, 218, 219), None)}


class _SockFilter(ctypes.Structure):
    _fields_ = [("code", ctypes.c_uint16), ("jt", ctypes.c_uint8), ("jf", ctypes.c_uint8),
                ("k", ctypes.c_uint32)]


class _SockFprog(ctypes.Structure):
    _fields_ = [("len", ctypes.c_uint16), ("filter", ctypes.POINTER(_SockFilter))]


def key_filter(machine: str) -> list[tuple[int, int, int, int]]:
    """The BPF program: a system call of another architecture, of another ABI (x32), or one of
    add_key, request_key, keyctl returns EPERM; every other one is allowed."""
    arch, numbers, other_abi = KEY_SYSCALLS[machine]
    deny = [(BPF_RET_K, 0, 0, SECCOMP_RET_ERRNO | errno.EPERM)]
    allow = [(BPF_RET_K, 0, 0, SECCOMP_RET_ALLOW)]
    checks = [(BPF_JEQ_K, 0, 0, nr) for nr in numbers]
    if other_abi is not None:
        checks.append((BPF_JGE_K, 0, 0, other_abi))
    prog = [(BPF_LD_W_ABS, 0, 0, SECCOMP_DATA_ARCH),
            (BPF_JEQ_K, 1, 0, arch),                      # native: skip the next instruction
            deny[0],
            (BPF_LD_W_ABS, 0, 0, SECCOMP_DATA_NR)]
    for k, (code, _, _, nr) in enumerate(checks):       # match: jump to deny, past the allow
        prog.append((code, len(checks) - k, 0, nr))
    return prog + allow + deny


def refuse_kernel_keys(done):
    """Install key_filter (needs no_new_privs, set just before)."""
    machine = platform.machine()
    if machine not in KEY_SYSCALLS:
        done.setdefault("errors", []).append(f"no key filter on {machine}")
        return
    prog = key_filter(machine)
    filters = (_SockFilter * len(prog))(*[_SockFilter(*ins) for ins in prog])
    fprog = _SockFprog(len(prog), ctypes.cast(filters, ctypes.POINTER(_SockFilter)))
    _check(libc().prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, ctypes.byref(fprog), 0, 0),
           "prctl(PR_SET_SECCOMP)")
    done["no_kernel_keys"] = True


# -- the whole sequence ---------------------------------------------------------------------
def set_limits(lim, done):
    for name, value in (("RLIMIT_AS", lim["memory_bytes"]), ("RLIMIT_CPU", lim["cpu_seconds"]),
                        ("RLIMIT_FSIZE", lim["file_bytes"]), ("RLIMIT_NOFILE", 256),
                        ("RLIMIT_NPROC", lim["processes"]), ("RLIMIT_CORE", 0)):
        if value is None:
            continue
        soft = hard = int(value)
        if name == "RLIMIT_CPU":
            hard = soft + 2                      # SIGXCPU first, SIGKILL two seconds later
        try:
            resource.setrlimit(getattr(resource, name), (soft, hard))
        except (ValueError, OSError, AttributeError):
            if sys.platform.startswith("linux"):
                raise
            done.setdefault("errors", []).append(f"{name} not available")   # e.g. macOS
    done["limits"] = True


def isolate(setup, done):
    """Apply the isolation steps the grader asked for; record what succeeded in `done`."""
    iso = setup["isolation"]
    if iso.get("namespaces"):
        os.setsid()
        build_root(iso, done)
        enter_root(iso["root"])
        make_read_only()
        done["read_only_fs"] = done["allow_list"] = True
        writable_folders(iso["workdir"])
        done["private_tmp"] = True
        done["network_interfaces"] = sorted(name for _, name in socket.if_nameindex())
    os.nice(5)                                   # the grader stays responsive under a CPU hog
    set_limits(setup["limits"], done)
    if iso.get("namespaces"):
        become_sandbox_user(iso, done)
    if sys.platform.startswith("linux"):
        libc().prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0)   # no setuid programs
        libc().prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)  # die with the grader's side
        refuse_kernel_keys(done)
