"""Evaluation: deterministic episodes and their per-episode metrics."""

from .episodes import EpisodeRecord, run_episode, run_episodes, summarize

__all__ = ["EpisodeRecord", "run_episode", "run_episodes", "summarize"]
