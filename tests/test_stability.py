"""The learning-stability options: n-step targets, Huber critic, reward scale, the running
normaliser, the no-refund wrong-branch shaping, and what an image shows of the tip's heading."""

import itertools

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from vasctk.algos import discrete_sac as ds
from vasctk.algos import make_agent
from vasctk.algos.networks import RunningNorm
from vasctk.algos.returns import n_step_targets
from vasctk.config.compose import compose
from vasctk.env.make import make_env
from vasctk.env.rewards import make_reward
from vasctk.env.visibility import heading_visibility
from vasctk.runs import checkpoint as ckpt

from .test_agents import CPU, make_batch
from .test_rewards import info


def transitions(rewards, terminated, truncated=None):
    n = len(rewards)
    truncated = truncated or [0] * n
    done = [a or b for a, b in zip(terminated, truncated, strict=True)]
    return TensorDict(
        {
            "observation": torch.arange(n, dtype=torch.float32)[:, None],
            ("next", "observation"): torch.arange(1, n + 1, dtype=torch.float32)[:, None],
            ("next", "reward"): torch.tensor(rewards, dtype=torch.float32)[:, None],
            ("next", "terminated"): torch.tensor(terminated, dtype=torch.bool)[:, None],
            ("next", "done"): torch.tensor(done, dtype=torch.bool)[:, None],
        },
        batch_size=[n],
    )


def test_n_step_targets_by_hand():
    # episode ends (terminated) after step 2; steps 3-5 are the next episode, cut by the batch
    td = n_step_targets(transitions([1, 2, 3, 4, 5, 6], [0, 0, 1, 0, 0, 0]), n=3, gamma=0.5)
    assert td["next", "reward"].squeeze(-1).tolist() == [
        1 + 0.5 * 2 + 0.25 * 3,  # three steps, the last one terminal
        2 + 0.5 * 3,  # stops at the episode's end
        3,
        4 + 0.5 * 5 + 0.25 * 6,
        5 + 0.5 * 6,  # the batch ends: a 2-step target
        6,
    ]
    # bootstrap from the observation k steps on, with γ^k, unless that step was terminal
    assert td["next", "observation"].squeeze(-1).tolist() == [3, 3, 3, 6, 6, 6]
    assert td["next", "terminated"].squeeze(-1).tolist() == [True, True, True, False] + [False] * 2
    assert td["next", "discount"].squeeze(-1).tolist() == [0.125, 0.25, 0.5, 0.125, 0.25, 0.5]


def test_n_step_target_bootstraps_through_a_truncation():
    td = n_step_targets(transitions([1, 1, 1, 1], [0, 0, 0, 0], [0, 1, 0, 0]), n=3, gamma=0.9)
    # the time limit at step 1 ends the sum there, but it is no terminal: it bootstraps
    assert td["next", "reward"][0].item() == pytest.approx(1.9)
    assert td["next", "discount"][0].item() == pytest.approx(0.81)
    assert not td["next", "terminated"][0].item()
    assert td["next", "observation"][0].item() == 2


def test_n_step_one_is_the_one_step_target():
    td = n_step_targets(transitions([1, 2, 3], [0, 0, 1]), n=1, gamma=0.99)
    assert td["next", "reward"].squeeze(-1).tolist() == [1, 2, 3]
    assert td["next", "discount"].squeeze(-1).tolist() == pytest.approx([0.99] * 3)


def test_n_step_discount_enters_the_critic_loss():
    q = (torch.tensor([0.0]), torch.tensor([0.0]))
    y_paper = ds.critic_loss(q, torch.tensor([1.0]), torch.tensor([1.0]), torch.tensor([2.0]), 0.5)
    y_k = ds.critic_loss(
        q, torch.tensor([1.0]), torch.tensor([1.0]), torch.tensor([2.0]), torch.tensor([0.25])
    )
    assert y_paper.item() == pytest.approx(2 * (1 + 0.5 * 2) ** 2)
    assert y_k.item() == pytest.approx(2 * (1 + 0.25 * 2) ** 2)


def test_huber_critic_is_linear_beyond_one():
    q, y = torch.tensor([0.0, 0.0]), torch.tensor([0.5, 10.0])
    assert ds.td_error_loss(q, y, "huber").item() == pytest.approx((0.5 * 0.25 + 9.5) / 2)
    assert ds.td_error_loss(q, y, "mse").item() == pytest.approx((0.25 + 100) / 2)
    with pytest.raises(ValueError, match=r"algo\.critic_loss"):
        ds.td_error_loss(q, y, "l3")


