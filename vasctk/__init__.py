"""vasctk: RL for robot-assisted guidewire delivery, in simulation, on replays and on robots.

``import vasctk`` registers the Gymnasium id ``vasctk/GuidewireNav-v0``:
``gym.make("vasctk/GuidewireNav-v0", obs="state", phantom="fig8", max_steps=200)`` builds
the env from the config tree with those groups chosen and the env's own keys set
(``overrides=[...]`` for any other key).
"""

from pathlib import Path

__version__ = "0.1.0"

# The config tree. In a clone, vasctk/conf is a link to the repository's conf/; a wheel
# (pip install ., pip install git+...) carries the files themselves, so every command finds
# its configs wherever it runs.
CONF_DIR = Path(__file__).resolve().parent / "conf"

ENV_ID = "vasctk/GuidewireNav-v0"
# env.max_steps's default (config/schema.py reads it from here). The env truncates its own
# episodes at env.max_steps, so the Gymnasium spec sets no second limit:
# gym.make(ENV_ID, max_steps=N) is the one episode limit.
DEFAULT_MAX_STEPS = 300


def _register_gym_env() -> None:
    # The entry point is a string, so registering imports only Gymnasium; the simulator
    # loads when an env is made.
    import gymnasium as gym

    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="vasctk.env.gym_env:GuidewireGymEnv",
        )


_register_gym_env()
