"""Conformance tools: replay what the real HFO server recorded (physics trajectories, feature vectors)
and report the errors, in float64. Imports the physics and the HFO layer; nothing imports it.

``python -m jaxsoccer.conformance ../shared/conformance`` runs both checks (:mod:`.cli`);
``python -m jaxsoccer.conformance.features`` the feature check alone.
"""
