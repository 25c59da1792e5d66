"""jaxsoccer: RoboCup 2D / Half Field Offense (HFO) in JAX.

import jaxsoccer
env, params = jaxsoccer.make("1v1")
obs, state = env.reset(key, params)
obs, state, reward, terminated, truncated, info = env.step(key, state, action, params)
"""

__version__ = "0.1.0"

from jaxsoccer.util.parallel import configure_host_devices as _configure_host_devices

_configure_host_devices()  # one JAX CPU device per core (see jaxsoccer.util.parallel; JAXSOCCER_CPU_DEVICES=1 opts out)

from jaxsoccer import episodes  # noqa: E402
from jaxsoccer.algos import probe_envs as _probe_envs  # noqa: E402,F401  (registers the probe/* MDPs)
from jaxsoccer.episodes import rollout  # noqa: E402
from jaxsoccer.game.hooks import register_spawn  # noqa: E402
from jaxsoccer.game.params import EnvConfig, EnvParams  # noqa: E402
from jaxsoccer.game.rewards import register_reward  # noqa: E402
from jaxsoccer.registry import make, register, registered  # noqa: E402


def load_policy(run_dir: str, point: int = 0, seed: int = 0):
    """The greedy policy saved in a training run folder: see :mod:`jaxsoccer.policies`."""
    from jaxsoccer.policies import load_policy as _load  # lazy: it imports the learners

    return _load(run_dir, point, seed)


try:  # gymnasium ids jaxsoccer/HFO-<scenario>-v0
    from jaxsoccer.wrappers.gymnasium import register_envs as _register_gym

    _register_gym()
except ImportError:  # pragma: no cover - gymnasium is a dependency, but keep the core importable
    pass

__all__ = ["make", "register", "registered", "rollout", "episodes", "load_policy", "register_reward", "register_spawn", "EnvConfig", "EnvParams", "__version__"]
