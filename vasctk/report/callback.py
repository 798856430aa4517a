"""A Hydra callback: when a sweep ends, write its report into the sweep directory."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger(__name__)


class ReportWhenSweepEnds(Callback):
    """`vasctk train experiment=paper_fig5` ends with ``<sweep dir>/report/report.md``.

    ``evaluate``: `vasctk eval` overrides to run on every job first (e.g. ``[eval=split]``
    for the thesis protocol: checkpoint selection on val, results on test). ``baselines``:
    scripted policies (``[expert, forward, random]``) evaluated once under the first job's
    config and the same overrides, so on the same episodes, into ``<sweep dir>/baselines/``.
    """

    def __init__(
        self, evaluate: list[str] | None = None, baselines: list[str] | None = None
    ) -> None:
        self.evaluate = list(evaluate or [])
        self.baselines = list(baselines or [])

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from .build import build_report
        from .runs import find_runs

        sweep = Path(config.hydra.sweep.dir)
        runs = find_runs([sweep])[0]
        if self.evaluate:
            from ..evaluation.command import evaluate_run

            for run in runs:
                try:
                    evaluate_run(str(run.path), self.evaluate, progress=False)
                except Exception as e:  # one failed job must not stop the others' results
                    log.error("evaluation of %s failed: %s", run.path, e)
        if self.baselines and runs:
            from ..evaluation.command import evaluate_scripted
            from ..runs.artifacts import load_run_config

            cfg = load_run_config(runs[0].path, self.evaluate)
            for name in self.baselines:
                try:
                    evaluate_scripted(cfg, name, sweep / "baselines" / name, progress=False)
                except Exception as e:  # the learners' results come first
                    log.error("baseline %s failed: %s", name, e)
        try:
            build_report([sweep], sweep / "report", note=str(config.get("budget_note", "")))
        except Exception as e:  # the runs are safe on disk; a report can be made again
            log.error("report on %s failed (%s); rerun `vasctk report %s`", sweep, e, sweep)
