"""The X server of renderer ``gl`` (drake_quad.vision.display): a process with no DISPLAY
starts its own Xvfb, renders through RenderEngineGl, exits with its own exit code, and the
server ends with it."""

import os
import subprocess
import sys
import time

_CHILD = """
import os
from pydrake.geometry import SceneGraph
from drake_quad.vision.camera import AddGlRenderer
from drake_quad.vision.display import _server, ensure_display
sg = SceneGraph()
AddGlRenderer(sg, "gl")
assert sg.HasRenderer("gl") and ensure_display() == os.environ["DISPLAY"]
print(os.environ["DISPLAY"], _server[0].pid)
"""


def _ended(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[1].split()[0] == "Z"  # exited, not yet reaped
    except FileNotFoundError:
        return True


def test_a_process_without_display_starts_xvfb_and_it_ends_with_the_process():
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    display, pid = out.stdout.split()
    assert display.startswith(":") and display[1:].isdigit()
    deadline = time.monotonic() + 10.0
    while not _ended(int(pid)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _ended(int(pid)), f"Xvfb {pid} still running after its process exited"


def test_a_set_display_is_left_alone(monkeypatch):
    from drake_quad.vision.display import ensure_display

    monkeypatch.setenv("DISPLAY", ":4242")
    assert ensure_display() == ":4242"
