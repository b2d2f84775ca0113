"""Progress of training runs that share a terminal or a log: one line per seed at a time.

SB3's progress bar draws one bar in place, which several processes (seeds in parallel,
Ray workers) would overwrite in turn, and which a log file receives as thousands of
carriage returns. :class:`ProgressLines` prints instead, on stderr, a line like
``[ppo seed 1] 40,960/100,000 steps (41 %), 3,950 steps/s, 15 s left`` each time a
further tenth of the run is done or a half minute has passed, and the held-out
evaluation's result when one comes (:func:`held_out_line`). ``sur-train`` uses SB3's bar
for one seed on a terminal and these lines otherwise (docs/training.md).
"""

from __future__ import annotations

import sys
import time

from stable_baselines3.common.callbacks import BaseCallback

LINE_EVERY_S = 30.0
LINE_EVERY_SHARE = 0.1
#: what starts every line here (:func:`tag`): Ray's driver must not fold such lines of
#: several workers into one ("repeated 10x across cluster"): each seed's count is news
TAG_REGEX = r"\[[\w.-]+ seed \d+\]"


def _duration(seconds: float) -> str:
    seconds = max(0, round(seconds))
    if seconds < 90:
        return f"{seconds} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def tag(algo: str, seed: int) -> str:
    return f"[{algo} seed {seed}]"


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def held_out_line(algo: str, seed: int, timesteps: int, success_rate: float,
                  mean_return: float) -> str:
    return (f"{tag(algo, seed)} held-out evaluation at {timesteps:,} steps: success "
            f"{100 * success_rate:.0f} %, mean return {mean_return:.1f}")


class ProgressLines(BaseCallback):
    """Prints the progress of one run towards ``total_timesteps`` (counted as the model
    counts them: a resumed run starts where its checkpoint was)."""

    def __init__(self, algo: str, seed: int, total_timesteps: int,
                 every_s: float = LINE_EVERY_S, every_share: float = LINE_EVERY_SHARE):
        super().__init__()
        self.label = tag(algo, seed)
        self.total = int(total_timesteps)
        self.every_s, self.every_steps = every_s, max(1, int(every_share * total_timesteps))

    def _on_training_start(self) -> None:
        self._t0 = self._last_t = time.monotonic()
        self._steps0 = self._last_steps = self.num_timesteps
        say(f"{self.label} training: {self._steps0:,}/{self.total:,} steps")

    def _line(self) -> None:
        now = time.monotonic()
        done = self.num_timesteps
        rate = (done - self._steps0) / max(now - self._t0, 1e-9)
        left = (self.total - done) / rate if rate > 0 else float("inf")
        eta = _duration(left) + " left" if left != float("inf") else "time left unknown"
        share = 100 * min(done / self.total, 1.0)
        say(f"{self.label} {done:,}/{self.total:,} steps ({share:.0f} %), {rate:,.0f} "
            f"steps/s, {eta}")
        self._last_t, self._last_steps = now, done

    def _on_step(self) -> bool:
        if (self.num_timesteps - self._last_steps >= self.every_steps
                or time.monotonic() - self._last_t >= self.every_s):
            self._line()
        return True

    def _on_training_end(self) -> None:
        if self.num_timesteps != self._last_steps:
            self._line()
