"""Gradient routing (the SAC-AE rule), shapes and checkpoint round trips of the agents."""

import copy
import hashlib
import io
import random

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from tensordict import TensorDict

from vasctk.algos import Batch, make_agent
from vasctk.config.compose import compose
from vasctk.config.validate import ConfigError
from vasctk.runs import checkpoint as ckpt

SMALL = ["obs.image_size=48", "algo.hidden_units=32", "algo.batch_size=8"]
CPU = torch.device("cpu")


def make_batch(shape, n_actions=None, action_dim=2, size=8, seed=0) -> Batch:
    g = torch.Generator().manual_seed(seed)
    if len(shape) == 3:
        obs = (torch.rand(size, *shape, generator=g) > 0.9).to(torch.uint8)
        nxt = (torch.rand(size, *shape, generator=g) > 0.9).to(torch.uint8)
    else:
        obs, nxt = torch.randn(size, *shape, generator=g), torch.randn(size, *shape, generator=g)
    if n_actions:
        action = F.one_hot(torch.randint(n_actions, (size,), generator=g), n_actions)
    else:
        action = torch.rand(size, action_dim, generator=g) * 2 - 1
    td = TensorDict(
        {
            "observation": obs,
            "action": action,
            ("next", "observation"): nxt,
            ("next", "reward"): torch.randn(size, 1, generator=g),
            ("next", "terminated"): torch.rand(size, 1, generator=g) > 0.8,
        },
        batch_size=[size],
    )
    return Batch.from_tensordict(td, CPU)


def grads_of(module):
    return [p.grad for p in module.parameters()]


def is_zero(grads):
    return all(g is None or torch.count_nonzero(g) == 0 for g in grads)


def dsac(extra=()):
    cfg = compose(["algo=dsac_ae", *SMALL, *extra])
    return make_agent(cfg.algo, (2, 48, 48), 10, CPU), cfg


def test_dsac_ae_policy_loss_never_reaches_the_encoder():
    agent, _ = dsac()
    b = make_batch((2, 48, 48), 10)
    _, h = agent.critic_losses(b)
    agent.actor_losses(h)["policy"].backward()
    assert is_zero(grads_of(agent.encoder))
    assert not is_zero(grads_of(agent.actor.policy))  # but it trains the policy head


@pytest.mark.parametrize("loss", ["critic", "reconstruction"])
def test_dsac_ae_critic_and_reconstruction_losses_train_the_encoder(loss):
    agent, _ = dsac()
    losses, _ = agent.critic_losses(make_batch((2, 48, 48), 10))
    losses[loss].backward()
    assert not is_zero(grads_of(agent.encoder))
    assert is_zero(grads_of(agent.actor.policy))


def test_dsac_ae_update_moves_encoder_and_heads_and_keeps_it_shared():
    agent, _ = dsac()
    enc0 = copy.deepcopy(agent.encoder.state_dict())
    target0 = copy.deepcopy(agent.target_encoder.state_dict())
    out = agent.update(make_batch((2, 48, 48), 10))
    assert {"critic", "reconstruction", "policy", "alpha_loss", "entropy", "alpha"} <= set(out)
    moved = [not torch.equal(enc0[k], v) for k, v in agent.encoder.state_dict().items()]
    assert any(moved)
    # one encoder object, seen by actor, critic path and decoder (not a copy per loss)
    assert agent.actor.encoder is agent.encoder
    # the target follows by EMA: moved, but by far less than the online encoder
    k = "head.0.weight"
    d_online = (agent.encoder.state_dict()[k] - enc0[k]).abs().max()
    d_target = (agent.target_encoder.state_dict()[k] - target0[k]).abs().max()
    assert 0 < d_target < d_online


def test_sac_discrete_has_no_decoder():
    cfg = compose(["algo=sac_discrete", *SMALL])
    agent = make_agent(cfg.algo, (2, 48, 48), 10, CPU)
    assert agent.decoder is None and "decoder" not in agent.modules
    out = agent.update(make_batch((2, 48, 48), 10))
    assert "reconstruction" not in out


def test_continuous_sac_on_images_routes_gradients_like_dsac_ae():
    cfg = compose(["algo=sac", "action=continuous", *SMALL])
    agent = make_agent(cfg.algo, (2, 48, 48), 2, CPU)
    losses, h = agent.critic_losses(make_batch((2, 48, 48)))
    agent.actor_losses(h)["policy"].backward()
    assert is_zero(grads_of(agent.encoder))
    agent.encoder.zero_grad()
    losses["critic"].backward()
    assert not is_zero(grads_of(agent.encoder))


