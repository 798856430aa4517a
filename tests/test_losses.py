"""Loss arithmetic against hand computation (DSAC-AE Eq. 1, 5-8; thesis Eq. 2.7-2.12)."""

import math

import pytest
import torch
import torch.nn.functional as F

from vasctk.algos import continuous_sac as cs
from vasctk.algos import discrete_sac as ds
from vasctk.algos import ema_update
from vasctk.algos.networks import FlatEncoder, GaussianActor

PI = torch.tensor([[0.5, 0.25, 0.25]])
LOG_PI = PI.log()
Q = torch.tensor([[1.0, 2.0, 4.0]])
ALPHA = torch.tensor(0.5)


def test_soft_value_eq5():
    # V = Σ π (Q̄ − α log π) = 0.5(1 − 0.5 ln .5) + 0.25(2 − 0.5 ln .25) + 0.25(4 − 0.5 ln .25)
    hand = 0.5 * (1 - 0.5 * math.log(0.5)) + 0.25 * (2 - 0.5 * math.log(0.25))
    hand += 0.25 * (4 - 0.5 * math.log(0.25))
    assert ds.soft_value(PI, LOG_PI, Q, ALPHA).item() == pytest.approx(hand)


def test_critic_loss_eq1_sums_twins():
    reward = torch.tensor([1.0, 0.0])
    not_terminal = torch.tensor([1.0, 0.0])  # the second transition ends the episode
    v_next = torch.tensor([2.0, 100.0])
    q1, q2 = torch.tensor([3.0, 1.0]), torch.tensor([2.0, 0.0])
    # y = [1 + 0.9*2, 0] = [2.8, 0]
    hand = ((3 - 2.8) ** 2 + 1**2) / 2 + ((2 - 2.8) ** 2 + 0**2) / 2
    got = ds.critic_loss((q1, q2), reward, not_terminal, v_next, gamma=0.9)
    assert got.item() == pytest.approx(hand)


def test_policy_loss_eq6():
    hand = sum(
        p * (0.5 * math.log(p) - q) for p, q in zip([0.5, 0.25, 0.25], [1, 2, 4], strict=True)
    )
    assert ds.policy_loss(PI, LOG_PI, Q, ALPHA).item() == pytest.approx(hand)


def test_alpha_loss_eq7_and_its_gradient_sign():
    log_alpha = torch.tensor(math.log(0.5), requires_grad=True)
    entropy = -(0.5 * math.log(0.5) + 2 * 0.25 * math.log(0.25))  # 1.0397
    target = 2.0  # above the policy's entropy: α must grow
    loss = ds.alpha_loss(log_alpha, PI, LOG_PI, target)
    assert loss.item() == pytest.approx(0.5 * entropy - 0.5 * target)
    loss.backward()
    assert log_alpha.grad.item() < 0  # gradient descent raises α


def test_focal_loss_eq8_on_one_pixel():
    p = 0.8
    logits = torch.tensor([math.log(p / (1 - p)), math.log(p / (1 - p))])
    target = torch.tensor([1.0, 0.0])
    tau = 2.0
    fg = -((1 - p) ** tau) * math.log(p)  # a foreground pixel predicted 0.8
    bg = -(p**tau) * math.log(1 - p)  # a background pixel predicted 0.8
    assert ds.focal_loss(logits, target, tau).item() == pytest.approx((fg + bg) / 2, rel=1e-5)


def test_focal_loss_tau0_is_cross_entropy():
    g = torch.Generator().manual_seed(0)
    logits = torch.randn(4, 2, 8, 8, generator=g)
    target = (torch.rand(4, 2, 8, 8, generator=g) > 0.9).float()
    assert ds.focal_loss(logits, target, 0.0).item() == pytest.approx(
        ds.cross_entropy_loss(logits, target).item(), rel=1e-6
    )
    # easy pixels count less: the focal loss is below cross-entropy for τ > 0
    assert ds.focal_loss(logits, target, 2.0) < ds.cross_entropy_loss(logits, target)


def test_continuous_sac_losses_by_hand():
    r, nt = torch.tensor([1.0, 2.0]), torch.tensor([1.0, 0.0])
    q_next, logp_next = torch.tensor([3.0, 5.0]), torch.tensor([-1.0, -2.0])
    y = cs.td_target(r, nt, q_next, logp_next, torch.tensor(0.2), gamma=0.9)
    assert y.tolist() == pytest.approx([1 + 0.9 * (3 + 0.2), 2.0])
    q = (torch.tensor([4.0, 2.0]), torch.tensor([4.5, 1.0]))
    hand = ((4 - y[0]) ** 2 + 0) / 2 + ((4.5 - y[0]) ** 2 + 1) / 2
    assert cs.critic_loss(q, y).item() == pytest.approx(hand.item())
    logp, qmin = torch.tensor([-1.0, 0.5]), torch.tensor([2.0, 3.0])
    assert cs.actor_loss(logp, qmin, torch.tensor(0.2)).item() == pytest.approx(
        ((0.2 * -1 - 2) + (0.2 * 0.5 - 3)) / 2
    )
    log_alpha = torch.tensor(math.log(0.2))
    assert cs.temperature_loss(log_alpha, logp, -2.0).item() == pytest.approx(
        ((-0.2 * -1 + 0.2 * 2) + (-0.2 * 0.5 + 0.2 * 2)) / 2
    )


