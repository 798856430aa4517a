"""The actor's forward pass through ONNX Runtime (``train.actor_runtime``).

One observation at a time on one thread, PyTorch spends most of an actor call outside the
arithmetic: the collector's 140 px DSAC-AE policy took 1.20 ms in torch and 0.57 ms with
its forward pass in ONNX Runtime, the path-feature policy 0.23 and 0.20 ms (AMD EPYC;
``make bench``, section ``learning``, keys ``actor_latency_*``).

The graph is exported once, in the process that acts; an ONNX Runtime session is built
from it with the live weights written in, and built again (5 ms) whenever the weights
change, which the trainer's weight copy announces by loading a state dict into the actor
(``weights_version``, train/policy.py).
"""

from __future__ import annotations

import contextlib
import io
import logging
import warnings
from collections.abc import Iterator

import torch
from torch import nn

from ..algos.networks import GaussianActor
from ..algos.pixels import for_export

log = logging.getLogger(__name__)
RUNTIMES = ("auto", "torch", "onnxruntime")


@contextlib.contextmanager
def exporter_quiet() -> Iterator[None]:
    """The ONNX exporter's own INFO lines (graph passes), its notice that torchvision's ops
    are skipped and its deprecation warnings say nothing about the user's model."""
    names = ("onnxscript", "onnx_ir", "torch.onnx")
    levels = {n: logging.getLogger(n).level for n in names}
    for n in names:
        logging.getLogger(n).setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        for n, level in levels.items():
            logging.getLogger(n).setLevel(level)


def onnxruntime_available() -> bool:
    try:
        import onnx  # noqa: F401
        import onnxruntime  # noqa: F401
    except ImportError:
        return False
    return True


def resolve_actor_runtime(runtime: str, images: bool = True) -> str:
    """``auto``: ONNX Runtime for a pixel actor where it is installed (the ``export``
    extra), else torch. A path-feature MLP stays in torch: ONNX Runtime saves 0.03-0.2 ms a
    call there, next to a 4 ms simulator step, and the learning checks on path features
    keep the trajectories they were measured on."""
    if runtime not in RUNTIMES:
        raise ValueError(
            f"train.actor_runtime={runtime!r} is unknown: use auto, torch or onnxruntime"
        )
    if runtime == "auto":
        return "onnxruntime" if images and onnxruntime_available() else "torch"
    if runtime == "onnxruntime" and not onnxruntime_available():
        raise ValueError(
            "train.actor_runtime=onnxruntime needs ONNX Runtime: pip install 'vasctk[export]', "
            "or train.actor_runtime=torch"
        )
    return runtime


class OnnxRuntimeForward:
    """``module(x)`` computed by ONNX Runtime on one thread, from ``module``'s current
    weights. ``refresh()`` rebuilds the ONNX Runtime session after the weights changed; the
    outputs are torch tensors (several outputs: a tuple)."""

    def __init__(self, module: nn.Module, example: torch.Tensor) -> None:
        import onnx

        self.module = module
        exported = for_export(module).eval()  # fp32, standard layout, plain conv + ReLU
        buffer = io.BytesIO()
        with exporter_quiet(), torch.no_grad():
            torch.onnx.export(
                exported,
                (example,),
                buffer,  # type: ignore[arg-type]  # a file object too, as its docs say
                input_names=["observation"],
                dynamic_axes={"observation": {0: "batch"}},
                dynamo=False,  # the TorchScript exporter: fast; dynamo takes seconds
                do_constant_folding=False,  # keeps every initializer named as its weight
            )
        self._model = onnx.load_from_string(buffer.getvalue())
        weights = module.state_dict()
        missing = [t.name for t in self._model.graph.initializer if t.name not in weights]
        if missing:  # a folded or renamed weight could not follow the learner's
            raise ValueError(f"exported actor has initializers that are not weights: {missing}")
        self.refresh()

    def refresh(self) -> None:
        """A new ONNX Runtime session from the graph with ``module``'s current weights
        written into it.
        (ONNX Runtime's ``SessionOptions.add_initializer`` is no substitute: overriding
        every weight of this graph with it changed only some of them.)"""
        import onnxruntime as ort
        from onnx import numpy_helper

        state = self.module.state_dict()
        for init in self._model.graph.initializer:
            value = state[init.name].detach().float().contiguous().numpy()
            init.CopyFrom(numpy_helper.from_array(value, init.name))
        options = ort.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = 1
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        options.log_severity_level = 3  # errors only
        self._session = ort.InferenceSession(
            self._model.SerializeToString(), options, providers=["CPUExecutionProvider"]
        )

    def __call__(self, x: torch.Tensor) -> torch.Tensor | tuple[torch.Tensor, ...]:
        feed = {"observation": x.float().contiguous().numpy()}
        out = [torch.from_numpy(o) for o in self._session.run(None, feed)]
        return out[0] if len(out) == 1 else tuple(out)


class GaussianParams(nn.Module):
    """``obs ↦ (μ, log σ)`` of a [`GaussianActor`][vasctk.train.actor_runtime.GaussianActor]: the
    part worth exporting; the sample is drawn in torch, with torch's random numbers."""

    def __init__(self, actor: GaussianActor) -> None:
        super().__init__()
        self.actor = actor

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.actor.dist_params(self.actor.encoder(obs))
