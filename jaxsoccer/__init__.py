"""jaxsoccer: RoboCup 2D / Half Field Offense (HFO) in JAX.

    import jaxsoccer
    env, params = jaxsoccer.make("1v1")
    obs, state = env.reset(key, params)
    obs, state, reward, terminated, truncated, info = env.step(key, state, action, params)
"""
__version__ = "0.1.0"

from jaxsoccer.params import EnvConfig, EnvParams  # noqa: E402
from jaxsoccer.registry import make, register, registered  # noqa: E402

__all__ = ["make", "register", "registered", "EnvConfig", "EnvParams", "__version__"]
