"""Pixel observations (seed 002) and the CNN torsos that read them.

The renderer's geometry (metres to pixels, disc sizes, grey levels, draw order), the env's pixel
mode inside the jitted step, the space-to-depth convolution against XLA's convolution (values and
gradients), and one short pixel DQN chunk through the training loop.
"""

import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsoccer
from jaxsoccer.algos import config as C
from jaxsoccer.algos import networks
from jaxsoccer.algos.loop import make_train
from jaxsoccer.render import pixels
from jaxsoccer.sim import field

os.environ.setdefault("JAXSOCCER_XLA_OPT_LEVEL", "1")


def _frame(ball, pos, side, enabled=None):
    pos = jnp.asarray(pos, jnp.float32)
    enabled = jnp.ones(pos.shape[0], bool) if enabled is None else jnp.asarray(enabled)
    return np.asarray(pixels.render_frame(jnp.asarray(ball, jnp.float32), pos, enabled, jnp.asarray(side)))


def test_metres_map_to_pixels_as_documented():
    np.testing.assert_allclose(np.asarray(pixels.to_pixels(jnp.array([[0.0, -34.0], [52.5, 34.0], [26.25, 0.0]]))), [[0, 0], [83, 83], [41.5, 41.5]], atol=1e-5)
    bg = pixels.background()
    assert bg.shape == (84, 84) and bg.dtype == np.uint8
    assert set(np.unique(bg)) == {0, pixels.LINE}
    assert np.all(bg[0, :] == pixels.LINE) and np.all(bg[:, 0] == pixels.LINE)  # touch line, half-way line
    assert np.all(bg[:, -1] == pixels.LINE)  # the goal line
    # the goal mouth (|y| <= 7.01 m) is drawn two pixels thick: column 82 too, and only there
    r0, r1 = (int(round((s * field.GOAL_HALF_WIDTH + field.HALF_WIDTH) * pixels.Y_SCALE)) for s in (-1, 1))
    assert np.all(bg[r0 : r1 + 1, -2] == pixels.LINE)
    assert bg[r0 - 1, -2] == 0 and bg[r1 + 1, -2] == 0


def test_players_and_ball_are_discs_of_their_own_levels():
    # offense player at column 20, row 30; defense player at column 60, row 50; ball at column 40, row 10
    def metres(col, row):
        return [col / pixels.X_SCALE, row / pixels.Y_SCALE - field.HALF_WIDTH]

    img = _frame(metres(40, 10), [metres(20, 30), metres(60, 50)], [1, -1])
    for (c, r), level, radius in (((20, 30), pixels.OFFENSE, 1.5), ((60, 50), pixels.DEFENSE, 1.5), ((40, 10), pixels.BALL, 1.0)):
        pc, pr = np.asarray(pixels.to_pixels(jnp.asarray(metres(c, r), jnp.float32)))
        assert abs(pc - c) < 1e-3 and abs(pr - r) < 1e-3
        rows, cols = np.arange(84, dtype=np.float32)[:, None], np.arange(84, dtype=np.float32)[None]
        want = (rows - pr) ** 2 + (cols - pc) ** 2 <= radius**2
        np.testing.assert_array_equal(img == level, want)
        assert want.sum() >= (7 if level != pixels.BALL else 4)  # a 3 x 3 disc less corners / a plus
    # disabled players are not drawn; the ball is drawn over a player it touches (still visible)
    img2 = _frame(metres(20, 30), [metres(20, 30), metres(60, 50)], [1, -1], enabled=[True, False])
    assert not np.any(img2 == pixels.DEFENSE)
    assert img2[30, 20] == pixels.BALL and 0 < np.sum(img2 == pixels.OFFENSE) < np.sum(img == pixels.OFFENSE)


def test_pixel_env_observations_are_the_rendered_world():
    """Reset observations of the pixel mode (jitted, batched) are the renderer's frames of the
    world; the training-loop test below steps the pixel env inside the compiled loop."""
    env, params = jaxsoccer.make("1v1", obs="pixels")
    keys = jax.random.split(jax.random.PRNGKey(0), 3)
    obs, state = jax.jit(jax.vmap(env.reset, (0, None)))(keys, params)
    assert obs.shape == (3, env.num_agents, 84, 84) and obs.dtype == jnp.uint8
    space = env.observation_space(params)
    assert space.shape == obs.shape[1:]
    o = np.asarray(obs)
    for i in range(3):
        w = jax.tree_util.tree_map(lambda x: x[i], state.world)
        want = _frame(w.ball_pos, w.pos, np.asarray(env.layout.side), w.enabled)
        np.testing.assert_array_equal(o[i, 0], want)
        assert np.any(o[i, 0] == pixels.OFFENSE) and np.any(o[i, 0] == pixels.DEFENSE) and np.any(o[i, 0] == pixels.BALL)


