"""`vasctk export run=<dir> format=torchscript|onnx|run`: the actor for deployment, or the
run as a policy to share.

``format=run`` writes a run directory that holds only what evaluating needs: ``config.yaml``,
``overrides.yaml`` and ``checkpoints/best.pt`` without the optimisers' state (6.0 MB against
the training checkpoint's 13.2 MB for docs/results/zero_shot/policy): `vasctk eval run=<it>`
runs it, on the run's own protocol or on another plate; it cannot be resumed.

The exported model is encoder + policy head, deterministic: the action index for the
discrete algorithms, tanh(μ) ∈ [-1, 1]² for continuous SAC. Input: a batch of observations
as the env gives them (uint8 images or float features). The export is checked against the
original on observations from real episodes (actions must agree) and timed.
"""

from __future__ import annotations

import json
import logging
import shutil
import time
from pathlib import Path

import numpy as np
import torch
import yaml
from torch import nn

from .algos.pixels import for_export
from .evaluation.policies import sample_observations
from .runs import checkpoint as ckpt
from .runs.artifacts import (
    agent_from,
    load_agent,
    load_run_config,
    resolve_checkpoint,
    run_overrides,
)
from .train.actor_runtime import exporter_quiet

log = logging.getLogger(__name__)
FORMATS = ("torchscript", "onnx", "run")


class DeployedActor(nn.Module):
    def __init__(self, actor: nn.Module, discrete: bool) -> None:
        super().__init__()
        self.actor, self.discrete = actor, discrete

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        out = self.actor(obs)
        return out.argmax(-1) if self.discrete else out


def median_ms(fn, x, calls: int = 200) -> float:
    """Median wall time of ``fn(x)`` over ``calls`` calls, after 10 to warm up."""
    for _ in range(10):
        fn(x)
    times = []
    for _ in range(calls):
        t0 = time.perf_counter()
        fn(x)
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3)


def export_run(run_dir: Path, checkpoint: str, out: Path) -> dict:
    """The run as a policy to share: its config and ``checkpoint`` as ``best.pt``, less the
    optimisers' state, in ``out`` (a run directory `vasctk eval` accepts)."""
    run_dir, out = Path(run_dir), Path(out)
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"out={out} is not empty: give a new folder for the exported run")
    source = run_dir / "checkpoints" / f"{checkpoint}.pt"
    blob = ckpt.read(source)
    agent = agent_from(blob, source, load_run_config(run_dir))  # it loads under the run's config
    (out / "checkpoints").mkdir(parents=True)
    shutil.copyfile(run_dir / "config.yaml", out / "config.yaml")
    (out / "overrides.yaml").write_text(yaml.safe_dump(run_overrides(run_dir)))
    meta = {k: v for k, v in blob["meta"].items() if k != "replay_digests"}  # no buffer here
    path = ckpt.save(
        out / "checkpoints" / "best.pt", agent, ckpt.progress_of(blob), meta, optimizers=False
    )
    size = path.stat().st_size
    log.info("exported %s (%s) as a policy run: %s, %.1f MB", run_dir, checkpoint, out, size / 1e6)
    return {"format": "run", "checkpoint": checkpoint, "out": str(out), "bytes": size}


def export(run_dir: Path, fmt: str, checkpoint: str = "best", out: Path | None = None) -> dict:
    if fmt not in FORMATS:
        raise ValueError(f"format='{fmt}' is unknown: use torchscript, onnx or run")
    run_dir = Path(run_dir)
    checkpoint = resolve_checkpoint(run_dir, checkpoint)
    if fmt == "run":
        return export_run(run_dir, checkpoint, out or run_dir / "export" / f"policy_{checkpoint}")
    agent, cfg = load_agent(run_dir, checkpoint)
    discrete = cfg.action.kind == "discrete"
    model = DeployedActor(for_export(agent.actor), discrete).eval()
    obs = torch.as_tensor(sample_observations(cfg, 64))
    with torch.no_grad():
        reference = model(obs)
    out = (
        Path(out)
        if out
        else run_dir / "export" / f"actor_{checkpoint}.{'pt' if fmt == 'torchscript' else 'onnx'}"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    one = obs[:1]
    if fmt == "torchscript":
        with torch.no_grad():
            traced = torch.jit.trace(model, one)
        traced.save(str(out))
        loaded = torch.jit.load(str(out))

        def run_exported(x: torch.Tensor) -> np.ndarray:
            with torch.no_grad():
                return loaded(x).numpy()

    else:
        try:
            import onnxruntime as ort
        except ImportError as e:
            raise RuntimeError("format=onnx needs ONNX: pip install 'vasctk[export]'") from e
        with exporter_quiet():
            torch.onnx.export(
                model,
                (one,),
                str(out),
                input_names=["observation"],
                output_names=["action"],
                dynamic_shapes={"obs": {0: torch.export.Dim("batch")}},
                verbose=False,
            )
        ort_session = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])

        def run_exported(x: torch.Tensor) -> np.ndarray:
            return ort_session.run(None, {"observation": x.numpy()})[0]

    got = run_exported(obs)
    ref = reference.numpy()
    if discrete:
        agreement = float(np.mean(got == ref))
        max_diff = 0.0
    else:
        max_diff = float(np.abs(got - ref).max())
        agreement = float(np.mean(np.all(np.abs(got - ref) < 1e-4, axis=-1)))

    def run_original(x: torch.Tensor) -> None:
        with torch.no_grad():
            model(x)

    result = {
        "format": fmt,
        "file": str(out),
        "checkpoint": checkpoint,
        "observations_checked": len(obs),
        "action_agreement": agreement,
        "max_abs_diff": max_diff,
        "latency_ms_original": median_ms(run_original, one),
        "latency_ms_exported": median_ms(run_exported, one),
    }
    (out.parent / f"{out.name}.json").write_text(json.dumps(result, indent=2))
    if agreement < 1.0:
        raise RuntimeError(
            f"exported actions differ from the original on {100 * (1 - agreement):.1f}% of "
            f"{len(obs)} observations (max diff {max_diff:.2e}); {out} is not trustworthy"
        )
    log.info(
        "exported %s -> %s: actions agree on %d observations; latency %.3f ms (original %.3f ms)",
        checkpoint, out, len(obs), result["latency_ms_exported"], result["latency_ms_original"],
    )  # fmt: skip
    return result