def test_tanh_gaussian_log_prob_matches_torch_distributions():
    torch.manual_seed(0)
    actor = GaussianActor(FlatEncoder(3), action_dim=2, hidden=16, layers=2)
    h = torch.randn(5, 3)
    torch.manual_seed(1)
    a, logp, _ = actor.sample(h)
    mean, log_std = actor.dist_params(h)
    dist = torch.distributions.TransformedDistribution(
        torch.distributions.Normal(mean, log_std.exp()),
        [torch.distributions.TanhTransform(cache_size=1)],
    )
    ref = dist.log_prob(a.clamp(-1 + 1e-6, 1 - 1e-6)).sum(-1)
    assert torch.allclose(logp, ref, atol=2e-3)


def test_ema_update_arithmetic():
    src, tgt = torch.nn.Linear(2, 1), torch.nn.Linear(2, 1)
    with torch.no_grad():
        src.weight.fill_(1.0)
        tgt.weight.fill_(0.0)
    ema_update(tgt, src, 0.1)
    assert torch.allclose(tgt.weight, torch.full_like(tgt.weight, 0.1))
    ema_update(tgt, src, 0.1)  # 0.1 + 0.1 (1 − 0.1) = 0.19
    assert torch.allclose(tgt.weight, torch.full_like(tgt.weight, 0.19))
    assert F.mse_loss(src.weight, torch.ones_like(src.weight)) == 0  # the source is untouched


@pytest.mark.parametrize("chunk", [1 << 18, 3 * 16 * 16])  # one chunk; one image a chunk
def test_focal_loss_matches_eq8_written_out_on_binary_images_values_and_gradients(
    chunk, monkeypatch
):
    monkeypatch.setattr(ds._FocalLoss, "CHUNK", chunk)
    g = torch.Generator().manual_seed(1)
    logits = (3 * torch.randn(4, 3, 16, 16, generator=g)).requires_grad_(True)
    target = (torch.rand(4, 3, 16, 16, generator=g) > 0.9).float()
    # the uint8 observation itself, laid out as the decoder's channels-last logits, serves
    # as the target as well as a float one
    observation = target.to(torch.uint8).contiguous(memory_format=torch.channels_last)
    for tau in (0.0, 0.5, 2.0, 3.0):
        p = torch.sigmoid(logits)
        eq8 = (
            -target * (1 - p).pow(tau) * torch.log(p) - (1 - target) * p.pow(tau) * torch.log(1 - p)
        ).mean()
        (g_eq8,) = torch.autograd.grad(eq8, logits)
        for t in (target, observation):
            fast = ds.focal_loss(logits, t, tau)
            (g_fast,) = torch.autograd.grad(fast, logits)
            assert fast.item() == pytest.approx(eq8.item(), rel=1e-5)
            assert torch.allclose(g_fast, g_eq8, rtol=1e-4, atol=1e-9)


def test_behaviour_cloning_on_the_marked_rows_of_a_batch_is_the_mean_over_those_rows():
    """The mask weights rows instead of indexing them (no host sync on a GPU): the same J_BC
    as on the selected rows alone, and zero, not NaN, for a batch without demonstrations."""
    g = torch.Generator().manual_seed(0)
    log_pi = torch.randn(8, 10, generator=g).log_softmax(-1)
    action = F.one_hot(torch.randint(10, (8,), generator=g), 10).float()
    mean_action, target = torch.randn(8, 2, generator=g), torch.randn(8, 2, generator=g)
    demo = torch.tensor([1, 0, 1, 1, 0, 0, 1, 0], dtype=torch.bool)
    assert ds.behaviour_cloning_loss(log_pi, action, demo).item() == pytest.approx(
        ds.behaviour_cloning_loss(log_pi[demo], action[demo]).item(), rel=1e-6
    )
    assert cs.behaviour_cloning_loss(mean_action, target, demo).item() == pytest.approx(
        cs.behaviour_cloning_loss(mean_action[demo], target[demo]).item(), rel=1e-6
    )
    none = torch.zeros(8, dtype=torch.bool)
    assert ds.behaviour_cloning_loss(log_pi, action, none).item() == 0.0
