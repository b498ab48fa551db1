"""arbiter_gym: the maze task as a Gymnasium environment (optional extra ``gym``).

Importing this package registers ``arbiter/Maze-v0``, so::

    import gymnasium as gym
    env = gym.make("arbiter_gym:arbiter/Maze-v0", world="M1")           # or a world file path
    envs = gym.make_vec("arbiter_gym:arbiter/Maze-v0", num_envs=2, vectorization_mode="sync", world="M1")

See :class:`arbiter_gym.env.MazeEnv` for the spaces, the reward and the options.
"""
try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError(
        "arbiter_gym needs gymnasium: pip install 'idiotypic-arbiter[gym]'") from exc

ENV_ID = "arbiter/Maze-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(id=ENV_ID, entry_point="arbiter_gym.env:MazeEnv", nondeterministic=False,
                       kwargs={"world": "M1"})


def __getattr__(name):
    if name == "MazeEnv":
        from .env import MazeEnv
        return MazeEnv
    raise AttributeError(f"module 'arbiter_gym' has no attribute {name!r}")


__all__ = ["ENV_ID", "MazeEnv"]
