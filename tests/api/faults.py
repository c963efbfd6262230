"""Controllers that inject faults into sweeps, for tests/api/test_sweep_store.py.

They live in a module of their own so that the workers of the "processes" and "dask" backends
can import them (the tests put this folder on PYTHONPATH). Each is a :class:`StatefulPd`: a PD
with an integral term, a state that would differ if two runs shared one object. A
:class:`Fault` acts when it is reset for a run whose ``duration`` equals its ``trigger`` (the
tests sweep a grid over ``duration``), once if it has a ``marker`` file (created with O_EXCL:
the first run that creates it acts, every later run proceeds), else every time.
"""

from __future__ import annotations

import faulthandler
import os
import signal
import subprocess
import time

import numpy as np

import auvfunnel as af


class StatefulPd(af.Controller):
    """PD + integral action: ``tau = -kp e - kd de/dt - ki int(e)``, its state reset per run.
    With ``log`` it appends ``duration`` to that file when a run starts (which cases began)."""

    def __init__(self, kp=100.0, kd=300.0, ki=20.0, log=None):
        super().__init__()
        self.kp, self.kd, self.ki, self.log = kp, kd, ki, log

    def name(self):
        return "stateful_pd"

    def reset(self, scenario):
        self.previous = None
        self.integral = np.zeros(6)
        if self.log:
            with open(self.log, "a") as handle:
                handle.write(f"{scenario.duration!r}\n")

    def update(self, t, m):
        e = np.asarray(m.q) - np.asarray(m.q_desired)
        rate = np.zeros(6) if self.previous is None else (e - self.previous) / m.period
        self.previous = e
        self.integral = self.integral + e * m.period
        return -self.kp * e - self.kd * rate - self.ki * self.integral


class Fault(StatefulPd):
    """A :class:`StatefulPd` that does ``action`` when a run of duration ``trigger`` starts
    (or, given lists, ``action[i]`` for ``trigger[i]``):
    ``"sigkill"`` (SIGKILL to its own process), ``"sigint_driver"`` (SIGINT to the process that
    started the sweep: environment variable ``SWEEP_DRIVER_PID``), ``"exit"`` (``os._exit(3)``), ``"abort"`` (``abort()``),
    ``"fill_disk"`` (fills the file system of ``target`` with one file), ``"read_only"``
    (remounts ``target`` read-only)."""

    def __init__(self, action, trigger, marker=None, target=None, **gains):
        super().__init__(**gains)
        self.action, self.trigger, self.marker, self.target = action, trigger, marker, target

    def _first(self):
        if self.marker is None:
            return True
        try:
            os.close(os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        except FileExistsError:
            return False
        return True

    def reset(self, scenario):
        super().reset(scenario)
        triggers = self.trigger if isinstance(self.trigger, (list, tuple)) else [self.trigger]
        actions = self.action if isinstance(self.action, (list, tuple)) else [self.action]
        for trigger, action in zip(triggers, actions * len(triggers)):
            if scenario.duration == trigger and self._first():
                self._act(action)

    def _act(self, action):
        if action == "sigkill":
            os.kill(os.getpid(), signal.SIGKILL)
        elif action == "sigint_driver":
            os.kill(int(os.environ["SWEEP_DRIVER_PID"]), signal.SIGINT)
        elif action == "exit":
            os._exit(3)
        elif action == "abort":
            faulthandler.disable()  # the abort is the point: no traceback dump in the log
            os.abort()
        elif action == "fill_disk":
            try:
                with open(os.path.join(self.target, "filler"), "wb") as handle:
                    while True:
                        handle.write(b"\0" * 65536)
                        handle.flush()
            except OSError:
                pass  # the file system is full
        elif action == "read_only":
            for _ in range(100):  # busy while the driver writes a fragment there: retry
                if subprocess.run(["mount", "-o", "remount,ro", self.target]).returncode == 0:
                    break
                time.sleep(0.02)
            else:
                raise RuntimeError(f"could not remount {self.target} read-only")
        else:
            raise ValueError(f"unknown action {action!r}")
