"""The learners and their compiled training loop: DQN (double / dueling flags), DDPG (three forms),
replay, networks, the run config. Imports the registry, env and layers below; the CLIs call it.

Modules: ``config`` (the YAML run config, validated), ``hparams`` (traced / sweepable values),
``networks`` (MLP, Q / actor / critic heads, pluggable torso), ``buffer`` (circular replay with
O(batch) sampling, frame-stack reconstruction, success-experience replay), ``dqn``, ``ddpg``,
``common`` (schedules, masking), ``compiled`` (one compile per signature, device split), ``loop``
(``make_train``), ``probe_envs`` (probe MDPs that test a learner in seconds).
"""
