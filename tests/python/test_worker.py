"""The simulation worker's own set-up (dcf.worker): it dies with the process that started it."""

import os
import signal
import subprocess
import sys
import time

import pytest

PYTHON_PATH = os.path.join(os.path.dirname(__file__), "..", "..", "inst", "python")

# A parent that starts a child which asks to die with it and then sleeps (busy or not, the
# kernel's signal reaches it), prints the child's pid and waits.
PARENT = """
import subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", '''
import os, sys, time
sys.path.insert(0, %r)
from dcf import worker
worker.die_with_parent(os.getppid())
print("ready", flush=True)
time.sleep(60)
'''], stdout=subprocess.PIPE, text=True)
assert child.stdout.readline().strip() == "ready"
print(child.pid, flush=True)
time.sleep(60)
"""


def running(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().split(") ")[1][0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_the_worker_dies_with_its_parent(how):
    parent = subprocess.Popen([sys.executable, "-c", PARENT % os.path.abspath(PYTHON_PATH)],
                              stdout=subprocess.PIPE, text=True)
    try:
        child = int(parent.stdout.readline())
        assert running(child)
        parent.send_signal(how)
        parent.wait(10)
        deadline = time.time() + 5
        while running(child) and time.time() < deadline:
            time.sleep(0.05)
        assert not running(child)
    finally:
        parent.kill()


def test_a_parent_gone_already_kills_at_once():
    # Asked for a parent it no longer has (it died before the signal was set up).
    code = ("import sys; sys.path.insert(0, %r); from dcf import worker; "
            "worker.die_with_parent(1 if __import__('os').getppid() != 1 else 2); "
            "print('survived')" % os.path.abspath(PYTHON_PATH))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=30)
    assert out.returncode == -signal.SIGKILL
    assert "survived" not in out.stdout


def test_linux_uses_the_kernels_signal():
    if not sys.platform.startswith("linux"):
        pytest.skip("prctl is Linux's")
    code = ("import os, sys; sys.path.insert(0, %r); from dcf import worker; "
            "print(worker.die_with_parent(os.getppid()))" % os.path.abspath(PYTHON_PATH))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=30)
    assert out.stdout.strip() == "pdeathsig"