def test_continuous_sac_updates_actor_every_other_step():
    cfg = compose(["algo=sac", "action=continuous", "obs=state", *SMALL])
    agent = make_agent(cfg.algo, (12,), 2, CPU)
    b = make_batch((12,))
    assert "policy" in agent.update(b)
    assert "policy" not in agent.update(b)
    assert "policy" in agent.update(b)
    a = agent.act(b.obs)
    assert a.shape == (8, 2) and a.abs().max() <= 1


def test_checkpoint_round_trip_continues_identically(tmp_path):
    agent, _ = dsac()
    b = make_batch((2, 48, 48), 10)
    for _ in range(3):
        agent.update(b)
    meta = {"algo": "dsac_ae", "obs_shape": [2, 48, 48], "action_size": 10}
    path = ckpt.save(tmp_path / "last.pt", agent, ckpt.Progress(env_steps=7, updates=3), meta)
    torch.manual_seed(123)
    expected = [agent.update(make_batch((2, 48, 48), 10, seed=s)) for s in (1, 2)]

    fresh, _ = dsac()
    blob = ckpt.read(path)
    ckpt.check_compatible(blob, meta, path)
    progress = ckpt.restore(blob, fresh)
    assert (progress.env_steps, progress.updates, fresh.updates) == (7, 3, 3)
    torch.manual_seed(123)
    got = [fresh.update(make_batch((2, 48, 48), 10, seed=s)) for s in (1, 2)]
    assert got == expected


def test_checkpoint_errors_name_the_problem(tmp_path):
    agent, _ = dsac()
    meta = {"algo": "dsac_ae", "obs_shape": [2, 48, 48], "action_size": 10}
    path = ckpt.save(tmp_path / "last.pt", agent, ckpt.Progress(), meta)
    with pytest.raises(ckpt.CheckpointError, match="obs_shape"):
        ckpt.check_compatible(ckpt.read(path), {**meta, "obs_shape": [2, 64, 64]}, path)
    with pytest.raises(ckpt.CheckpointError, match="no checkpoint"):
        ckpt.read(tmp_path / "missing.pt")
    broken = tmp_path / "broken.pt"
    broken.write_bytes(path.read_bytes()[:100])
    with pytest.raises(ckpt.CheckpointError, match="damaged"):
        ckpt.read(broken)
    old = tmp_path / "format1.pt"  # as vasctk wrote them before: numpy RNG state pickled
    torch.save({"format_version": 1, "meta": meta, "rng": {"numpy": np.random.get_state()}}, old)
    with pytest.raises(ckpt.CheckpointError, match="before format 2"):
        ckpt.read(old)
    other = make_agent(compose(["algo=sac_discrete", *SMALL]).algo, (2, 48, 48), 10, CPU)
    with pytest.raises(ValueError, match="another algorithm"):
        ckpt.restore(ckpt.read(path), other)


class _WritesAFile:
    """What a crafted checkpoint would smuggle in: unpickling it runs code."""

    def __init__(self, target: str) -> None:
        self.target = target

    def __reduce__(self):
        return (open, (self.target, "w"))


def test_a_checkpoint_that_would_run_code_is_refused_and_runs_nothing(tmp_path):
    target = tmp_path / "pwned"
    crafted = tmp_path / "best.pt"
    torch.save({"format_version": ckpt.FORMAT_VERSION, "meta": _WritesAFile(str(target))}, crafted)
    with pytest.raises(ckpt.CheckpointError, match="could run code"):
        ckpt.read(crafted)
    assert not target.exists()
    # the same object inside a payload whose digest matches: refused as well
    inner = io.BytesIO()
    torch.save({"meta": _WritesAFile(str(target)), "agent": {}, "progress": {}, "rng": {}}, inner)
    data = inner.getvalue()
    digest = hashlib.sha256(data).hexdigest()
    payload = torch.frombuffer(bytearray(data), dtype=torch.uint8)
    torch.save(
        {"format_version": ckpt.FORMAT_VERSION, "sha256": digest, "payload": payload}, crafted
    )
    with pytest.raises(ckpt.CheckpointError, match="could run code"):
        ckpt.read(crafted)
    assert not target.exists()


