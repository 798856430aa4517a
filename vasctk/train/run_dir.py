"""A training run's directory: claimed by one trainer, its checkpoints (``last.pt``, step and
best checkpoints, the replay buffer beside them, whose digests ``last.pt`` keeps) and what a
resume reads back."""

from __future__ import annotations

import logging
import os
import shutil
import socket
from pathlib import Path

from torchrl.data import TensorDictReplayBuffer

from ..algos import Agent
from ..runs import checkpoint as ckpt
from .errors import TrainingError

log = logging.getLogger(__name__)

OWNER = ".owner"  # pid and host of the process that trains in a run directory


def claim(run_dir: Path, resume: bool) -> None:
    """Make this process the run directory's only trainer. Creating the owner file is
    atomic (O_EXCL), so of two runs started in the same directory (the same second of a
    timestamped default) one gets it and the other is refused before it writes anything.
    A resume takes over the file of a trainer that is no longer alive."""
    path = run_dir / OWNER
    me = f"{os.getpid()} {socket.gethostname()}\n"
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        pid, _, host = path.read_text().strip().partition(" ")
        if pid == str(os.getpid()) and host == socket.gethostname():
            return  # this process claimed it already (a notebook building a second Trainer)
        alive = host == socket.gethostname() and pid.isdigit() and _alive(int(pid))
        if not resume or alive:
            raise TrainingError(
                f"run directory {run_dir} already holds a run "
                f"({'being trained by' if alive else 'started by'} pid {pid} on {host}): "
                f"continue it with `vasctk train resume={run_dir}` or pick another "
                "hydra.run.dir"
            ) from None
        path.write_text(me)
        return
    with os.fdopen(fd, "w") as f:
        f.write(me)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RunDirectory:
    """``path``, claimed for this process: a new run is refused where one was saved, a
    resume takes over from a trainer that is gone."""

    def __init__(self, path: Path, resume: bool) -> None:
        self.path = Path(path)
        self.checkpoints = self.path / "checkpoints"
        if not resume and (self.checkpoints / "last.pt").exists():
            raise TrainingError(
                f"run directory {self.path} already holds a run: continue it with "
                f"`vasctk train resume={self.path}` or pick another hydra.run.dir"
            )
        self.path.mkdir(parents=True, exist_ok=True)
        claim(self.path, resume)

    def resume(
        self, agent: Agent, meta: dict, buffer: TensorDictReplayBuffer, resume_buffer: bool
    ) -> ckpt.Progress:
        """The saved run's progress, its agent restored into ``agent`` and (unless
        ``resume_buffer`` is false, or it was dropped) its replay buffer into ``buffer``."""
        last = self.checkpoints / "last.pt"
        blob = ckpt.read(last)
        ckpt.check_compatible(blob, meta, last)
        if not blob["agent"]["optimizers"]:
            raise TrainingError(
                f"{last} holds a policy without its optimisers' state (an exported run): it "
                "evaluates, it does not resume; train anew from its config"
            )
        progress = ckpt.restore(blob, agent)
        replay = self.checkpoints / "replay"
        if replay.is_dir() and not resume_buffer:
            log.warning("train.resume_buffer=false: resuming with an empty replay buffer")
        elif replay.is_dir():
            self._load_buffer(buffer, replay, blob["meta"].get("replay_digests"), last)
        elif blob["meta"].get("replay_digests") or blob["meta"].get("replay_dropped"):
            log.warning(
                "%s has no replay buffer (dropped at the run's end, train.keep_buffer=false, "
                "or deleted): resuming with an empty one",
                self.checkpoints,
            )
        log.info(
            "resuming %s at %d env steps, %d updates (%d transitions in the buffer)",
            self.path,
            progress.env_steps,
            progress.updates,
            len(buffer),
        )
        return progress

    def _load_buffer(
        self, buffer: TensorDictReplayBuffer, replay: Path, digests: dict | None, last: Path
    ) -> None:
        """The saved replay buffer, after its files match the digests ``last.pt`` holds."""
        way_out = (
            f"resume without it: vasctk train resume={self.path} train.resume_buffer=false "
            "(the run goes on with an empty buffer)"
        )
        if (replay / "prefetch.pkl").exists():
            raise TrainingError(
                f"{replay}/prefetch.pkl is a pickle, which would run code when read, and vasctk "
                f"does not write one (a buffer saved by an older vasctk, or by someone else); "
                f"{way_out}"
            )
        if digests is not None:
            found = ckpt.folder_digests(replay)
            bad = sorted(k for k in set(digests) | set(found) if digests.get(k) != found.get(k))
            if bad:
                raise TrainingError(
                    f"the replay buffer in {replay} does not match the digests in {last} "
                    f"({', '.join(bad[:3])}{' ...' if len(bad) > 3 else ''} damaged, missing or "
                    f"unexpected); {way_out}"
                )
        try:
            buffer.loads(str(replay))
        except Exception as e:  # TorchRL raises JSON, OS and runtime errors for a bad folder
            raise TrainingError(
                f"the replay buffer in {replay} cannot be read ({type(e).__name__}: "
                f"{str(e).splitlines()[0] if str(e) else ''}); {way_out}"
            ) from None

    def save(
        self,
        agent: Agent,
        progress: ckpt.Progress,
        meta: dict,
        buffer: TensorDictReplayBuffer | None,
        periodic: bool = False,
    ) -> Path:
        """``last.pt`` (and with ``periodic`` a step checkpoint); with a ``buffer`` the
        replay buffer beside it, whose digests ``last.pt`` keeps; without (None), any saved
        buffer is deleted and ``last.pt`` says it was dropped."""
        saved_meta = meta
        if buffer is None:
            shutil.rmtree(self.checkpoints / "replay", ignore_errors=True)
            saved_meta = {**meta, "replay_dropped": True}
        elif len(buffer):
            # written beside the old one, then swapped in: a crash leaves a whole buffer
            # (and last.pt's digests say which one)
            tmp, replay = self.checkpoints / "replay.tmp", self.checkpoints / "replay"
            self.checkpoints.mkdir(parents=True, exist_ok=True)
            shutil.rmtree(tmp, ignore_errors=True)
            buffer.dumps(str(tmp))
            # TorchRL pickles its (unused, empty) prefetch queue: a file a resume would
            # unpickle, so it is not kept (loads() does without it)
            (tmp / "prefetch.pkl").unlink(missing_ok=True)
            saved_meta = {**meta, "replay_digests": ckpt.folder_digests(tmp)}
            old = self.checkpoints / "replay.old"
            if replay.exists():
                replay.rename(old)
            tmp.rename(replay)
            shutil.rmtree(old, ignore_errors=True)
        last = ckpt.save(self.checkpoints / "last.pt", agent, progress, saved_meta)
        if periodic:
            step = self.checkpoints / f"step_{progress.env_steps:08d}.pt"
            ckpt.save(step, agent, progress, meta)
        return last

    def save_best(self, agent: Agent, progress: ckpt.Progress, meta: dict) -> None:
        ckpt.save(self.checkpoints / "best.pt", agent, progress, meta)

    def remove_scratch(self) -> None:
        """The memory-mapped buffer's working copy (the checkpoint keeps its own)."""
        shutil.rmtree(self.path / "buffer", ignore_errors=True)

    def say_what_the_buffer_costs(self, keep_buffer: bool) -> None:
        """The kept replay buffer's size on disk, and how not to keep it."""
        replay = self.checkpoints / "replay"
        if not replay.is_dir():
            if not keep_buffer:
                log.info("train.keep_buffer=false: no replay buffer kept (resume= starts empty)")
            return
        size = sum(f.stat().st_size for f in replay.rglob("*") if f.is_file())
        log.info(
            "replay buffer kept for resume= in %s: %.0f MB (train.keep_buffer=false drops "
            "it when a run ends; deleting the folder loses nothing else)", replay, size / 1e6,
        )  # fmt: skip
