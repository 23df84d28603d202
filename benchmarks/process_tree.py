"""Peak memory and CPU of a process with its descendants, sampled (for the benchmarks).

The GA's worker processes are started by a fork server, so they are not the measuring
process's children and ``getrusage(RUSAGE_CHILDREN)`` does not count them; psutil sees every
descendant. The measurement scripts of ``bench_planning.py`` and ``run.py`` import this module
(the benchmarks folder is on their ``PYTHONPATH``), whichever ``asgen`` they measure.
"""

from __future__ import annotations

import threading


class TreeSampler:
    """Samples this process and its descendants every ``every`` seconds, in a thread.

    ``peak_rss`` is the largest sum of resident sets seen (bytes, 0 without psutil);
    ``child_cpu()`` the CPU seconds of the descendants, as last seen.
    """

    def __init__(self, every: float = 0.2) -> None:
        self.peak_rss = 0
        self._cpu: dict[int, float] = {}
        self._every = every
        self._done = threading.Event()
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()

    def _sample(self) -> None:
        try:
            import psutil
        except ImportError:
            return
        me = psutil.Process()
        while True:
            rss = 0
            for process in [me, *me.children(recursive=True)]:
                try:
                    rss += process.memory_info().rss
                    if process.pid != me.pid:
                        times = process.cpu_times()
                        self._cpu[process.pid] = times.user + times.system
                except psutil.Error:
                    pass
            self.peak_rss = max(self.peak_rss, rss)
            if self._done.wait(self._every):
                return

    def child_cpu(self) -> float:
        """Return the CPU seconds of the descendants seen so far."""
        return sum(self._cpu.values())

    def stop(self) -> None:
        """Stop sampling (at once: the last sample is at most ``every`` seconds old)."""
        self._done.set()
        self._thread.join()
