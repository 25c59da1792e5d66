"""The offline learning environment (jaxsoccer.imitation.ole) on a hand-built demonstrations folder."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.stats import chisquare

from jaxsoccer import registry
from jaxsoccer.imitation import ole

B1 = ["POSITION", "INTERCEPT", "DASH", "TURN", "HANDOVER"]
B2 = ["PRESS", "OTHER"]

# (trial, slot, cycle, block1, block2); sorted order of the finished trials, row index in comments
ROWS = [
    (3, 1, 0, 0, 1),  # 0   trial 3: CAPTURED at cycle 6
    (3, 1, 1, 4, 0),  # 1
    (3, 1, 2, 4, 1),  # 2
    (3, 1, 3, 1, 0),  # 3
    (3, 1, 4, 4, 1),  # 4
    (3, 2, 0, 2, 0),  # 5
    (3, 2, 1, 0, 0),  # 6   cycle 2 missing: no next
    (3, 2, 3, 4, 0),  # 7
    (4, 3, 0, 0, 1),  # 8   trial 4: OUT_OF_BOUNDS at cycle 2
    (4, 3, 1, 0, 1),  # 9
    (4, 3, 2, 4, 1),  # 10
    (10, 1, 0, 1, 0),  # 11 trial 10 (held out): GOAL at cycle 3
    (10, 1, 1, 1, 0),  # 12
    (10, 1, 2, 3, 0),  # 13
    (10, 1, 3, 4, 0),  # 14
]
UNFINISHED = [(7, 1, 0, 0, 0), (7, 1, 1, 0, 0)]
TRIALS = {"trial": [3, 4, 10], "end_cycle": [6, 2, 3], "status": [2, 3, 1]}
NEXT_ALL = [1, 2, 3, 4, -1, 6, -1, -1, 9, 10, -1, 12, 13, 14, -1]


def write_demos(folder, rows=ROWS + UNFINISHED, num_features=3, shards=2, seed=0, bad_len=False):
    """Shuffled rows over ``shards`` files; obs = (trial, slot, cycle)."""
    folder.mkdir(parents=True, exist_ok=True)
    arr = np.asarray(rows, np.int64)[np.random.default_rng(seed).permutation(len(rows))]
    names = []
    for i, part in enumerate(np.array_split(arr, shards)):
        obs = part[:, :3].astype(np.float32)
        name = f"shard_{i:05d}.npz"
        cols = dict(block1=part[:, 3].astype(np.int8), block2=part[:, 4].astype(np.int8), cycle=part[:, 2].astype(np.int32), slot=part[:, 1].astype(np.int8))
        if bad_len:
            cols["cycle"] = cols["cycle"][:-1]
        np.savez(folder / name, obs=obs, trial=part[:, 0], **cols)
        names.append(name)
    np.savez(
        folder / "trials.npz",
        trial=np.asarray(TRIALS["trial"], np.int64),
        end_cycle=np.asarray(TRIALS["end_cycle"], np.int32),
        status=np.asarray(TRIALS["status"], np.int8),
    )
    manifest = {"shards": names, "num_features": num_features, "block1_classes": B1, "block2_classes": B2}
    (folder / "manifest.json").write_text(json.dumps(manifest))
    return folder


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return write_demos(tmp_path_factory.mktemp("demos") / "d")


def at(row, t=0):
    return ole.OLEState(row=jnp.asarray([row], jnp.int32), t=jnp.int32(t), goals=jnp.zeros((1,), jnp.int32))


def test_loader_sorts_links_and_drops_unfinished(folder):
    d = ole.load_demonstrations(folder)
    expect = np.asarray(ROWS)
    assert len(d) == 15 and 7 not in d.trial
    np.testing.assert_array_equal(np.c_[d.trial, d.slot, d.cycle, d.block1, d.block2], expect)
    np.testing.assert_array_equal(d.obs, expect[:, :3].astype(np.float32))
    np.testing.assert_array_equal(d.next, NEXT_ALL)
    np.testing.assert_array_equal(d.end_cycle, [6] * 8 + [2] * 3 + [3] * 4)
    np.testing.assert_array_equal(d.end_status, [2] * 8 + [3] * 3 + [1] * 4)
    assert d.block1_names == tuple(B1) and d.block2_names == tuple(B2)


def test_split_by_trial(folder):
    train, test = ole.load_demonstrations(folder, "train"), ole.load_demonstrations(folder, "test")
    assert set(train.trial) == {3, 4} and len(train) == 11
    assert set(test.trial) == {10} and len(test) == 4
    np.testing.assert_array_equal(test.next, [1, 2, 3, -1])
    np.testing.assert_array_equal(train.next, NEXT_ALL[:11])
    assert set(ole.load_demonstrations(folder, "test", holdout_every=3).trial) == {3}


def test_scopes(folder):
    d = ole.load_demonstrations(folder, "train")
    mask, lab, names = ole.scope_labels(d, "block1_full")
    assert mask.all() and names == tuple(B1)
    np.testing.assert_array_equal(lab, [0, 4, 4, 1, 4, 2, 0, 4, 0, 0, 4])
    # block1 shares: 4/11, 1/11, 1/11, 0, 5/11
    assert ole.minority_classes(d, 0.1) == (1, 2, 3) and ole.minority_classes(d, 0.05) == (3,)
    mask, lab, names = ole.scope_labels(d, "block1_reduced", folded=("DASH", 3))
    assert mask.all() and names == ("POSITION", "INTERCEPT", "HANDOVER")
    np.testing.assert_array_equal(lab, [0, 2, 2, 1, 2, 2, 0, 2, 0, 0, 2])
    mask, lab, names = ole.scope_labels(d, "block2")
    assert names == tuple(B2)
    np.testing.assert_array_equal(np.flatnonzero(mask), [1, 2, 4, 7, 10])
    np.testing.assert_array_equal(lab[mask], [0, 1, 1, 0, 1])
    # the chain 1 -> 2 is broken at row 3 (INTERCEPT): 2 is terminal
    np.testing.assert_array_equal(ole.scope_next(d, mask), [-1, 2, -1, -1, -1, -1, -1, -1, -1, -1, -1])
    mask, lab, names = ole.scope_labels(d, "flat")
    assert mask.all() and names == ("POSITION", "INTERCEPT", "DASH", "TURN", "PRESS", "OTHER")
    np.testing.assert_array_equal(lab, [0, 4, 5, 1, 5, 2, 0, 4, 0, 0, 5])
    env, p = ole.make_ole(folder, min_share=0.1)
    assert env.scope == "block1_reduced" and env.class_names == ("POSITION", "HANDOVER") and env.action_space().n == 2
    np.testing.assert_array_equal(p.label, [0, 1, 1, 1, 1, 1, 0, 1, 0, 0, 1])
    env, p = ole.make_ole(folder, scope="block2", split="all")
    np.testing.assert_array_equal(np.sort(np.asarray(p.order)), [1, 2, 4, 7, 10, 14])
    assert int(p.next[1]) == 2 and int(p.next[2]) == -1


def test_reward_and_next_state_eq11_12(folder):
    env, p = ole.make_ole(folder, scope="block1_full", split="all", lambda1=2.0, lambda2=3.0, tau=0.9)
    step = jax.jit(env.step)
    key = jax.random.PRNGKey(0)
    # match on the CAPTURED trial (T_capture = 6, t = 0): r = 2 * 0.9^6, next row 1
    obs, st, r, term, trunc, info = step(key, at(0), jnp.asarray([0]), p)
    np.testing.assert_allclose(r, [2.0 * 0.9**6], rtol=1e-6)
    np.testing.assert_allclose(info["reward_terms"]["delayed"], [1.062882], rtol=1e-5)
    assert float(info["reward_terms"]["imitation"][0]) == 0.0
    assert int(st.row[0]) == 1 and int(st.t) == 1 and not bool(term) and not bool(trunc) and int(info["status"]) == 0
    np.testing.assert_array_equal(obs, [[3, 1, 1]])
    np.testing.assert_array_equal(info["final_obs"], [[3, 1, 1]])
    # mismatch: r = -1, no delayed part, terminated with status 2 and reset
    obs, st, r, term, trunc, info = step(key, at(0), jnp.asarray([2]), p)
    np.testing.assert_allclose(r, [-1.0])
    assert float(info["reward_terms"]["delayed"][0]) == 0.0 and float(info["reward_terms"]["imitation"][0]) == -1.0
    assert bool(term) and not bool(trunc) and int(info["status"]) == 2 and int(st.t) == 0
    np.testing.assert_array_equal(info["final_obs"], np.zeros((1, 3)))
    np.testing.assert_array_equal(obs, p.obs[st.row])
    # match on the GOAL trial (T_goal = 3, t = 1): r = -3 * 0.9^2 = -2.43
    _, st, r, term, _, _ = step(key, at(12), jnp.asarray([1]), p)
    np.testing.assert_allclose(r, [-2.43], rtol=1e-5)
    assert int(st.row[0]) == 13 and not bool(term)
    # OUT_OF_BOUNDS trial: neither delayed term
    _, _, r, _, _, _ = step(key, at(8), jnp.asarray([0]), p)
    np.testing.assert_allclose(r, [0.0])
    # matching the chain's last row: status 1 (GOAL), a goal counted
    _, st, r, term, trunc, info = step(key, at(14, t=3), jnp.asarray([4]), p)
    np.testing.assert_allclose(r, [-3.0], rtol=1e-6)
    assert bool(term) and not bool(trunc) and int(info["status"]) == 1
    assert int(info["episode_stats"]["goals"][0]) == 1 and int(info["episode_stats"]["length"]) == 4 and int(st.t) == 0
    # a cycle gap also ends the chain (row 6: slot 2 has no cycle 2)
    _, _, r, term, _, info = step(key, at(6), jnp.asarray([0]), p)
    np.testing.assert_allclose(r, [2.0 * 0.9**5], rtol=1e-6)
    assert bool(term) and int(info["status"]) == 1


def test_truncation_and_contract(folder):
    env, p = ole.make_ole(folder, scope="block1_full", max_steps=2)
    assert env.num_agents == 1 and env.observation_space().shape == (1, 3) and env.action_space().shape == (1,)
    obs, st = env.reset(jax.random.PRNGKey(1), p)
    assert obs.shape == (1, 3) and env.action_mask(st).shape == (1, 5) and bool(env.action_mask(st, p).all())
    key = jax.random.PRNGKey(2)
    _, st, _, term, trunc, _ = env.step(key, at(0), jnp.asarray([0]), p)
    assert not bool(term) and not bool(trunc)
    _, st, _, term, trunc, info = env.step(key, st, jnp.asarray([4]), p)
    assert bool(trunc) and not bool(term) and int(info["status"]) == 4 and int(info["episode_stats"]["length"]) == 2
    np.testing.assert_array_equal(info["final_obs"], [[3, 1, 2]])
    assert int(st.t) == 0
    assert set(info) == {"final_obs", "status", "action_mask", "final_action_mask", "episode_stats", "reward_terms"}
    assert set(info["episode_stats"]) == {"length", "goals", "passes", "assists"}


@pytest.mark.parametrize("balance", [0.0, 0.5, 1.0])
def test_sampler_class_frequencies(folder, balance):
    env, p = ole.make_ole(folder, scope="block1_full", balance=balance)
    n = 6000
    _, st = jax.jit(jax.vmap(env.reset, in_axes=(0, None)))(jax.random.split(jax.random.PRNGKey(3), n), p)
    rows = np.asarray(st.row[:, 0])
    counts = np.bincount(np.asarray(p.label)[rows], minlength=5)
    share = np.asarray([4, 1, 1, 0, 5]) / 11.0
    want = np.where(share > 0, share ** (1.0 - balance), 0.0)
    want /= want.sum()
    np.testing.assert_allclose(p.class_probs, want, rtol=1e-6)
    assert counts[3] == 0
    present = share > 0
    assert chisquare(counts[present], want[present] * n).pvalue > 1e-3
    # uniform within a class (POSITION: rows 0, 6, 8, 9)
    within = np.bincount(rows[np.isin(rows, [0, 6, 8, 9])], minlength=10)[[0, 6, 8, 9]]
    assert chisquare(within).pvalue > 1e-3


def test_class_probs_for():
    np.testing.assert_allclose(ole.class_probs_for([0, 0, 0, 2], 3, 0.0), [0.75, 0.0, 0.25])
    np.testing.assert_allclose(ole.class_probs_for([0, 0, 0, 2], 3, 1.0), [0.5, 0.0, 0.5])
    with pytest.raises(ValueError, match="balance"):
        ole.class_probs_for([0], 1, -0.1)


def test_vmap_step(folder):
    env, p = ole.make_ole(folder, scope="block1_full", split="all", lambda1=1.0)
    n = 128
    keys = jax.random.split(jax.random.PRNGKey(4), n)
    _, st = jax.vmap(env.reset, in_axes=(0, None))(keys, p)
    act = p.label[st.row]
    obs, st2, r, term, trunc, info = jax.jit(jax.vmap(env.step, in_axes=(0, 0, 0, None)))(keys, st, act, p)
    assert obs.shape == (n, 1, 3) and r.shape == (n, 1) and term.shape == (n,) and info["status"].shape == (n,)
    nxt = np.asarray(p.next)[np.asarray(st.row[:, 0])]
    cont = nxt >= 0
    np.testing.assert_array_equal(np.asarray(st2.row[:, 0])[cont], nxt[cont])
    np.testing.assert_array_equal(np.asarray(term), ~cont)
    np.testing.assert_array_equal(np.asarray(info["status"]), np.where(cont, 0, 1))
    assert float(jnp.min(info["reward_terms"]["imitation"])) == 0.0


def test_errors(folder, tmp_path):
    with pytest.raises(ValueError, match="scope must be one of"):
        ole.make_ole(folder, scope="block3")
    with pytest.raises(ValueError, match="split must be one of"):
        ole.make_ole(folder, split="valid")
    with pytest.raises(ValueError, match="balance must be"):
        ole.make_ole(folder, balance=1.5)
    with pytest.raises(ValueError, match="tau must be"):
        ole.make_ole(folder, tau=0.0)
    with pytest.raises(ValueError, match="lambda1 must be"):
        ole.make_ole(folder, lambda1=-1.0)
    with pytest.raises(ValueError, match="max_steps"):
        ole.make_ole(folder, max_steps=0)
    with pytest.raises(ValueError, match="cannot fold"):
        ole.make_ole(folder, folded=["HANDOVER"])
    with pytest.raises(ValueError, match="holdout_every"):
        ole.load_demonstrations(folder, holdout_every=1)
    with pytest.raises(ValueError, match="does not exist"):
        ole.make_ole(tmp_path / "nope")
    with pytest.raises(ValueError, match="num_features=4"):
        ole.load_demonstrations(write_demos(tmp_path / "f", num_features=4))
    with pytest.raises(ValueError, match="block1 value 7"):
        ole.load_demonstrations(write_demos(tmp_path / "b", rows=ROWS + [(3, 5, 0, 7, 0)]))
    with pytest.raises(ValueError, match="mismatched lengths"):
        ole.load_demonstrations(write_demos(tmp_path / "l", bad_len=True))
    (write_demos(tmp_path / "s") / "shard_00001.npz").unlink()
    with pytest.raises(ValueError, match="missing demonstrations file"):
        ole.load_demonstrations(tmp_path / "s")
    with pytest.raises(ValueError, match="no finished demonstration rows"):
        ole.load_demonstrations(write_demos(tmp_path / "u", rows=UNFINISHED))


def test_registry_and_cache(folder):
    env, p = registry.make("ole", data=str(folder), scope="flat")
    assert isinstance(env, ole.OfflineLearningEnv) and env.scope == "flat" and len(env.class_names) == 6 and env.action_space().n == 6
    assert p.obs.shape == (11, 3)
    assert "lambda1" in registry.unknown_override_message("ole", ["lamda1"]) and registry.unknown_override_message("ole", ["tau"]) == ""
    with pytest.raises(ValueError, match="unknown override"):
        registry.make("ole", data=str(folder), bogus=1)
    assert ole._cached(folder, "train", 10) is ole._cached(str(folder), "train", 10)
