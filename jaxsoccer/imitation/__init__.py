"""Seed 000: structure-preserving offline imitation of the scripted defence (record, OLE, train, deploy)."""
