"""``SoccerEnv``: HFO as a functional, jittable, vmappable JAX environment (gymnax 1.0 shape).

    env, params = jaxsoccer.make("1v1")
    obs, state = env.reset(key, params)
    obs, state, reward, terminated, truncated, info = env.step(key, state, action, params)

Controlled players are array-first: ``obs (A, dim)``, ``reward (A,)``, actions ``(A,)`` (discrete)
or ``(A, k)`` / ``(types (A,), params (A, k))``; ``terminated`` (GOAL, CAPTURED_BY_DEFENSE,
OUT_OF_BOUNDS) and ``truncated`` (OUT_OF_TIME, either of its two rules) are scalars for the whole game. ``step``
autoresets in the same step: the returned observation and state belong to the next trial, and
``info["final_obs"]`` holds the observation of the terminal state (learners bootstrap from it,
never from the reset observation); the terminal state itself comes from ``step_env`` (no reset)
followed by ``next_trial``, which together are ``step``. ``info`` has the same keys on every step:

* ``status`` () int32 HFO status (IN_GAME 0, GOAL 1, CAPTURED_BY_DEFENSE 2, OUT_OF_BOUNDS 3,
  OUT_OF_TIME 4); ``final_obs``; ``action_mask`` (A, n) legal actions in the returned state and
  ``final_action_mask`` in the pre-reset state; ``last_action_ok`` (A,) success of the behaviour
  just executed (HFO's last-action feature of the next observation); ``invalid_actions`` (A,)
  the agents whose action was malformed and so sent no command (see ``actions.sanitise``);
  ``frame_limit`` / ``untouched_limit`` () bool: which rule made this OUT_OF_TIME (exactly one of
  them when ``truncated``): HFO's frames-per-trial limit (a time limit: learners bootstrap through
  it by default) or its untouched-ball rule (the ball left alone for ``untouched_time`` cycles, a
  failure of play: learners treat it as terminal by default); a cycle where both rules fire counts
  as the frame limit; ``defense_decisions`` (P, 2) int32: the block-1 / block-2 decisions the
  scripted agent2d field defenders' expert module took this cycle from the state before it
  (``behaviours.defence_module``; -1 in other rows and where the module did not run);
* ``reward_terms`` {name: (A,)}; ``episode_stats`` {length, goals (A,), passes (A,), assists (A,),
  team_goals, last_touch (slot), goals_per_player (P,)} of the episode that just ended when done,
  else of the running one.

Timing versus HFO: HFO spends one dead frame after a terminal status and its ``step()`` runs three
hidden NOOP cycles before the next trial's first observation; jaxsoccer resets within the step that
ended the trial. Episode lengths therefore count the cycles of play only.

Scripted players act inside ``step`` from the same state, so one step advances the whole game by
one cycle, or by ``action_repeat`` cycles (EnvConfig; default 1) during which the agents hold their
action (the frame skip of Atari DQN): the step then ends early at the end of a trial, its reward
(and each of ``reward_terms``) is the sum over the cycles played, and everything else is as after
the last cycle played.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax.experimental import checkify

from jaxsoccer import physics as ph
from jaxsoccer.behaviours import SkillContext
from jaxsoccer.game import actions as act
from jaxsoccer.game import defence_decisions, features, hooks, referee, rewards, shot_gate, skill_tasks, spaces
from jaxsoccer.game import scripted as npc
from jaxsoccer.game.params import EnvConfig, EnvParams
from jaxsoccer.game.state import GOAL, IN_GAME, OUT_OF_TIME, EnvState
from jaxsoccer.render import pixels
from jaxsoccer.sim.fastrng import uniforms
from jaxsoccer.sim.sparse import sparse_cond


class SoccerEnv:
    """An HFO environment for one ``EnvConfig`` (static); parameters are passed to every call."""

    def __init__(self, cfg: EnvConfig):
        self.cfg = cfg
        self.layout = cfg.layout()
        self.num_agents = self.layout.num_agents
        self.action_spec = act.make_spec(cfg, self.layout)
        rewards.term_names(cfg.reward)  # validates the reward name
        self.defense_module = defence_decisions.module_hook(cfg.defense_module)  # validates the name
        self.shot_gate = shot_gate.gate_hook(cfg.shot_gate)  # validates the name
        if cfg.spawn != "hfo" and cfg.spawn not in skill_tasks.SPAWNS and hooks.get("spawn", cfg.spawn) is None:
            custom = hooks.registered("spawn")
            raise ValueError(
                f"unknown spawn {cfg.spawn!r}; 'hfo' or a registered spawn hook ({', '.join(custom) if custom else 'none registered'}; jaxsoccer.register_spawn(name, fn) adds one)"
            )

    # ------------------------------------------------------------------------------ params
    def default_params(self, **overrides) -> EnvParams:
        """EnvParams with HFO's defaults; keyword overrides for EnvParams or PhysicsParams fields."""
        phys_fields = {f for f in ph.PhysicsParams.__dataclass_fields__}
        env_fields = {f for f in EnvParams.__dataclass_fields__}
        phys = {k: v for k, v in overrides.items() if k in phys_fields}
        envk = {k: v for k, v in overrides.items() if k in env_fields}
        bad = set(overrides) - phys_fields - env_fields
        nones = sorted(k for k, v in overrides.items() if v is None)
        if nones:
            raise ValueError(f"parameter(s) {', '.join(nones)} = None; give a number (or leave the parameter out for HFO's default)")
        if bad:
            raise ValueError(
                f"unknown parameter(s) {', '.join(sorted(bad))}; EnvParams fields: {', '.join(sorted(env_fields - {'physics'}))}; or any PhysicsParams field"
            )
        p = envk.pop("physics", None) or ph.PhysicsParams()
        p = p.replace(**phys)
        if self.cfg.deterministic:
            p = p.deterministic()
        return EnvParams(physics=p, **envk)

    # ------------------------------------------------------------------------------ spaces
    def observation_space(self, params=None):
        if self.cfg.obs == "pixels":
            return pixels.observation_space(self.cfg, self.layout)
        if self.cfg.obs in skill_tasks.OBS:
            lo, hi = skill_tasks.bounds(self.cfg.obs, self.num_agents)
            return spaces.Box(lo, hi, lo.shape)
        lo, hi = features.feature_bounds(self.cfg, self.layout)  # (A, dim) each
        return spaces.Box(lo, hi, lo.shape)

    def action_space(self, params=None):
        return self.action_spec.space()

    @property
    def action_names(self):
        return self.action_spec.names()

    # -------------------------------------------------------------------------------- core
    def observe(self, state: EnvState, params: EnvParams = None):
        """(A, dim) observations of the controlled agents in ``state`` (``params``: the kickable
        tests of the features follow its physics; default HFO's)."""
        if self.cfg.obs == "pixels":
            return pixels.observe(state, self.cfg, self.layout)
        if self.cfg.obs in skill_tasks.OBS:
            return skill_tasks.observe(self.cfg.obs, state, self.layout, ph.PhysicsParams() if params is None else params.physics)
        return features.observe(state, self.cfg, self.layout, None if params is None else params.physics)

    def action_mask(self, state: EnvState, params: EnvParams = None):
        """(A, n) legal actions in ``state`` (``params`` as for :meth:`observe`)."""
        return act.action_mask(self.action_spec, state.world, self.layout, None if params is None else params.physics)

    def reset(self, key, params: EnvParams):
        """A new game: fresh world, first trial spawned; returns (obs, state)."""
        state = referee.new_state(key, params, self.layout, spawn_name=self.cfg.spawn)
        state = self._trial_start_memory(state, params)
        return self.observe(state, params), state

    def reset_to(self, state: EnvState, params: EnvParams = None):
        """Restart from a given state (e.g. a saved or hand-built one): (obs, state)."""
        return self.observe(state, params), state

    def next_trial(self, key, state: EnvState, params: EnvParams):
        """``(state, obs)`` of the next trial spawned after ``state`` ends one: what ``step`` does
        where a trial ended. ``step_env`` then ``next_trial`` (with the two halves of
        ``jax.random.split(key)``) is ``step`` with the terminal state in hand (``step`` returns the
        next trial's; a recorder or an analysis of final positions wants this one)."""
        fresh = self._trial_start_memory(referee.start_trial(key, state, params, self.layout, self.cfg.spawn), params)
        return fresh, self.observe(fresh, params)

    def _trial_start_memory(self, state, params: EnvParams):
        lay = self.layout
        sides = [lay.side[s] for s in lay.agent_slots]
        mem = rewards.memory_from(state.world, lay.agent_slots, sides, first_step=True, physics=params.physics)
        ok = jnp.full((self.num_agents,), self.cfg.faithful_first_trial_last_action, bool) & (state.trials <= 1)
        return state.replace(reward_mem=mem, last_action_ok=ok)

    def step_env(self, key, state: EnvState, action, params: EnvParams):
        """One step without reset: (obs, state, reward, terminated, truncated, info). A step is one
        cycle, or ``action_repeat`` cycles of the same action, stopping at a trial end."""
        n = self.cfg.action_repeat
        if n == 1:
            return self._cycle(key, state, action, params)
        keys = jax.random.split(key, n)
        first = self._cycle(keys[0], state, action, params)

        def more(out, k):
            obs, st, rew, term, trunc, info = out
            ended = term | trunc
            nxt = self._cycle(k, st, action, params)
            keep = lambda old, new: jax.tree.map(lambda a, b: jnp.where(ended, a, b), old, new)
            info2 = dict(keep(info, nxt[5]))
            info2["reward_terms"] = jax.tree.map(lambda a, b: a + jnp.where(ended, 0.0, b).astype(a.dtype), info["reward_terms"], nxt[5]["reward_terms"])
            rew2 = rew + jnp.where(ended, 0.0, nxt[2]).astype(rew.dtype)
            obs2, st2, term2, trunc2 = keep((obs, st, term, trunc), (nxt[0], nxt[1], nxt[3], nxt[4]))
            return (obs2, st2, rew2, term2, trunc2, info2), None

        out, _ = jax.lax.scan(more, first, keys[1:])
        return out

    def _cycle(self, key, state: EnvState, action, params: EnvParams):
        """One server cycle without reset."""
        act.validate(self.action_spec, action)
        action, invalid = act.sanitise(self.action_spec, action)
        if self.cfg.check_actions and self.num_agents:
            checkify.check(
                ~jnp.any(invalid),
                "malformed action (an id the action mode does not offer, or a non-finite parameter) for the agents flagged here: {bad}",
                bad=invalid,
            )
        k_npc, k_act, k_phys = jax.random.split(key, 3)
        lay = self.layout
        # the skill context (intercept table, team frames) once per cycle, for agents and NPCs
        ctx = SkillContext.create(state.world, params, lay, state.npc_memory, dense=self.cfg.differentiable)
        cmd_a, ok, intents, said = act.agent_commands(self.action_spec, state, action, params, lay, k_act, dense=self.cfg.differentiable, ctx=ctx)
        if self.num_agents:  # a malformed action: no command this cycle (see actions.sanitise)
            dropped = jnp.zeros((lay.num_players,), bool).at[jnp.asarray(lay.agent_slots)].set(invalid)
            cmd_a = cmd_a.replace(kind=jnp.where(dropped, ph.NONE, cmd_a.kind))
            ok = ok & ~invalid
            intents = jnp.where(invalid[:, None], 0.0, intents)
            said = jnp.where(invalid[:, None], said.at[:, 0].set(-1.0), said)

        cmd_n, npc_mem, decided = npc.npc_commands(
            state,
            params,
            lay,
            self.cfg.offense_team,
            self.cfg.defense_team,
            k_npc,
            dense=self.cfg.differentiable,
            ctx=ctx,
            module=self.defense_module,
            decisions=True,
            gate=self.shot_gate,
        )
        is_agent = jnp.asarray(lay.is_agent)
        cmd = jax.tree.map(lambda a, n: jnp.where(is_agent, a, n), cmd_a, cmd_n)
        if self.cfg.rng == "fast":
            u = uniforms(k_phys, (lay.num_players + 1, ph.N_DRAWS), state.world.pos.dtype)
            world = ph.step(state.world, cmd, params.physics, uniforms=u, collision_iters=self.cfg.collision_iters, differentiable=self.cfg.differentiable)
        else:
            world = ph.step(state.world, cmd, params.physics, k_phys, collision_iters=self.cfg.collision_iters, differentiable=self.cfg.differentiable)
        status, new = referee.analyse(state, world, params, lay)
        status = skill_tasks.task_status(self.cfg.task, status, world, lay, params)  # 'hfo': unchanged
        sides = [lay.side[s] for s in lay.agent_slots]
        scorer = jnp.where(status == GOAL, state.holder, -1)  # the referee credits the goal to the holder
        custom = self.cfg.reward not in rewards.REWARD_SETS  # a reward hook (game.hooks), called below
        if custom:
            terms, mem = {}, state.reward_mem
        else:
            terms, mem = rewards.compute(self.cfg.reward, state.reward_mem, world, status, lay.agent_slots, sides, physics=params.physics, scorer=scorer)
        if self.num_agents:  # the agents' queued intentions (behaviours.agent_dribble)
            npc_mem = npc_mem.at[jnp.asarray(lay.agent_slots), act.INTENT_COLUMNS].set(intents.astype(npc_mem.dtype))
            npc_mem = npc.hear_passes(npc_mem, said, lay, self.cfg.offense_team)
        new = new.replace(reward_mem=mem, last_action_ok=ok, npc_memory=npc_mem)
        if custom:
            terms = rewards.hook_terms(self.cfg.reward, state, new, status, params, self.num_agents)
        reward = sum(terms.values()) if terms else jnp.zeros((self.num_agents,), jnp.float32)
        terminated = (status != IN_GAME) & (status != OUT_OF_TIME)
        truncated = status == OUT_OF_TIME
        frame_limit, untouched_limit = referee.timeout_causes(state, params)
        obs = self.observe(new, params)
        info = self._info(new, status, obs, terms, ok, params)
        info["invalid_actions"] = invalid
        info["frame_limit"] = truncated & frame_limit
        info["untouched_limit"] = truncated & untouched_limit & ~frame_limit
        info["defense_decisions"] = decided
        return obs, new, reward, terminated, truncated, info

    def _info(self, state, status, final_obs, terms, ok, params):
        lay = self.layout
        slots = jnp.asarray(lay.agent_slots, jnp.int32)
        st = state.stats
        mask = self.action_mask(state, params)
        side = jnp.asarray(lay.side)
        return {
            "status": status,
            "final_obs": final_obs,
            "action_mask": mask,
            "final_action_mask": mask,
            "last_action_ok": ok,
            "reward_terms": terms,
            "episode_stats": {
                "length": st.length,
                "goals": st.goals[slots] if self.num_agents else jnp.zeros((0,), jnp.int32),
                "passes": st.passes[slots] if self.num_agents else jnp.zeros((0,), jnp.int32),
                "assists": st.assists[slots] if self.num_agents else jnp.zeros((0,), jnp.int32),
                "team_goals": jnp.sum(jnp.where(side > 0, st.goals, 0)),
                "last_touch": st.last_touch,
                "goals_per_player": st.goals,
            },
        }

    def step(self, key, state: EnvState, action, params: EnvParams):
        """One cycle with same-step autoreset (see the module docstring). Under ``vmap`` only the
        games whose trial ended spawn a new one (``sparse_cond``), with the same result as
        computing the reset everywhere and selecting."""

        k_step, k_reset = jax.random.split(key)
        obs, new, reward, terminated, truncated, info = self.step_env(k_step, state, action, params)
        done = terminated | truncated

        def reset_branch(x):
            k, st, _, _, prm = x
            fresh, o = self.next_trial(k, st, prm)
            return fresh, o, self.action_mask(fresh, prm)

        def keep(x):
            _, st, o, m, _ = x
            return st, o, m

        nxt, obs_out, mask = sparse_cond(done, reset_branch, keep, (k_reset, new, obs, info["final_action_mask"], params), dense=self.cfg.differentiable)
        info = dict(info)
        info["action_mask"] = mask
        return obs_out, nxt, reward, terminated, truncated, info

    def __repr__(self):
        return f"SoccerEnv({self.cfg.name}: {self.cfg.offense_agents}+{self.cfg.offense_npcs} offense v {self.cfg.defense_agents}+{self.cfg.defense_npcs} defense, obs={self.cfg.obs}, actions={self.cfg.actions})"
