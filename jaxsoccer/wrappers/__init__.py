"""Adapters that let other tools drive the env: gymnasium's ``Env`` and ``VectorEnv``
(:mod:`.gymnasium`). Imports the registry and the layers below; nothing imports it but the root."""
