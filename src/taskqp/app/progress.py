"""The one progress display of the app (runs, the report's and the sweep's jobs): a tqdm bar on
a terminal; elsewhere (CI logs, pipes) the same tqdm line printed whole every 10 % or 30 s, so
that a log holds lines, not carriage returns. Updated at most about a hundred times per task,
so that the control loop never pays for it."""

from __future__ import annotations

import sys
import time

from tqdm import tqdm


class Progress:
    """Progress over ``total`` items: ``update(done)`` with the number done so far, or
    ``step(label)`` for one more."""

    def __init__(self, total: int, what: str, enabled: bool = True, unit: str = "cycle") -> None:
        self.total = max(int(total), 1)
        self.what, self.unit = what, unit
        self._every = max(self.total // 100, 1)
        self._shown = 0
        self._label = ""
        self._t0 = self._last = time.perf_counter()
        self._tenth = -1  # the first item gets a line too
        self.enabled = enabled
        self._bar = None
        if enabled and sys.stderr.isatty():
            self._bar = tqdm(total=total, desc=f"  {what}", unit=unit, file=sys.stderr,
                             leave=True, dynamic_ncols=True, mininterval=0.5)

    def _line(self, done: int) -> None:
        now = time.perf_counter()
        tenth = 10 * done // self.total
        if tenth > self._tenth or now - self._last > 30.0 or done >= self.total:
            self._tenth, self._last = tenth, now
            meter = tqdm.format_meter(done, self.total, now - self._t0, prefix=f"  {self.what}",
                                      unit=self.unit, postfix=self._label or None, ncols=100)
            print(meter, file=sys.stderr, flush=True)

    def update(self, done: int) -> None:
        if not self.enabled or (done - self._shown < self._every and done < self.total):
            return
        if self._bar is not None:
            self._bar.update(done - self._shown)
        else:
            self._line(done)
        self._shown = done

    def step(self, label: str = "") -> None:
        """One more item done (``label``: what it was, shown beside the bar)."""
        self._label = label
        if self._bar is not None and label:
            self._bar.set_postfix_str(label, refresh=False)
        self._every = 1
        self.update(self._shown + 1)

    def close(self, done: int | None = None) -> None:
        if done is not None and done > self._shown:
            self._every = 1
            self.update(done)
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        self.enabled = False
