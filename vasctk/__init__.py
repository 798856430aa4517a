"""vasctk: RL for robot-assisted guidewire delivery, in simulation, on replays and on robots.

``import vasctk.env.gym_env`` registers the Gymnasium id ``vasctk/GuidewireNav-v0``.
"""

__version__ = "0.1.0"
