"""Wrappers: gymnasium adapters (jaxsoccer.wrappers.gymnasium)."""