def test_reward_scale_scales_the_learned_values():
    cfg = compose(["algo=sac_discrete", "obs=state", "algo.hidden_units=16", "algo.batch_size=8"])
    b = make_batch((15,), 10)
    losses = []
    for scale in (1.0, 0.01):
        torch.manual_seed(0)
        cfg.algo.reward_scale = scale
        agent = make_agent(cfg.algo, (15,), 10, CPU)
        b.reward = torch.full_like(b.reward, 100.0)
        losses.append(agent.critic_losses(b)[0]["critic"].item())
    assert losses[1] < losses[0] / 1000  # (100 - Q)² against (1 - Q)², Q ≈ 0 at the start


def test_running_norm_matches_the_data_and_survives_a_checkpoint(tmp_path):
    norm = RunningNorm(3)
    data = torch.randn(1000, 3) * torch.tensor([0.02, 1.0, 28.0]) + torch.tensor([1.0, 0, -5])
    for chunk in data.split(37):
        norm.update(chunk)
    assert torch.allclose(norm.mean, data.mean(0), atol=1e-4)
    assert torch.allclose(norm.var, data.var(0, unbiased=False), rtol=1e-3)
    z = norm(data)
    assert torch.allclose(z.std(0), torch.ones(3), atol=0.01)

    cfg = compose(["algo=sac_discrete", "obs=state", "algo.normalize_obs=true"])
    agent = make_agent(cfg.algo, (15,), 10, CPU)
    agent.observe(torch.randn(500, 15) * 7 + 3)
    # the target network reads its inputs on the same scale
    assert torch.equal(agent.target_encoder.normalizer.mean, agent.encoder.normalizer.mean)
    meta = {"algo": "sac_discrete", "obs_shape": [15], "action_size": 10}
    path = ckpt.save(tmp_path / "last.pt", agent, ckpt.Progress(), meta)
    fresh = make_agent(cfg.algo, (15,), 10, CPU)
    assert fresh.encoder.normalizer.count.item() == 0
    ckpt.restore(ckpt.read(path), fresh)
    assert fresh.encoder.normalizer.count.item() == 500
    assert torch.equal(fresh.encoder.normalizer.mean, agent.encoder.normalizer.mean)
    obs = torch.randn(4, 15)
    assert torch.equal(fresh.act(obs), agent.act(obs))


def test_normaliser_statistics_do_not_move_with_gradients():
    cfg = compose(["algo=sac_discrete", "obs=state", "algo.normalize_obs=true"])
    cfg.algo.batch_size = 8
    agent = make_agent(cfg.algo, (15,), 10, CPU)
    agent.observe(torch.randn(100, 15))
    before = agent.encoder.normalizer.mean.clone()
    agent.update(make_batch((15,), 10))
    assert torch.equal(agent.encoder.normalizer.mean, before)


def in_and_out(reward):
    """A scripted trajectory that enters a wrong branch and comes back, four times, at the
    same distance to the target: it goes nowhere."""
    on, off = info(d_px=80, on_path=True), info(d_px=80, on_path=False)
    steps = [on] + [off, on] * 4
    return sum(reward(a, b)[0] for a, b in itertools.pairwise(steps))


def test_paper_reward_makes_going_in_and_out_free_and_shaped_does_not():
    assert in_and_out(make_reward(compose(["reward=full"]).reward, 7e-4)) == 0.0
    assert in_and_out(make_reward(compose(["reward=shaped"]).reward, 7e-4)) == -4 * 20.0


@pytest.mark.parametrize("phantom,insertion,size", [("fork", 14.0, 64), ("fig1", 25.0, 140)])
def test_tip_marker_makes_the_heading_visible(phantom, insertion, size):
    """Rolling the tip turns its in-plane heading by ±44°. With the paper's one-pixel wire
    some headings 20° apart differ by at most 2 pixels (at 64 px on the fork, by none); a
    6 px marker along the tip's heading changes at least 8 between any two such headings."""
    measured = {}
    for marker in (0, 6):
        cfg = compose(
            [f"phantom={phantom}", f"obs.image_size={size}", f"obs.tip_marker_px={marker}"]
        )
        env = make_env(cfg)
        vis = heading_visibility(env, insertion)
        env.close()
        assert vis.heading_span_deg > 80
        measured[marker] = vis.pixel_change(20.0)
    assert measured[0].min() <= 2
    assert measured[6].min() >= 8
    assert np.median(measured[6]) > np.median(measured[0])