def test_a_checkpoint_with_changed_bytes_is_refused_by_its_digest(tmp_path):
    agent, _ = dsac()
    meta = {"algo": "dsac_ae", "obs_shape": [2, 48, 48], "action_size": 10}
    path = ckpt.save(tmp_path / "best.pt", agent, ckpt.Progress(), meta)
    raw = bytearray(path.read_bytes())
    middle = len(raw) // 2  # inside the payload's bytes: the file still unzips and unpickles
    raw[middle : middle + 400] = bytes(b ^ 0xFF for b in raw[middle : middle + 400])
    damaged = tmp_path / "damaged.pt"
    damaged.write_bytes(bytes(raw))
    with pytest.raises(ckpt.CheckpointError, match="SHA-256"):
        ckpt.read(damaged)


def test_a_checkpoint_restores_every_random_generator(tmp_path):
    agent, _ = dsac()
    meta = {"algo": "dsac_ae", "obs_shape": [2, 48, 48], "action_size": 10}
    random.seed(1), np.random.seed(2), torch.manual_seed(3)
    path = ckpt.save(tmp_path / "last.pt", agent, ckpt.Progress(), meta)
    expected = (random.random(), np.random.random(), np.random.normal(), torch.rand(1).item())
    random.seed(9), np.random.seed(9), torch.manual_seed(9)
    ckpt.restore(ckpt.read(path), dsac()[0])
    assert (random.random(), np.random.random(), np.random.normal(), torch.rand(1).item()) == (
        expected
    )


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["algo=dsac_ae", "obs=state"], "use obs=image"),
        (["algo=sac"], "use action=continuous"),
        (["algo=dsac_ae", "action=continuous"], "use action=discrete"),
        (["algo=dsac_ae"], "aux_loss='l2'"),
    ],
)
def test_algorithm_that_does_not_fit_obs_or_action_fails_clearly(overrides, message):
    from vasctk.algos import check_fit

    cfg = compose(overrides)
    if message == "aux_loss='l2'":  # composing refuses it first; a config built in code
        cfg.algo.aux_loss = "l2"  # still meets the algorithm's own check
    with pytest.raises(ValueError, match=message):
        check_fit(cfg.algo, cfg.obs.kind, cfg.action.kind)


def test_an_unknown_reconstruction_loss_is_refused_while_composing_with_the_choices():
    with pytest.raises(ConfigError, match=r"algo.aux_loss='l2' is unknown: use focal, ce or none"):
        compose(["algo=dsac_ae", "algo.aux_loss=l2"])


def test_actor_samples_actions_with_the_policys_probabilities():
    agent, _ = dsac()
    from vasctk.train.policy import make_collector_policy

    policy = make_collector_policy(agent, obs_ndim=3, random_steps=0).module
    with torch.no_grad():
        policy.actor.policy[-1].weight.zero_()
        policy.actor.policy[-1].bias.copy_(torch.linspace(0.0, 2.0, 10))
    obs = torch.zeros(4000, 2, 48, 48, dtype=torch.uint8)
    counts = torch.bincount(policy(obs).argmax(-1), minlength=10).float() / 4000
    expected = torch.linspace(0.0, 2.0, 10).softmax(-1)
    assert torch.allclose(counts, expected, atol=0.03)


def _same_start(extra):
    torch.manual_seed(0)
    cfg = compose(["algo=dsac_ae", *SMALL, "algo.batch_size=32", *extra])
    return make_agent(cfg.algo, (2, 64, 64), 10, CPU)


def test_bf16_losses_and_gradients_agree_with_fp32_on_a_fixed_batch():
    """algo.precision=bf16 runs the pixel networks in bfloat16 (8 mantissa bits): on the same
    weights and batch the losses agree with fp32 within 2 % and the encoder's gradients
    point the same way (cosine > 0.98 per tensor); a full update runs and stays finite."""
    fp32, bf16 = _same_start(["algo.precision=fp32"]), _same_start(["algo.precision=bf16"])
    assert torch.equal(fp32.encoder.head[0].weight, bf16.encoder.head[0].weight)
    b = make_batch((2, 64, 64), 10, size=32)
    grads = []
    for agent in (fp32, bf16):
        losses, _ = agent.critic_losses(b)
        (losses["critic"] + losses["reconstruction"]).backward()
        grads.append({k: p.grad.flatten() for k, p in agent.encoder.named_parameters()})
        losses = {k: v.item() for k, v in losses.items()}
        grads[-1]["losses"] = losses
    for k in ("critic", "reconstruction"):
        assert grads[1]["losses"][k] == pytest.approx(grads[0]["losses"][k], rel=0.02), k
    for k, g32 in grads[0].items():
        if k != "losses":
            assert F.cosine_similarity(g32, grads[1][k], dim=0) > 0.98, k
    out = bf16.update(b)
    assert all(torch.isfinite(v).all() for v in out.values())


