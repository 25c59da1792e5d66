"""Tools every layer may use and that know nothing of soccer: device configuration and batch
sharding, atomic files and checkpoints, statistics, XLA compile options. Imports nothing else
from jaxsoccer."""
