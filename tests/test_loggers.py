"""`logger=[csv,tensorboard,wandb,mlflow]`: a real training writes every metric row, the
hyperparameters and the composed config into each tracker (W&B offline, MLflow file store),
and a resumed run goes on in the same W&B run."""

import json
import struct

import pandas as pd
import pytest
import yaml

from vasctk.train.loggers import Trackers, flatten

from .conftest import vasctk

TINY = [
    "experiment=smoke_train", "train.mode=sync", "train.total_steps=150",
    "train.eval_every=150", "train.checkpoint_every=0", "algo.random_steps=100",
    "algo.learning_starts=64", "train.progress=false",
]  # fmt: skip


def wandb_records(path):
    """The records of a W&B transaction log (``run-<id>.wandb``: a LevelDB-style log of
    protobuf records in 32 KiB blocks after a 7-byte header)."""
    from wandb.proto import wandb_internal_pb2 as pb

    data = path.read_bytes()
    assert data[:4] == b":W&B"
    pos, block, chunk, records = 7, 32768, b"", []
    while pos + 7 <= len(data):
        left = block - pos % block
        _crc, length, kind = struct.unpack("<IHB", data[pos : pos + 7])
        if left < 7 or (length == 0 and kind == 0):  # block trailer / padding
            pos += left
            continue
        chunk += data[pos + 7 : pos + 7 + length]
        pos += 7 + length
        if kind in (1, 4):  # a full record, or the last piece of one
            record = pb.Record()
            record.ParseFromString(chunk)
            records.append(record)
            chunk = b""
    return records


@pytest.fixture(scope="module")
def logged_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("loggers") / "run"
    res = vasctk("train", *TINY, "logger=[csv,tensorboard,wandb,mlflow]",
                 f"hydra.run.dir={run_dir}")  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    return run_dir


def _eval_success(run_dir) -> float:
    df = pd.read_parquet(run_dir / "metrics.parquet")
    return float(df[(df.phase == "eval") & (df.metric == "success_rate")].value.iloc[-1])


def test_csv_logger_writes_every_metric_the_config_and_the_hyperparameters(logged_run):
    rows = (logged_run / "csv" / "scalars" / "eval" / "success_rate.csv").read_text().split()
    assert rows == [f"150,{_eval_success(logged_run)}"]
    texts = logged_run / "csv" / "texts"
    assert "algo:" in (texts / "config0.txt").read_text()  # the composed config, as YAML
    assert "algo.lr_actor: 3e-05" in (texts / "hparams0.txt").read_text()


def test_tensorboard_holds_scalars_hparams_and_the_config(logged_run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(logged_run / "tensorboard"), size_guidance={"tensors": 0})
    acc.Reload()
    assert [e.step for e in acc.Scalars("eval/success_rate")] == [150]
    assert acc.Scalars("eval/success_rate")[0].value == pytest.approx(_eval_success(logged_run))
    assert {"_hparams_/experiment", "_hparams_/session_start_info"} <= set(
        acc.PluginTagToContent("hparams")
    )
    (config_text,) = acc.Tensors("config/text_summary")
    assert b"lr_actor" in config_text.tensor_proto.string_val[0]


def test_wandb_offline_run_holds_history_and_the_config(logged_run):
    (log_file,) = (logged_run / "wandb").glob("offline-run-*/run-*.wandb")
    records = wandb_records(log_file)
    history = [
        {i.key or "/".join(i.nested_key): json.loads(i.value_json) for i in r.history.item}
        for r in records
        if r.WhichOneof("record_type") == "history"
    ]
    evals = [h for h in history if "eval/success_rate" in h]
    assert [(h["eval/step"], h["eval/success_rate"]) for h in evals] == [
        (150, _eval_success(logged_run))
    ]
    config = {
        u.key: json.loads(u.value_json)
        for r in records
        if r.WhichOneof("record_type") == "config"
        for u in r.config.update
    }
    assert config["algo"]["name"] == "dsac_ae" and config["phantom"]["name"] == "straight"
    ids = yaml.safe_load((logged_run / "tracker_ids.yaml").read_text())
    assert log_file.name == f"run-{ids['wandb']}.wandb"


def test_mlflow_file_store_holds_params_metrics_and_the_config(logged_run, monkeypatch):
    from mlflow.tracking import MlflowClient

    monkeypatch.setenv("MLFLOW_ALLOW_FILE_STORE", "true")  # as the run itself sets it
    client = MlflowClient(tracking_uri=(logged_run / "mlruns").as_uri())
    (experiment,) = [e for e in client.search_experiments() if e.name == "vasctk"]
    (run,) = client.search_runs([experiment.experiment_id])
    assert run.data.params["algo.name"] == "dsac_ae"
    assert run.data.params["train.total_steps"] == "150"
    history = client.get_metric_history(run.info.run_id, "eval/success_rate")
    assert [(m.step, m.value) for m in history] == [(150, _eval_success(logged_run))]
    assert "config.yaml" in [a.path for a in client.list_artifacts(run.info.run_id)]


def test_a_resumed_run_goes_on_in_the_same_wandb_run(logged_run):
    first = yaml.safe_load((logged_run / "tracker_ids.yaml").read_text())["wandb"]
    res = vasctk("train", f"resume={logged_run}", "train.total_steps=200", "train.mode=sync")
    assert res.returncode == 0, res.stderr[-3000:]
    assert yaml.safe_load((logged_run / "tracker_ids.yaml").read_text())["wandb"] == first
    steps = (logged_run / "csv" / "scalars" / "train" / "steps_per_s.csv").read_text().split()
    assert [int(r.split(",")[0]) for r in steps] == sorted({int(r.split(",")[0]) for r in steps})


def test_csv_rows_after_the_resumed_checkpoint_are_dropped(tmp_path):
    scalars = tmp_path / "csv" / "scalars" / "train"
    scalars.mkdir(parents=True)
    (scalars / "critic.csv").write_text("100,1.5\n200,1.0\n300,0.5\n")
    Trackers(["csv"], tmp_path, {"algo": {"name": "x"}}, "algo: x", resume_at=200).close()
    assert (scalars / "critic.csv").read_text() == "100,1.5\n200,1.0\n"


def test_an_unknown_logger_stops_at_start_with_the_choices(tmp_path):
    res = vasctk("train", *TINY, "logger=[csv,neptune]", f"hydra.run.dir={tmp_path / 'r'}")
    assert res.returncode != 0
    out = res.stdout + res.stderr
    assert "unknown logger(s) neptune" in out and "csv, tensorboard, wandb, mlflow" in out
    assert not (tmp_path / "r" / "metrics.parquet").exists()


def test_flatten_gives_dotted_scalar_keys():
    assert flatten({"algo": {"lr": 3e-4, "layers": [2, 16]}, "seed": 0, "x": None}) == {
        "algo.lr": 3e-4,
        "algo.layers": "[2, 16]",
        "seed": 0,
        "x": "None",
    }
