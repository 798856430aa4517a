"""``backend=replay``: recorded episodes served through the Backend interface.

Each reset starts the next recorded episode (in order, or shuffled by the seed); each step
returns the recorded telemetry of the next step, so the env re-renders the same
observations and recomputes rewards, under whatever ``reward=`` preset is composed now.

The agent's command is compared with the recorded one: ``on_mismatch=follow`` ignores the
agent and reports agreement (info ``replay_agree``); ``strict`` ends the episode at the first
disagreement. A damaged episode is skipped with a warning and counted.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from ..phantoms.tree import VesselTree
from ..physics.backend import Backend, RobotCommand, StartState, Telemetry
from .format import Episode, Recording, RecordingError, episode_problems

log = logging.getLogger(__name__)


class ReplayBackend(Backend):
    def __init__(
        self,
        phantom: VesselTree,
        path: str,
        order: str = "sequential",
        on_mismatch: str = "follow",
        action_kind: str | None = None,
    ) -> None:
        if not path:
            raise RecordingError("backend=replay needs backend.path=<recording folder>")
        if order not in ("sequential", "shuffle"):
            raise ValueError(f"backend.order='{order}' is unknown: use sequential or shuffle")
        if on_mismatch not in ("follow", "strict"):
            raise ValueError(
                f"backend.on_mismatch='{on_mismatch}' is unknown: use follow or strict"
            )
        self.recording = Recording(Path(path))
        meta = self.recording.meta
        recorded_on = meta["phantom"]["name"]
        if recorded_on != phantom.name:
            raise RecordingError(
                f"{path} was recorded on phantom '{recorded_on}', the config has "
                f"'{phantom.name}': replay it with phantom={recorded_on}"
            )
        recorded_action = meta["action"]["kind"]
        if action_kind is not None and recorded_action != action_kind:
            raise RecordingError(
                f"{path} holds action={recorded_action} episodes, the config has "
                f"action={action_kind}: use action={recorded_action}"
            )
        if len(self.recording) == 0:
            raise RecordingError(f"{path} holds no finished episode")
        # only the episodes that verify are served: a damaged one is counted, never replaced
        # by another (an evaluation would count a repeat as new evidence)
        self._intact = self.recording.intact()
        self.skipped = len(self.recording) - len(self._intact)
        if self.skipped:
            log.warning(
                "replay: %d of %d episodes of %s do not verify and are skipped (`vasctk record "
                "check %s` says why)", self.skipped, len(self.recording), path, path,
            )  # fmt: skip
        if not self._intact:
            raise RecordingError(f"no episode of {path} verifies: `vasctk record check {path}`")
        self.phantom, self.order, self.on_mismatch = phantom, order, on_mismatch
        self._queue: list[int] = []
        self._rng = np.random.default_rng(0)
        self.episode: Episode | None = None
        self._t = 0
        self._pinned: int | None = None

    def pin(self, k: int | None) -> None:
        """Make the next reset start episode ``k`` exactly (no skipping), or unpin."""
        self._pinned = k

    def _episode(self, k: int) -> Episode:
        """Episode ``k``, checked: one whose arrays disagree in length cannot be replayed."""
        ep = self.recording.episode(k)
        problems = episode_problems(ep)
        if problems:
            raise RecordingError(f"episode {k}: {problems[0]}")
        return ep

    def _next_episode(self, seed: int | None) -> Episode:
        if self._pinned is not None:
            return self._episode(self._pinned)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        for _ in range(len(self.recording)):
            if not self._queue:
                ids = list(self._intact)
                if self.order == "shuffle":
                    self._rng.shuffle(ids)
                self._queue = ids
            k = self._queue.pop(0)
            try:
                return self._episode(k)
            except RecordingError as e:
                self.skipped += 1
                log.warning("replay: skipping %s (%d skipped so far)", e, self.skipped)
        raise RecordingError(f"no readable episode left in {self.recording.path}")

    def _telemetry(self, t: int, end: bool, extras: dict) -> Telemetry:
        if self.episode is None:
            raise RuntimeError("reset() the replay backend first")
        a = self.episode.arrays
        return Telemetry(
            tip=a["tip"][t],
            tip_direction=a["tip_direction"][t],
            wire_points=a["wire_points"][t] if "wire_points" in a else None,
            force=float(a["force"][t]),
            insertion=float(a["insertion"][t]),
            rotation=float(a["rotation"][t]),
            time=float(a["time"][t]),
            wire_mask=a["wire_mask"][t] if "wire_mask" in a else None,
            bend_angles=a["bend_angles"][t] if "bend_angles" in a else None,
            end_of_data=end,
            extras=extras,
        )

    def reset(self, start: StartState, seed: int | None = None) -> Telemetry:
        self.episode = self._next_episode(seed)
        self._t = 0
        return self._telemetry(0, False, {"replay_episode": float(self.episode.index)})

    def step(self, command: RobotCommand, duration: float) -> Telemetry:
        if self.episode is None:
            raise RuntimeError("reset() the replay backend before step()")
        recorded = self.episode.arrays["command"][self._t]
        agree = bool(
            np.allclose([command.translation_speed, command.rotation_speed], recorded, atol=1e-9)
        )
        self._t = min(self._t + 1, self.episode.steps)
        end = self._t >= self.episode.steps or (self.on_mismatch == "strict" and not agree)
        return self._telemetry(self._t, end, {"replay_agree": float(agree)})
