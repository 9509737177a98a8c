"""Progress lines on stderr for long work (never on stdout), naming their stage.

``Progress("demo")`` prints ``qmm: demo k/n (t s) note``; a solver that runs
several stages asks ``progress.stage("joint")`` for a callback whose lines read
``qmm: demo, stage joint: iteration k/n (t s) note`` (``numeric.flexion`` does
so for its LM stages: positions, derivatives, joint, isometry).  ``quiet=True``
(``-q`` on every command) silences all of them.
"""
from __future__ import annotations

import sys
import time

__all__ = ["Progress"]

EVERY = 0.5    # seconds between two progress lines of one stage


class Progress:
    """Prints ``qmm: <label> k/n (t s)`` on stderr at most every ``every`` seconds.

    Use as a callback: ``p = Progress('certify'); p(k, n, 'note')``;
    ``p.stage('joint')`` is the callback of one named stage (its first and last
    calls always print, so every stage shows up once it starts).
    """

    def __init__(self, label: str, every: float = EVERY, quiet: bool = False, stream=None,
                 unit: str = "", _t0=None):
        self.label = label
        self.every = every
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.unit = unit
        self.t0 = time.perf_counter() if _t0 is None else _t0
        self._last = -1e9
        self._started = False

    def __call__(self, k: int, n: int, note: str = "") -> None:
        if self.quiet:
            return
        now = time.perf_counter()
        if self._started and k < n and now - self._last < self.every:
            return
        self._started = True
        self._last = now
        extra = f" {note}" if note else ""
        print(f"qmm: {self.label} {self.unit}{k}/{n} ({now - self.t0:.1f} s){extra}", file=self.stream, flush=True)

    def stage(self, name: str) -> "Progress":
        """A callback for the stage ``name`` of this work (same clock, same stream)."""
        return Progress(f"{self.label}, stage {name}:", every=self.every, quiet=self.quiet, stream=self.stream,
                        unit="iteration ", _t0=self.t0)

    def say(self, text: str) -> None:
        if not self.quiet:
            print(f"qmm: {text}", file=self.stream, flush=True)
