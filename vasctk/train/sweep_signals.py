"""A Hydra callback: a parallel sweep (hydra/launcher=joblib) stops cleanly on a signal.

Signalled, the sweep's parent process used to die alone and leave its loky worker processes
training on. With this callback (conf/config.yaml) the parent passes SIGTERM or Ctrl-C on to
every worker, waits while each saves ``last.pt`` and its metrics, and exits 143 (130 after
Ctrl-C). A job stopped so resumes with ``vasctk train resume=<its run dir>``.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
import time
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger(__name__)


class ForwardSignalsToWorkers(Callback):
    def __init__(self, grace_seconds: float = 300.0) -> None:
        self.grace_seconds = grace_seconds

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        target = str(config.hydra.launcher.get("_target_", ""))
        if "joblib" not in target or threading.current_thread() is not threading.main_thread():
            return
        for signum in (signal.SIGTERM, signal.SIGINT):
            signal.signal(signum, self._forward)

    def _forward(self, signum: int, frame: Any) -> None:
        import psutil

        for s in (signal.SIGTERM, signal.SIGINT):  # a second signal must not cut the saves
            signal.signal(s, signal.SIG_IGN)
        # the resource trackers beside the workers end by themselves once this process has
        workers = [
            w
            for w in psutil.Process().children(recursive=False)
            if not any("resource_tracker" in part for part in _cmdline(w))
        ]
        log.warning(
            "%s: stopping %d sweep worker(s); each saves last.pt (resume with "
            "vasctk train resume=<run dir>)",
            signal.Signals(signum).name,
            len(workers),
        )
        # The first SIGTERM makes a worker's trainer save and return (it ignores more while
        # it saves); the worker then idles, waiting for joblib's next job, and a later one
        # ends it. So signal until every worker has gone.
        deadline = time.monotonic() + self.grace_seconds
        while workers and time.monotonic() < deadline:
            for w in workers:
                with contextlib.suppress(psutil.NoSuchProcess):
                    w.send_signal(signal.SIGTERM)
            _, workers = psutil.wait_procs(workers, timeout=2.0)
        for w in workers:
            log.error("sweep worker %d did not stop in %.0f s: killed", w.pid, self.grace_seconds)
            with contextlib.suppress(psutil.NoSuchProcess):
                w.kill()
        # joblib would now tear its pool down and report each stopped job as a failure
        os._exit(130 if signum == signal.SIGINT else 143)


def _cmdline(process: Any) -> list[str]:
    import psutil

    try:
        return process.cmdline()
    except (psutil.NoSuchProcess, psutil.AccessDenied):
        return []
