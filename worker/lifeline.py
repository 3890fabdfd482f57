"""A child that ends when its parent dies, however the parent dies (kill -9 included).

Linux: prctl(PR_SET_PDEATHSIG) in the child, through ctypes, so the kernel sends the child a signal when the thread
that started it ends. Elsewhere (or if prctl fails) `die_with_parent` answers False and the caller relies on its
own watch (`watch_parent`). A parent that died between the fork and the prctl is caught by comparing the parent pid.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading
import time
from collections.abc import Callable

PR_SET_PDEATHSIG = 1


def die_with_parent(sig: int = signal.SIGTERM, parent_pid: int | None = None) -> bool:
    """Ask the kernel to send `sig` to this process when its parent dies; True when it will. With `parent_pid`
    (the parent's pid before the fork), a parent that is already gone sends `sig` at once."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) != 0:
            return False
    except (OSError, AttributeError):
        return False
    if parent_pid is not None and os.getppid() != parent_pid:
        os.kill(os.getpid(), sig)
    return True


def preexec(sig: int = signal.SIGTERM) -> Callable[[], None]:
    """A `subprocess.Popen(preexec_fn=...)` that makes the child die with the process starting it."""
    parent = os.getpid()

    def run() -> None:
        os.setsid()  # its own session, as start_new_session=True: Ctrl-C reaches the supervisor only
        die_with_parent(sig, parent)

    return run


def watch_parent(
    on_orphaned: Callable[[], None], parent_pid: int, interval_s: float = 1.0
) -> threading.Thread:
    """A daemon thread calling `on_orphaned()` once when this process's parent is no longer `parent_pid` (a
    second line of defence where prctl is not there, or when the signal was handled and ignored)."""

    def run() -> None:
        while os.getppid() == parent_pid:
            time.sleep(interval_s)
        on_orphaned()

    thread = threading.Thread(target=run, name="watch-parent", daemon=True)
    thread.start()
    return thread
