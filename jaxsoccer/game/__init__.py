"""The HFO layer: what makes the physics a game of Half Field Offense (hfo.md): config and state,
scenarios, referee, features, actions, rewards, spaces, scripted players. Imports the behaviours,
the physics and ``jaxsoccer.sim``; the env calls it.
"""
