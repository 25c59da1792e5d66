"""Seed 003's shot-success predictor (issue 20 section 3): shots recorded against the scripted goalie, models of their success, cross-validation, and the scripted attacker gated by a model."""
