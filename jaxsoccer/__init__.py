"""jaxsoccer: a JAX re-implementation of RoboCup 2D / HFO."""
__version__ = "0.1.0"