def test_bf16_keeps_the_gradient_routing():
    agent, _ = dsac(["algo.precision=bf16"])
    b = make_batch((2, 48, 48), 10)
    losses, h = agent.critic_losses(b)
    assert h.dtype == torch.float32  # the losses read fp32 outputs
    agent.actor_losses(h)["policy"].backward()
    assert is_zero(grads_of(agent.encoder))
    agent.optimizers["actor"].zero_grad()
    losses, _ = agent.critic_losses(b)
    losses["reconstruction"].backward()
    assert not is_zero(grads_of(agent.encoder))
    assert all(p.dtype == torch.float32 for p in agent.encoder.parameters())  # fp32 masters


def test_unknown_precision_is_refused_with_the_choices():
    with pytest.raises(ConfigError, match=r"algo.precision=.fp8.*fp32, bf16 or auto"):
        dsac(["algo.precision=fp8"])


def test_auto_precision_takes_bf16_where_the_cpu_has_amx():
    agent, _ = dsac(["algo.precision=auto"])
    has_amx = getattr(torch.cpu, "_is_amx_tile_supported", lambda: False)()
    expected = "bf16" if has_amx and torch.backends.mkldnn.is_available() else "fp32"
    assert agent.encoder.precision == agent.decoder.precision == expected


def test_behaviour_cloning_reaches_the_encoder_only_when_asked():
    # two agents from the same weights, one update on the same batch with demonstrations:
    # their encoders end apart only by J_BC's gradient, and only when it is asked for
    b = make_batch((2, 48, 48), 10)
    b.demo = torch.arange(8) < 4
    encoders, outs = {}, {}
    for trains in (False, True):
        torch.manual_seed(0)
        agent, _ = dsac([f"algo.bc_trains_encoder={str(trains).lower()}", "algo.bc_weight=1"])
        outs[trains] = agent.update(b)
        encoders[trains] = agent.encoder.state_dict()
    assert "bc_encoder" in outs[True] and "bc_encoder" not in outs[False]
    assert any(not torch.equal(encoders[True][k], v) for k, v in encoders[False].items())
    # the policy head's own step is J(π) + J_BC on the detached embedding in both
    assert outs[True]["bc"].item() == pytest.approx(outs[False]["bc"].item(), rel=1e-5)


@pytest.mark.parametrize("precision", ["fp32", "bf16"])
def test_fused_encoder_gives_the_unfused_numbers(precision):
    """conv + ReLU as one oneDNN call (PixelEncoder.fused) is a faster way to the same
    embedding and the same gradients, in either precision. Where oneDNN has no bf16 kernels
    (a CPU without AVX-512, e.g. AMD Zen 3) the fused path falls back to the plain ops in
    bf16 instead of raising, which this checks there."""
    agent, _ = dsac([f"algo.precision={precision}"])
    fused, plain = agent.encoder, copy.deepcopy(agent.encoder)
    plain.fused = False
    obs = make_batch((2, 48, 48), 10).obs
    out = []
    for enc in (fused, plain):
        h = enc(obs)
        h.square().sum().backward()
        out.append((h.detach(), [p.grad.clone() for p in enc.parameters()]))
    assert torch.allclose(out[0][0], out[1][0], rtol=1e-5, atol=1e-6)
    for g_fused, g_plain in zip(out[0][1], out[1][1], strict=True):
        assert torch.allclose(g_fused, g_plain, rtol=1e-4, atol=1e-5)


def test_up_conv_is_conv_transpose_with_a_faster_backward():
    """The decoder's UpConv: ConvTranspose2d's outputs and gradients (input, weight, bias),
    with the backward computed through the convolution it transposes."""
    from vasctk.algos.pixels import UpConv

    torch.manual_seed(0)
    up = UpConv(8, 4, 3, stride=2, output_padding=1)
    ref = torch.nn.ConvTranspose2d(8, 4, 3, stride=2, output_padding=1)
    ref.load_state_dict(up.state_dict())
    x = torch.randn(3, 8, 11, 11)
    results = []
    for layer in (up, ref):
        xi = x.clone().requires_grad_()
        y = layer(xi)
        (y * torch.linspace(-1, 1, y.numel()).view_as(y)).sum().backward()
        results.append((y.detach(), xi.grad, layer.weight.grad, layer.bias.grad))
    assert results[0][0].shape == (3, 4, 24, 24)
    for a, b in zip(*results, strict=True):
        assert torch.allclose(a, b, rtol=1e-5, atol=1e-5)
