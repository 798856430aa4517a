"""The experiment trackers researchers share runs through, behind TorchRL's logger classes.

``logger=[csv,tensorboard,wandb,mlflow]`` (any subset; ``metrics.parquet`` is written in every
case and is what ``vasctk report`` reads). Each logger writes inside the run directory:

- ``csv``: ``csv/scalars/<phase>/<metric>.csv`` and ``csv/texts/`` (TorchRL's ``CSVLogger``);
- ``tensorboard``: ``tensorboard/events.out.tfevents.*``, with the hyperparameters (HParams
  tab) and the composed config as text;
- ``wandb``: ``wandb/``; offline unless ``WANDB_MODE=online`` is set (``wandb sync`` uploads an
  offline run later), so a run never waits on the network;
- ``mlflow``: a file store in ``mlruns/`` unless ``MLFLOW_TRACKING_URI`` names a server;
  ``mlflow ui --backend-store-uri file://<run>/mlruns`` (full MLflow) shows it.

At start every logger receives the flattened config as hyperparameters (``algo.lr_actor``
…) and the composed config as YAML text, so a run can be told apart from its tracker alone.
"""

from __future__ import annotations

import dataclasses
import logging
import os
from pathlib import Path
from typing import Any

import yaml
from torchrl.record import loggers as tl

log = logging.getLogger(__name__)

ID_FILE = "tracker_ids.yaml"  # W&B run id, so that a resumed run appends to the same W&B run


def flatten(tree: Any, prefix: str = "") -> dict[str, str | int | float | bool]:
    """``{"algo": {"lr_actor": 3e-4}}`` → ``{"algo.lr_actor": 3e-4}``; lists and ``None`` become
    strings, as hyperparameter tables (TensorBoard, MLflow) take scalars only."""
    out: dict[str, str | int | float | bool] = {}
    if isinstance(tree, dict):
        for k, v in tree.items():
            out.update(flatten(v, f"{prefix}{k}."))
        return out
    key = prefix[:-1]
    out[key] = tree if isinstance(tree, (str, int, float, bool)) else str(tree)
    return out


def _import_or_explain(name: str) -> None:
    """tensorboard, wandb and mlflow are optional extras of the same names."""
    try:
        __import__(name)
    except ImportError as e:
        raise RuntimeError(
            f"logger={name} needs the {name} package: pip install 'vasctk[{name}]'"
        ) from e


