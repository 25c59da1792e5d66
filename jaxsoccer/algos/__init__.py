"""Learners that train inside one compiled loop: DQN (double / dueling flags) and DDPG (three forms).

Modules: ``networks`` (MLP, Q / actor / critic heads, pluggable torso), ``buffer`` (circular replay
with O(batch) sampling, frame-stack reconstruction, success-experience replay), ``dqn``, ``ddpg``,
``common`` (schedules, masking, Wilson interval), ``loop`` (``make_train``), ``probe_envs``.
"""