def test_frames_stack_the_previous_wire_image():
    cfg = compose(["phantom=fork", "obs.image_size=48", "obs.frames=2"])
    env = make_env(cfg)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (3, 48, 48)
    assert np.array_equal(obs[1], obs[2])  # the first frame stands in for the one before
    prev = obs[1]
    obs = env.step(0).observation
    assert np.array_equal(obs[2], prev) and not np.array_equal(obs[1], prev)
    obs, _ = env.reset(seed=1)
    assert np.array_equal(obs[1], obs[2])  # a new episode starts a new history
    env.close()
    agent = make_agent(compose(["algo=dsac_ae", "obs.frames=2"]).algo, (3, 48, 48), 10, CPU)
    assert agent.decoder(agent.encoder(torch.zeros(1, 3, 48, 48))).shape == (1, 3, 48, 48)


def test_signed_state_features_tell_left_from_right():
    from vasctk.env.spaces import SIGNED_FEATURES, STATE_FEATURES
    from vasctk.physics.backend import StartState

    thesis = make_env(compose(["phantom=fork", "obs=state"]))
    assert thesis.observation_shape == (len(STATE_FEATURES),)
    thesis.close()
    env = make_env(compose(["phantom=fork", "obs=state", "obs.signed_features=true"]))
    assert env.observation_shape == (len(STATE_FEATURES) + len(SIGNED_FEATURES),)
    k = len(STATE_FEATURES)
    features = {}
    for roll in (0.0, 180.0):  # the tip's heading turned to one side, then the other
        tel = env.backend.reset(StartState(insertion=14.0, rotation=np.radians(roll)))
        env.observe.reset()
        features[roll] = env.observe(tel, env.tracker.query(tel, 0.0), np.zeros(2))
    left, right = features[0.0], features[180.0]
    # the thesis's alignment is the same both ways; the signed heading error is not
    assert abs(left[4] - right[4]) < 0.05
    assert left[k] * right[k] < 0 and abs(left[k]) > 0.3
    env.close()


def test_state_frames_stack_the_previous_feature_vectors():
    env = make_env(compose(["phantom=fork", "obs=state", "obs.signed_features=true",
                            "obs.frames=3"]))  # fmt: skip
    one = len(env.observe.names) // 3
    assert env.observation_shape == (3 * one,)
    first, _ = env.reset(seed=0)
    # at the start the earlier slots repeat the first vector
    np.testing.assert_array_equal(first[one : 2 * one], first[:one])
    np.testing.assert_array_equal(first[2 * one :], first[:one])
    second = env.step(0).observation
    third = env.step(1).observation
    np.testing.assert_array_equal(second[one : 2 * one], first[:one])
    np.testing.assert_array_equal(third[one : 2 * one], second[:one])
    np.testing.assert_array_equal(third[2 * one :], first[:one])
    again, _ = env.reset(seed=0)  # a new episode forgets the last one's features
    np.testing.assert_array_equal(again, first)
    env.close()


def test_cpu_budget_trains_image_learners_with_the_recipe_that_solved_fig1():
    # budget=cpu picks conf/budget_recipe/cpu_<algo>_<obs>.yaml and budget_phantom/cpu_<phantom>
    fig5 = {
        a: compose(["experiment=paper_fig5", "budget=cpu", f"algo={a}"])
        for a in ("dsac_ae", "sac_discrete")
    }
    for cfg in fig5.values():
        assert cfg.train.prefill == "expert:20" and cfg.algo.bc_trains_encoder
        assert cfg.algo.bc_weight == 1.0
        assert cfg.env.end_on_unsafe and cfg.reward.name == "full"  # the study's reward stays
    assert fig5["dsac_ae"].algo.aux_loss == "focal" and fig5["sac_discrete"].algo.aux_loss == "none"
    # the study's own settings are the paper's, not the recipe's
    paper = compose(["experiment=paper_fig5"])
    assert not paper.train.prefill and not paper.algo.bc_trains_encoder
    assert paper.algo.bc_weight == 0
    # fig8's expert jams in its tortuous trunk: at budget=cpu a jam does not end the episode
    assert not compose(["experiment=paper_fig8", "budget=cpu"]).env.end_on_unsafe
    # a learner without a recipe (the thesis's SAC on path features) keeps its own settings
    thesis = compose(["experiment=thesis_split", "budget=cpu"])
    assert not thesis.train.prefill and thesis.algo.bc_weight == 0
