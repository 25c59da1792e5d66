"""The simulator's helpers below ``jaxsoccer.physics``: pitch constants, vector maths, geometry,
the counter-based RNG and the sparse (per-game) branch. Imports nothing else from jaxsoccer
except ``jaxsoccer.util``."""
