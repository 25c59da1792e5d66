"""Seed 003's shot-success predictor (issue 20 section 3): shot detection and features on hand-built
states, the recorder end to end, the models against scikit-learn / a separable toy, the folds and
the corrected resampled t-test."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import stats

from jaxsoccer import physics as ph
from jaxsoccer.shot_predictor import crossval, models, record, study


def _world(ball, ball_after, kicked=True, shooter=(0.0, 0.0), body=0.0, goalie=(52.0, 0.0)):
    """(before, after) worlds of a kick by player 0 moving the ball from ``ball`` to ``ball_after``."""
    w = ph.new_world(2, side=jnp.asarray([1, -1]), goalie=jnp.asarray([False, True]))
    w = w.replace(pos=jnp.asarray([shooter, goalie], jnp.float32), body=jnp.asarray([body, math.pi], jnp.float32), ball_pos=jnp.asarray(ball, jnp.float32))
    after = w.replace(ball_pos=jnp.asarray(ball_after, jnp.float32), kicked=jnp.asarray([kicked, False]))
    return w, after


PP = ph.PhysicsParams()


@pytest.mark.parametrize(
    "ball, after, kicked, shot, y",
    [
        ((40.0, 0.0), (42.5, 1.0), True, True, 5.0),  # towards y = 5 on the goal line: a shot
        ((40.0, 0.0), (42.5, 2.0), True, False, None),  # towards y = 10: wide
        ((40.0, 0.0), (40.5, 0.0), True, False, None),  # 0.5 m/cycle rolls 8.3 m: short of the line
        ((40.0, 0.0), (42.5, 1.0), False, False, None),  # the ball moved but the shooter did not kick
        ((40.0, 0.0), (37.5, 0.0), True, False, None),  # backwards
    ],
)
def test_a_shot_is_a_kick_whose_free_path_crosses_the_goal_mouth(ball, after, kicked, shot, y):
    w0, w1 = _world(ball, after, kicked)
    is_shot, aim = record.shot_kick(w0, w1, 0, PP)
    assert bool(is_shot) == shot
    if y is not None:
        np.testing.assert_allclose(np.asarray(aim), [52.5, y], atol=1e-4)


def test_shot_features_are_eq_3_4_from_the_kicking_state():
    w0, _ = _world((30.6, 0.0), (33.0, 0.0), shooter=(30.0, 0.0), body=math.radians(30.0), goalie=(50.0, -4.0))
    f = np.asarray(record.shot_features(w0, 0, 1, jnp.asarray([52.5, 3.0])))
    assert record.FEATURES == ("body_to_goalie_angle", "aim_distance", "goalie_distance", "goalie_dx", "goalie_dy")
    np.testing.assert_allclose(f[0], math.atan2(-4.0, 20.0) - math.radians(30.0), atol=1e-5)
    np.testing.assert_allclose(f[1], math.hypot(52.5 - 30.6, 3.0), atol=1e-4)
    np.testing.assert_allclose(f[2:], [math.hypot(20.0, 4.0), 20.0, -4.0], atol=1e-4)


def test_goalie_speed_scales_only_the_goalie_and_names_a_bad_factor():
    env, params, shooter, goalie, _ = record.recording_env("attack", goalie_speed=0.5)
    rate = np.asarray(params.physics.dash_power_rate)
    assert rate[goalie] == pytest.approx(0.003) and rate[shooter] == pytest.approx(0.006)
    with pytest.raises(ValueError, match=r"goalie_speed = 0.*allowed: a number in \(0, 1\]"):
        record.goalie_speed_params(params, env.layout, 0.0)
    with pytest.raises(ValueError, match="method = 'penalty'; allowed: attack, stationary"):
        record.recording_env("penalty")


def test_stationary_shots_are_recorded_with_both_outcomes():
    r = record.record_shots("stationary", 60, num_envs=32, cycles=60, seed=3)
    assert r["shots"] == 60 and r["x"].shape == (60, 5) and np.all(np.isfinite(r["x"]))
    assert set(np.unique(r["y"])) <= {0, 1}
    assert 0.0 < r["goal_share"] < 1.0  # the full-speed goalie saves some, not all
    # every aim point is on the goal line within the posts: the aim distance is at least the
    # distance to the goal line from the nearest spot (25 m out: 27.5 - 0.6 m)
    assert np.all(r["x"][:, 1] >= 52.5 - 45.6 - 1.0)


def test_logistic_regression_matches_scikit_learn_on_the_masked_rows():
    sk = pytest.importorskip("sklearn.linear_model")
    rng = np.random.default_rng(0)
    x = rng.normal(size=(600, 5)).astype(np.float64)
    y = (rng.random(600) < 1.0 / (1.0 + np.exp(-(x @ [1.0, -2.0, 0.5, 0.0, 0.3] + 0.4)))).astype(np.int8)
    mask = rng.random(600) < 0.7
    ours = models.fit_logistic(jnp.asarray(x, jnp.float32), jnp.asarray(y), jnp.asarray(mask), C=0.5)
    ref = sk.LogisticRegression(C=0.5, tol=1e-10, max_iter=10000).fit(x[mask], y[mask])
    np.testing.assert_allclose(np.asarray(ours.coef), ref.coef_[0], atol=2e-4)
    np.testing.assert_allclose(float(ours.intercept), ref.intercept_[0], atol=2e-4)


def test_the_network_learns_a_nonlinear_rule_and_keeps_its_best_epoch():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(4000, 5)).astype(np.float32)
    y = (x[:, 0] * x[:, 1] > 0).astype(np.float32)  # XOR-like: no linear model does better than chance
    idx = np.arange(4000)
    train, val, test = idx < 3000, (idx >= 3000) & (idx < 3500), idx >= 3500
    variables, best_loss, best_epoch = models.fit_net(
        jax.random.PRNGKey(0), jnp.asarray(x), jnp.asarray(y), jnp.asarray(train), jnp.asarray(val), epochs=40, n_train=3000
    )
    acc = np.mean((np.asarray(models.net_prob(variables, jnp.asarray(x)))[test] >= 0.5) == (y[test] > 0.5))
    lr = models.fit_logistic(jnp.asarray(x), jnp.asarray(y), jnp.asarray(train))
    acc_lr = np.mean((np.asarray(lr.prob(jnp.asarray(x)))[test] >= 0.5) == (y[test] > 0.5))
    assert acc > 0.85 and acc_lr < 0.6
    assert 0 <= int(best_epoch) < 40 and np.isfinite(float(best_loss))


def test_stratified_folds_keep_the_class_shares_and_cover_every_row_once():
    y = np.r_[np.ones(137), np.zeros(1000)].astype(np.int8)
    folds = crossval.stratified_folds(y, k=10, repeats=3, seed=0)
    assert folds.shape == (3, 1137)
    for r in range(3):
        for j in range(10):
            m = folds[r] == j
            assert abs(int(y[m].sum()) - 13.7) <= 1.0  # positives per fold within one row
            assert abs(int(m.sum()) - 113.7) <= 1.0
    assert not np.array_equal(folds[0], folds[1])
    train, val, test = crossval.fold_masks(folds, 10, 0.1, 0)
    assert train.shape == (30, 1137) and not np.any(train & test) and not np.any(val & test) and not np.any(train & val)
    np.testing.assert_array_equal(test[:10].sum(0), np.ones(1137))
    with pytest.raises(ValueError, match="folds = 1; allowed"):
        crossval.stratified_folds(y, k=1)


def test_corrected_resampled_t_test_by_hand():
    a = np.array([0.80, 0.82, 0.79, 0.85, 0.81, 0.83])
    b = np.array([0.78, 0.80, 0.80, 0.81, 0.79, 0.80])
    d = a - b
    t = d.mean() / math.sqrt((1 / 6 + 100 / 900) * d.var(ddof=1))
    out = crossval.corrected_t_test(a, b, n_train=900, n_test=100)
    assert out["t"] == pytest.approx(t) and out["df"] == 5
    assert out["p"] == pytest.approx(2 * stats.t.sf(abs(t), 5))
    # the correction widens the interval: the plain paired t-test's p is smaller
    assert out["p"] > stats.ttest_rel(a, b).pvalue


def test_study_config_errors_name_the_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("datasets: [{name: a, method: attack}]\ncv: {folds: 10, epochs: 3}\n")
    with pytest.raises(ValueError, match=r"cv: unknown key\(s\) \['epochs'\]; allowed"):
        study.load_config(str(bad))
    bad.write_text("datasets: [{name: a, method: kickoff}]\n")
    with pytest.raises(ValueError, match="method = 'kickoff'; allowed: attack, stationary"):
        study.load_config(str(bad))
    with pytest.raises(FileNotFoundError, match="does not exist"):
        study.load_config(str(tmp_path / "missing.yaml"))


def _onball_ctx(params):
    from jaxsoccer import behaviours as sk
    from jaxsoccer.game import referee
    from jaxsoccer.game.params import EnvConfig, make_layout

    lay = make_layout(EnvConfig(offense_agents=0, offense_npcs=1, defense_npcs=1))
    st = referee.new_state(jax.random.PRNGKey(0), params, lay)
    # the attacker 16 m out, facing the goal, the ball at its feet; the goalie on its line at one post
    w = ph.place(st.world, jnp.asarray([[36.0, 0.0], [52.0, -5.0]], jnp.float32), ball_pos=jnp.asarray([36.6, 0.0], jnp.float32), ball_vel=jnp.zeros(2))
    w = w.replace(vel=jnp.zeros_like(w.vel), body=jnp.asarray([0.0, math.pi], jnp.float32))
    return sk.SkillContext.create(w, params, lay, None)


def test_a_gate_decides_whether_the_scripted_attacker_takes_its_planned_shot():
    from jaxsoccer.game import scripted, shot_gate
    from jaxsoccer.game.params import EnvParams

    seen = {}

    def gate(gp, f):
        seen["features"] = f
        return gp["p"]

    run = jax.jit(lambda p: scripted._agent2d_onball(_onball_ctx(EnvParams(shot_gate_params={"p": p})), 0, 1, gate)[2])
    assert bool(run(jnp.asarray(0.9)))  # rated >= 0.5: agent2d's safe shot is taken
    assert not bool(run(jnp.asarray(0.2)))  # rated < 0.5: no shot, the scripted logic goes on
    plain = jax.jit(lambda: scripted._agent2d_onball(_onball_ctx(EnvParams()), 0, 1)[2])
    assert bool(plain())
    assert seen["features"].shape == (len(shot_gate.FEATURES),)
    with pytest.raises(ValueError, match="unknown shot_gate 'attacknn'; 'none' or a registered shot-gate hook"):
        shot_gate.gate_hook("attacknn")


@pytest.mark.slow
def test_the_study_runs_end_to_end_on_a_tiny_config(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(
        "name: tiny\nnum_envs: 64\ncycles: 100\n"
        "datasets:\n  - {name: attack, method: attack, shots: 150}\n  - {name: stationary, method: stationary, shots: 150, goalie_speed: 0.5}\n"
        "cv: {folds: 3, repeats: 2, net_epochs: 3}\n"
        "deploy:\n  - {name: gate, model: logistic, train_on: attack, trials: 64}\n"
    )
    results = tmp_path / "res" / "shot_predictor.json"
    results.parent.mkdir()
    rep = study.run(study.load_config(str(cfg)), str(tmp_path / "out"), str(results), log=lambda s: None)
    assert set(rep["datasets"]) == {"attack", "stationary"}
    a = rep["datasets"]["attack"]["analysis"]
    assert a["folds"] == 3 and a["repeats"] == 2
    assert sum(sum(r) for r in a["confusion_first_repeat"]["network"]) == 150
    d = rep["deploy"]["gate"]
    assert d["baseline"]["trials"] == 64 and d["gated"]["trials"] == 64 and 0.0 <= d["test"]["p"] <= 1.0
    assert (tmp_path / "out" / "attack.npz").exists() and results.exists() and (tmp_path / "res" / "shot_predictor.md").exists()


@pytest.mark.slow
def test_a_gate_that_rejects_every_shot_stops_the_scripted_attacker_scoring():
    from jaxsoccer.game import hooks
    from jaxsoccer.shot_predictor import deploy

    hooks.register_shot_gate("test.constant", lambda gp, f: gp["p"] + 0.0 * f[0], overwrite=True)
    never = deploy.play(200, 1.0, "test.constant", {"p": jnp.asarray(0.0)}, num_envs=100)
    always = deploy.play(200, 1.0, "test.constant", {"p": jnp.asarray(1.0)}, num_envs=100)
    # measured: 5.3 % vs 88.0 % of 300 trials (the hard kick when the goalie reaches the ball is not gated)
    assert never["goal"] < 20.0 < 70.0 < always["goal"]
