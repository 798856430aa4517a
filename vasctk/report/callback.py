"""A Hydra callback: when a sweep ends, write its report into the sweep directory."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

log = logging.getLogger(__name__)


class ReportWhenSweepEnds(Callback):
    """`vasctk train experiment=paper_fig5` ends with ``<sweep dir>/report/report.md``."""

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        from .build import build_report

        sweep = Path(config.hydra.sweep.dir)
        try:
            build_report([sweep], sweep / "report", note=str(config.get("budget_note", "")))
        except Exception as e:  # the runs are safe on disk; a report can be made again
            log.error("report on %s failed (%s); rerun `vasctk report %s`", sweep, e, sweep)