@pytest.mark.parametrize(
    "shape,feat,ker,stride",
    [((2, 84, 84, 4), 16, 8, 4), ((2, 20, 20, 16), 32, 4, 2), ((2, 9, 9, 32), 8, 3, 1), ((2, 23, 21, 3), 5, 8, 4), ((2, 11, 11, 2), 4, 3, 2)],
)
def test_space_to_depth_convolution_equals_xla_convolution(shape, feat, ker, stride):
    """Values and both gradients, including sizes that do not divide by the stride and a kernel
    that is not a multiple of the stride (the lax fallback)."""
    rng = np.random.RandomState(0)
    x = jnp.asarray(rng.randn(*shape), jnp.float32)
    w = jnp.asarray(rng.randn(ker, ker, shape[-1], feat), jnp.float32)

    def ref(x, w):
        return jax.lax.conv_general_dilated(x, w, (stride, stride), "VALID", dimension_numbers=("NHWC", "HWIO", "NHWC"))

    got, want = networks.conv_valid(x, w, stride), ref(x, w)
    assert got.shape == want.shape
    np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=1e-4, atol=1e-4)
    g = jax.grad(lambda x, w: jnp.sum(jnp.sin(networks.conv_valid(x, w, stride))), (0, 1))(x, w)
    gr = jax.grad(lambda x, w: jnp.sum(jnp.sin(ref(x, w))), (0, 1))(x, w)
    for a, b in zip(g, gr):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-3, atol=1e-3)


def test_nature_and_small_cnn_q_networks_on_frame_stacks():
    x = jnp.asarray(np.random.RandomState(1).randint(0, 256, (5, 4, 84, 84)), jnp.uint8)
    for torso, last in (("nature_cnn", 64), ("small_cnn", 32)):
        net = networks.QNetwork(num_actions=3, input_ndim=3, hidden=(512,), torso=torso)
        params = net.init(jax.random.PRNGKey(0), x)
        p = params["params"]
        assert p["ConvTorso_0"]["conv_2"]["kernel"].shape == (3, 3, last, last)
        assert p["mlp"]["dense_0"]["kernel"].shape == (7 * 7 * last, 512)  # 84x84 -> 7x7
        if torso == "small_cnn":  # the torsos share the code: apply one
            q = net.apply(params, x)
            assert q.shape == (5, 3)
            # uint8 levels and the same levels as floats give the same Q (inputs scaled to [0, 1])
            np.testing.assert_allclose(np.asarray(net.apply(params, x.astype(jnp.float32))), np.asarray(q), rtol=1e-5)
    with pytest.raises(ValueError, match="image observations"):
        networks.QNetwork(num_actions=3, input_ndim=2, torso="small_cnn").init(jax.random.PRNGKey(0), jnp.ones((1, 4, 8)))


# slow; the default run keeps the pixel env, the frame stacks and the CNN Q-networks
@pytest.mark.slow
def test_pixel_dqn_chunk_trains_from_uint8_frames():
    cfg = C.load_config(
        os.path.join(os.path.dirname(__file__), "..", "configs", "dqn_pixels_1v0.yaml"),
        [
            "train.num_envs=4",
            "algo.buffer_size=512",
            "algo.learning_starts=64",
            "algo.batch_size=8",
            "train.chunk_env_steps=192",
            "train.total_env_steps=384",
            "train.eval_episodes=4",
        ],
    )
    tr = make_train(cfg)
    assert tr.obs_shape == (84, 84)
    _, hp = tr.grid()
    runner = tr.batched("init")(jax.random.split(jax.random.PRNGKey(0), 1)[None], hp, None)
    runner, m = tr.batched("chunk")(runner, hp, None)
    m = jax.device_get(m)
    # the replay stores single uint8 frames (not float stacks) and the learner updated from them
    assert runner.buffer.data.obs.dtype == jnp.uint8 and runner.buffer.data.obs.shape[-2:] == (84, 84)
    assert runner.stack.dtype == jnp.uint8 and runner.stack.shape[-3:] == (4, 84, 84)
    assert int(m["updates"].sum()) > 0 and np.isfinite(m["loss"]).all()
    assert int(m["env_steps"].max()) == 192
