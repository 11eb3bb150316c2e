"""Tasks for the campaign pool's fault tests: importable by the worker
processes (standard library only, so a worker starts them at once)."""

import os
import time


def square_slowly(payload: dict) -> dict:
    """index^2 after ``sleep`` seconds, with the worker's process id."""
    time.sleep(payload.get("sleep", 0.0))
    return {"index": payload["index"], "value": payload["index"] ** 2,
            "pid": os.getpid()}


def die_on(payload: dict) -> dict:
    """Kills its own worker process when ``payload["die"]`` is true (as a
    segfault or the operating system's OOM killer would)."""
    if payload.get("die"):
        os._exit(70)
    return square_slowly(payload)
