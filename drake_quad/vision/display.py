"""An X display for RenderEngineGl: Drake 1.51.1's GL engine opens its context through GLX,
so it needs an X server even off screen (RenderEngineVtk uses EGL and needs none).

:func:`ensure_display` leaves a set ``DISPLAY`` alone; without one it starts a virtual
framebuffer server (``Xvfb``, Debian package ``xvfb``) for this process and points
``DISPLAY`` at it (child processes inherit it). One server serves every GL engine of the
process. The server ends by itself once its last client has gone (``-terminate``: the
process's GL contexts close as the interpreter exits, after which the exit code is the
interpreter's; stopping the server from an exit hook instead would pull the display from
under those contexts, and Xlib then exits the process with status 1), and with this
process if it dies first (Linux ``PR_SET_PDEATHSIG``; it tracks the thread that started
the server, so call this from the main thread).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

# The Xvfb this process started, its handle kept for the life of the process (empty:
# none started, or DISPLAY was already set).
_server: list = []


def _die_with_parent() -> None:
    """In the Xvfb child before exec: SIGTERM when this process dies, even by SIGKILL
    (Linux prctl PR_SET_PDEATHSIG; elsewhere ``-terminate`` alone ends it)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    ctypes.CDLL(None).prctl(1, int(signal.SIGTERM))  # 1 = PR_SET_PDEATHSIG


def ensure_display(*, timeout: float = 10.0) -> str:
    """The X display RenderEngineGl will use: ``DISPLAY`` if set, else a new Xvfb of
    this process (1024 x 768 x 24, no TCP; the first free display number, chosen by the
    server). Returns the display name (e.g. ``":1"``). RuntimeError if Xvfb is missing or
    does not start within ``timeout`` [s]."""
    if os.environ.get("DISPLAY"):
        return os.environ["DISPLAY"]
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        raise RuntimeError("renderer 'gl' needs an X server: DISPLAY is not set and Xvfb "
                           "is not installed (Debian package xvfb: make deb)")
    read_fd, write_fd = os.pipe()
    try:
        proc = subprocess.Popen(
            [xvfb, "-displayfd", str(write_fd), "-screen", "0", "1024x768x24",
             "-nolisten", "tcp", "-terminate"],
            pass_fds=(write_fd,), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, preexec_fn=_die_with_parent)
    finally:
        os.close(write_fd)
    try:
        number = _read_display_number(read_fd, proc, timeout)
    finally:
        os.close(read_fd)
    _server.append(proc)
    os.environ["DISPLAY"] = f":{number}"
    return os.environ["DISPLAY"]


def _read_display_number(fd: int, proc, timeout: float) -> int:
    """The display number Xvfb writes on ``fd`` once it accepts clients."""
    import select

    text = b""
    while not text.endswith(b"\n"):
        ready, _, _ = select.select([fd], [], [], timeout)
        chunk = os.read(fd, 64) if ready else b""
        if not chunk:
            proc.kill()
            proc.wait()
            raise RuntimeError(f"Xvfb did not start within {timeout:g} s (exit code "
                               f"{proc.returncode})")
        text += chunk
    return int(text.strip())


__all__ = ["ensure_display"]
