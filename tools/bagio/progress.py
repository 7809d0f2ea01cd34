"""Progress lines on stderr for long bags: messages/s and ETA, at most one line per interval."""
import sys
import time


class Progress:
    def __init__(self, what, total, interval_s=2.0, stream=sys.stderr, enabled=True):
        self.what = what
        self.total = max(int(total), 0)
        self.interval_s = interval_s
        self.stream = stream
        self.enabled = enabled
        self.start = time.monotonic()
        self.last = self.start
        self.done = 0

    def step(self, n=1):
        self.done += n
        now = time.monotonic()
        if self.enabled and now - self.last >= self.interval_s:
            self.last = now
            self._print(now)

    def _print(self, now):
        elapsed = max(now - self.start, 1e-9)
        rate = self.done / elapsed
        if self.total and rate > 0:
            eta = (self.total - self.done) / rate
            msg = (f"{self.what}: {self.done}/{self.total} messages "
                   f"({100.0 * self.done / self.total:.0f} %), {rate:.1f} msg/s, ETA {eta:.0f} s")
        else:
            msg = f"{self.what}: {self.done} messages, {rate:.1f} msg/s"
        print(msg, file=self.stream, flush=True)

    def finish(self):
        if self.enabled:
            elapsed = max(time.monotonic() - self.start, 1e-9)
            print(f"{self.what}: {self.done} messages in {elapsed:.1f} s "
                  f"({self.done / elapsed:.1f} msg/s)", file=self.stream, flush=True)
        return time.monotonic() - self.start
