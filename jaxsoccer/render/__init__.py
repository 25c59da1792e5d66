"""Pictures of games: RGB frames of a state, GIF / MP4 files (:mod:`.frame`), and the 84x84 pixel
observations rendered in JAX inside the step (:mod:`.pixels`). Imports the HFO layer's state only.
"""

from jaxsoccer.render.frame import frame_size, render_episode, render_state

__all__ = ["frame_size", "render_episode", "render_state"]
