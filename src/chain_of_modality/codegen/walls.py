"""The sandbox child's walls below Python: what the kernel enforces whatever the program reaches.

Each wall guards against something the allow-list and the budgets cannot see:

- ``die_with_parent``: ``PR_SET_PDEATHSIG`` kills the child the moment ``com`` dies (SIGTERM,
  SIGKILL, a caller's time-out), so no sandbox outlives its parent;
- ``limit_resources``: ``RLIMIT_AS`` (memory), ``RLIMIT_CPU`` (a hard cap on all CPU, the compute
  budget's backstop), ``RLIMIT_NOFILE``, ``RLIMIT_CORE`` 0 (a killed child writes no core file);
- ``quiet_stdout``: the child's stdout is its stderr, so nothing it writes reaches the stdout a
  tool reads ``--json`` from;
- ``install_syscall_filter``: ``no_new_privs`` and a seccomp filter (libseccomp through
  ``pyseccomp``) on every thread: starting a program (``execve``) or a process (``fork``, ``clone``
  without ``CLONE_THREAD``) kills the child with SIGSYS; a socket, opening a file for writing or
  changing the file system fails with a permission error (libraries that probe get an error,
  not a dead process). Loaded after MuJoCo and the scene are built, which need none of it.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import math
import os
import resource
import signal

_PR_SET_PDEATHSIG = 1
_PR_SET_NO_NEW_PRIVS = 38
_CLONE_THREAD = 0x00010000
_OPEN_FILES = 256  # plenty for a MuJoCo scene, its meshes, EGL devices and a video writer
_CPU_MARGIN = 10  # [s] of the hard CPU cap beyond wall-clock time on every core
_PROCESS_CALLS = ("execve", "execveat", "fork", "vfork", "ptrace", "process_vm_readv", "process_vm_writev")
_FILE_CHANGES = (
    "creat",
    "truncate",
    "unlink",
    "unlinkat",
    "rename",
    "renameat",
    "renameat2",
    "mkdir",
    "mkdirat",
    "rmdir",
    "link",
    "linkat",
    "symlink",
    "symlinkat",
    "chmod",
    "fchmodat",
    "chown",
    "lchown",
    "fchownat",
    "mknod",
    "mknodat",
)
_WRITE_FLAGS = (
    (os.O_ACCMODE, os.O_WRONLY),
    (os.O_ACCMODE, os.O_RDWR),
    (os.O_CREAT, os.O_CREAT),
    (os.O_TRUNC, os.O_TRUNC),
)


def _prctl(option: int, value: int) -> None:
    libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
    if libc.prctl(option, ctypes.c_ulong(value), 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), f"prctl({option}) failed")


def die_with_parent(parent: int) -> None:
    """SIGKILL this process when its parent dies; exit now if it is already gone."""
    _prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def cpu_cap(wall_seconds: float) -> int:
    """The hard ``RLIMIT_CPU`` [s]: all cores busy for the whole wall-clock limit, plus a margin."""
    return math.ceil(wall_seconds * (os.cpu_count() or 1)) + _CPU_MARGIN


def limit_resources(memory_bytes: int, wall_seconds: float) -> None:
    """Address space, a hard CPU cap (the compute budget moves its soft limit), open files, no cores.

    ``RLIMIT_FSIZE`` is left alone: a skill factory may write a video of any length, and a
    file-size limit would kill the child mid-write with SIGXFSZ.
    """
    for kind, soft in (
        (resource.RLIMIT_AS, memory_bytes),
        (resource.RLIMIT_CPU, cpu_cap(wall_seconds)),
        (resource.RLIMIT_NOFILE, _OPEN_FILES),
        (resource.RLIMIT_CORE, 0),
    ):
        current, hard = resource.getrlimit(kind)
        if current != resource.RLIM_INFINITY:
            soft = min(soft, current)
        if kind in (resource.RLIMIT_CPU, resource.RLIMIT_CORE):
            hard = soft  # lowered for good: the program's process can never raise them again
        resource.setrlimit(kind, (soft, hard))


def set_cpu_alarm(seconds_from_now: float) -> None:
    """Move ``RLIMIT_CPU``'s soft limit to this much more CPU time, within the hard cap."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    _, hard = resource.getrlimit(resource.RLIMIT_CPU)
    soft = math.ceil(usage.ru_utime + usage.ru_stime + seconds_from_now)
    resource.setrlimit(
        resource.RLIMIT_CPU, (soft if hard == resource.RLIM_INFINITY else min(soft, hard), hard)
    )


def quiet_stdout() -> None:
    """Point file descriptor 1 at stderr: the parent's stdout carries only the parent's lines."""
    os.dup2(2, 1)


def install_syscall_filter(network: bool, writes: bool) -> str:
    """``no_new_privs`` and the seccomp filter on every thread; returns the wall now up.

    Args:
        network: leave sockets allowed (``--find-vlm``'s model is asked from the child).
        writes: leave file writes allowed (a video, a reply cache written from the child).

    Returns:
        ``"seccomp"``, or ``"no_new_privs"`` when libseccomp cannot be loaded here (then the
        rlimits and ``no_new_privs`` are the walls below Python).
    """
    _prctl(_PR_SET_NO_NEW_PRIVS, 1)
    try:
        import pyseccomp
    except (ImportError, RuntimeError, OSError):  # pyseccomp raises RuntimeError without libseccomp
        return "no_new_privs"
    rules = pyseccomp.SyscallFilter(pyseccomp.ALLOW)
    rules.set_attr(pyseccomp.Attr.CTL_TSYNC, 1)  # every thread, MuJoCo's and the renderer's too
    for name in _PROCESS_CALLS:
        rules.add_rule(pyseccomp.KILL_PROCESS, name)
    rules.add_rule(pyseccomp.KILL_PROCESS, "clone", pyseccomp.Arg(0, pyseccomp.MASKED_EQ, _CLONE_THREAD, 0))
    rules.add_rule(
        pyseccomp.ERRNO(errno.ENOSYS), "clone3"
    )  # flags behind a pointer: glibc falls back to clone
    if not network:
        rules.add_rule(pyseccomp.ERRNO(errno.EPERM), "socket")
    if not writes:
        rules.add_rule(pyseccomp.ERRNO(errno.ENOSYS), "openat2")  # its flags are behind a pointer too
        for name, flags in (("open", 1), ("openat", 2)):
            for mask, value in _WRITE_FLAGS:
                rules.add_rule(
                    pyseccomp.ERRNO(errno.EACCES),
                    name,
                    pyseccomp.Arg(flags, pyseccomp.MASKED_EQ, mask, value),
                )
        for name in _FILE_CHANGES:
            rules.add_rule(pyseccomp.ERRNO(errno.EACCES), name)
    rules.load()
    return "seccomp"


def clear_environment() -> None:
    """Drop every environment variable (keys included) once the factory has read what it needs."""
    os.environ.clear()  # unsetenv for each, so the C library's environ is empty too
