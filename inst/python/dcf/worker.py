"""What the simulation's worker process (R/grasp-worker.R) sets up for itself before it
imports the simulation: it dies with the R process that started it.

callr's ``supervise = TRUE`` never reaches processx for an ``r_session``, and a check in the
worker's R event loop would not run while the simulation is busy in C++ (V-HACD holds the
GIL for minutes): the kernel's parent-death signal reaches the worker wherever it is.
"""

import ctypes
import os
import signal
import sys
import threading
import time

PR_SET_PDEATHSIG = 1
# How often the fallback thread (systems without prctl) looks at the parent.
WATCH_INTERVAL = 0.5


def die_with_parent(parent):
    """Have the kernel kill this process (SIGKILL) when its parent ``parent`` (a process id)
    exits, however it exits (SIGKILL included). On Linux that is ``prctl(PR_SET_PDEATHSIG)``;
    elsewhere a daemon thread that looks for the parent every WATCH_INTERVAL seconds (which
    a C call holding the GIL delays). Returns how: ``"pdeathsig"`` or ``"thread"``."""
    parent = int(parent)
    how = "thread"
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
            how = "pdeathsig"
    if how == "thread":
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    # The parent may have died before the signal was asked for: it would never come.
    if os.getppid() != parent:
        os.kill(os.getpid(), signal.SIGKILL)
    return how


def _watch_parent(parent):
    while os.getppid() == parent:
        time.sleep(WATCH_INTERVAL)
    os.kill(os.getpid(), signal.SIGKILL)