class Trackers:
    """The chosen loggers of one run; ``log_scalar`` goes to all of them."""

    def __init__(
        self,
        names: list[str],
        run_dir: Path,
        config: dict,
        config_yaml: str,
        project: str = "vasctk",
        resume_at: int | None = None,
    ) -> None:
        self.run_dir = Path(run_dir)
        if resume_at is not None:
            self._drop_csv_rows_after(resume_at)
        self.loggers: dict[str, Any] = {}
        ids = self._read_ids() if resume_at is not None else {}
        name = f"{self.run_dir.parent.name}/{self.run_dir.name}"  # date/time or sweep/job
        for kind in dict.fromkeys(names):  # a name given twice is one logger
            if kind != "csv":
                _import_or_explain(kind)
            try:
                self.loggers[kind] = self._make(kind, name, project, ids.get(kind))
            except Exception as e:  # say which tracker, not a library's stack trace
                self.close()
                raise RuntimeError(f"logger={kind} could not start: {e}") from e
        if "wandb" in self.loggers:
            self._write_ids({"wandb": self.loggers["wandb"].experiment.id})
        flat = flatten(config)
        for kind, lg in self.loggers.items():
            self._log_config(kind, lg, flat, config, config_yaml)
        if self.loggers:
            log.info("loggers: %s (in %s)", ", ".join(self.loggers), self.run_dir)

    def _make(self, kind: str, name: str, project: str, previous_id: str | None) -> Any:
        if kind == "csv":
            return tl.CSVLogger(exp_name="csv", log_dir=str(self.run_dir))
        if kind == "tensorboard":
            return tl.TensorboardLogger(exp_name="tensorboard", log_dir=str(self.run_dir))
        if kind == "wandb":
            online = os.environ.get("WANDB_MODE", "offline") == "online"
            return tl.WandbLogger(
                exp_name=name,
                offline=not online,
                save_dir=str(self.run_dir),
                project=project,
                id=previous_id,
                log_env_packages=False,
                settings={"silent": True, "console": "off"},
            )
        uri = os.environ.get("MLFLOW_TRACKING_URI")
        if not uri:
            # MLflow 3 keeps its file store in "maintenance mode" behind this opt-in; a store
            # inside the run directory needs no server and travels with the run
            os.environ.setdefault("MLFLOW_ALLOW_FILE_STORE", "true")
            uri = (self.run_dir / "mlruns").as_uri()
        return tl.MLFlowLogger(exp_name=project, tracking_uri=uri, tags={"run_dir": name})

    def _log_config(self, kind: str, lg: Any, flat: dict, nested: dict, text: str) -> None:
        if kind == "csv":
            lg.log_hparams(flat)
            lg.experiment.add_text("config", text)
        elif kind == "tensorboard":
            # hparams() summaries written into this run's own event file: SummaryWriter's
            # add_hparams would start a second run in a timestamped subfolder
            from torch.utils.tensorboard.summary import hparams

            for summary in hparams(flat, {}):
                lg.experiment.file_writer.add_summary(summary)
            lg.experiment.add_text("config", f"```yaml\n{text}\n```")
        elif kind == "wandb":
            lg.experiment.config.update(nested, allow_val_change=True)
        else:
            import mlflow

            mlflow.log_params(flat)
            mlflow.log_text(text, "config.yaml")

    def _drop_csv_rows_after(self, step: int) -> None:
        """A resumed run repeats the steps after its checkpoint: their CSV rows would appear
        twice (metrics.parquet sets its own aside, see MetricsWriter)."""
        for f in (self.run_dir / "csv" / "scalars").rglob("*.csv"):
            lines = f.read_text().splitlines()
            kept = [ln for ln in lines if ln and int(float(ln.split(",", 1)[0])) <= step]
            if len(kept) < len(lines):
                f.write_text("".join(f"{ln}\n" for ln in kept))

    def _read_ids(self) -> dict[str, str]:
        f = self.run_dir / ID_FILE
        return (yaml.safe_load(f.read_text()) or {}) if f.is_file() else {}

    def _write_ids(self, ids: dict[str, str]) -> None:
        (self.run_dir / ID_FILE).write_text(yaml.safe_dump(ids))

    def log_scalar(self, name: str, value: float, step: int) -> None:
        for lg in self.loggers.values():
            lg.log_scalar(name, value, step=step)

    def flush(self) -> None:
        if "tensorboard" in self.loggers:
            self.loggers["tensorboard"].experiment.flush()

    def close(self) -> None:
        for kind, lg in self.loggers.items():
            try:
                if kind == "tensorboard":
                    lg.experiment.close()
                elif kind == "wandb":
                    lg.experiment.finish()
                elif kind == "mlflow":
                    import mlflow

                    mlflow.end_run()
            except Exception as e:  # a tracker that fails to close must not lose the run
                log.warning("logger %s did not close cleanly: %s", kind, e)
        self.loggers = {}


def make_trackers(cfg: Any, run_dir: Path, resume_at: int | None = None) -> Trackers | None:
    """The loggers ``cfg.logger`` names (``train.tensorboard=true``, the older switch, adds
    ``tensorboard``); ``None`` when there are none."""
    names = list(cfg.logger) + (["tensorboard"] if cfg.train.tensorboard else [])
    if not names:
        return None
    saved = Path(run_dir) / "config.yaml"  # what the CLI composed, as the user would read it
    if saved.is_file():
        text = saved.read_text()
    else:
        text = yaml.safe_dump(dataclasses.asdict(cfg), sort_keys=False)
    return Trackers(
        names,
        run_dir,
        dataclasses.asdict(cfg),
        text,
        project=cfg.logger_project,
        resume_at=resume_at,
    )
