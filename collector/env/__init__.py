"""The feeding scene as a Gymnasium environment; importing this package registers it.

    import gymnasium
    import collector.env  # registers avil/Scoop-v0

    env = gymnasium.make("avil/Scoop-v0", bowl="PS", food="liquid", position="P2",
                         distractors=True, render_mode="rgb_array")

`gymnasium.make("collector.env:avil/Scoop-v0", ...)` imports it on the way. The episode is
one trial of the evaluation grid (`collector.env.scoop_env`).
"""

try:
    import gymnasium
except ModuleNotFoundError as error:  # an extra: the rest of avil runs without it
    raise ModuleNotFoundError(
        "collector.env needs gymnasium: pip install 'avil[gym]'", name="gymnasium"
    ) from error

from collector.env.scoop_env import ScoopEnv

SCOOP_ENV_ID = "avil/Scoop-v0"

gymnasium.register(id=SCOOP_ENV_ID, entry_point="collector.env.scoop_env:ScoopEnv")

__all__ = ["SCOOP_ENV_ID", "ScoopEnv"]
