"""Recordings: bit-for-bit replay, reward recomputation, crash safety, damaged files."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from vasctk.config.compose import compose
from vasctk.env.make import make_env
from vasctk.evaluation.policies import scripted
from vasctk.evaluation.recorder import record
from vasctk.recordings import Recording, RecordingError

from .conftest import slow, vasctk

BASE = ["env.max_steps=40", "obs.image_size=64"]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec") / "fig1"
    cfg = compose([*BASE, "reward=full"])
    record(cfg, out, scripted("random", True, seed=0), episodes=3, progress=False)
    return out


def replay_env(path, *extra):
    return make_env(compose([*BASE, "backend=replay", f"backend.path={path}", *extra]))


def test_replay_gives_back_observations_rewards_and_telemetry_bit_for_bit(recording):
    rec = Recording(recording)
    env = replay_env(recording, "reward=full")
    for k in range(len(rec)):
        a = rec.episode(k).arrays
        obs, _ = env.reset()
        assert np.array_equal(obs, a["obs"][0])
        for t in range(len(a["reward"])):
            res = env.step(int(a["action"][t]))
            assert np.array_equal(res.observation, a["obs"][t + 1])
            assert res.reward == a["reward"][t]
            assert np.array_equal(env.telemetry.tip, a["tip"][t + 1])
            assert env.telemetry.force == a["force"][t + 1]
            assert res.info["replay_agree"] == 1.0
            assert (res.terminated, res.truncated) == (a["terminated"][t], a["truncated"][t])
        assert res.terminated or res.truncated


def test_rewards_recomputed_under_another_preset_match_live_pybullet(recording):
    rec = Recording(recording)
    replay = replay_env(recording, "reward=dense")
    live = make_env(compose([*BASE, "reward=dense"]))
    for k in range(len(rec)):
        a = rec.episode(k).arrays
        replay.reset()
        live.reset(seed=k)  # `record` seeds episode k with seed + k (seed=0)
        for t in range(len(a["reward"])):
            r_replay = replay.step(int(a["action"][t])).reward
            r_live = live.step(int(a["action"][t])).reward
            assert r_replay == pytest.approx(r_live, abs=1e-9)


def test_strict_replay_ends_at_the_first_disagreement(recording):
    a = Recording(recording).episode(0).arrays
    env = replay_env(recording, "backend.on_mismatch=strict")
    env.reset()
    other = (int(a["action"][0]) + 1) % 10
    res = env.step(other)
    assert res.truncated and res.info["replay_agree"] == 0.0
    follow = replay_env(recording)
    follow.reset()
    res = follow.step(other)
    assert not res.truncated and res.info["replay_agree"] == 0.0
    assert np.array_equal(res.observation, a["obs"][1])  # the recording, not the agent


def test_record_cli_info_and_check(recording, tmp_path):
    out = tmp_path / "cli"
    res = vasctk("record", "policy=forward", "episodes=2", *BASE, f"out={out}")
    assert res.returncode == 0, res.stderr[-2000:]
    info = vasctk("record", "info", str(out))
    assert info.returncode == 0
    summary = json.loads(info.stdout)
    assert (
        summary["episodes"] == 2 and summary["phantom"] == "fig1" and summary["format_version"] == 1
    )
    assert vasctk("record", "check", str(out)).returncode == 0


def test_sigkill_mid_episode_keeps_earlier_episodes_and_reports_the_partial_one(tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-m", "vasctk.cli", "record", "policy=forward_turning", "episodes=1000",
         "env.max_steps=150", f"out={out}"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline = time.time() + slow(120)
    while time.time() < deadline and not mid_episode(out):
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=slow(30))
    rec = Recording(out)
    assert len(rec) >= 2
    for k in range(len(rec)):
        assert rec.episode(k).steps > 0  # intact, checksums hold
    problems = rec.check()
    assert len(problems) == 1 and "interrupted episode" in problems[0]
    res = vasctk("record", "check", str(out))
    assert res.returncode == 1 and "interrupted episode" in res.stdout + res.stderr
    # recording again into the crashed folder: the numbering and the seeds go on, the
    # interrupted episode's log is left as it was
    (partial,) = out.glob("*.partial")
    logged = partial.read_text()
    before = len(rec)
    cfg = compose(["env.max_steps=150"])
    record(cfg, out, scripted("forward_turning", True), episodes=1, progress=False)
    again = Recording(out)
    assert len(again) == before + 1
    assert again.index[-1]["episode"] == int(partial.name[3:9]) + 1
    assert partial.read_text() == logged
    new, first = again.episode(before).arrays, again.episode(0).arrays
    assert not np.array_equal(new["insertion"][:1], first["insertion"][:1])  # another seed


def mid_episode(out) -> bool:
    """Two episodes finished and a third one has logged steps."""
    index = out / "index.jsonl"
    if not index.exists() or len(index.read_text().splitlines()) < 2:
        return False
    try:
        return any(p.stat().st_size > 0 for p in out.glob("*.partial"))
    except FileNotFoundError:  # the episode ended between glob and stat
        return False


def test_damaged_recordings_name_the_file_and_episode(recording, tmp_path):
    import shutil

    bad = tmp_path / "bad"
    shutil.copytree(recording, bad)
    f = bad / "ep_000001.npz"
    data = bytearray(f.read_bytes())
    data[len(data) // 2] ^= 0xFF
    f.write_bytes(bytes(data))
    with pytest.raises(RecordingError, match=r"episode 1: .*ep_000001.npz is corrupted"):
        Recording(bad).episode(1)
    f2 = bad / "ep_000002.npz"
    f2.write_bytes(f2.read_bytes()[:500])
    with pytest.raises(RecordingError, match=r"episode 2: .*truncated"):
        Recording(bad).episode(2)
    # replay skips the damaged episodes with a warning and goes on with the good one
    env = replay_env(bad)
    for _ in range(3):
        env.reset()
    assert env.backend.skipped >= 2
    meta = json.loads((bad / "meta.json").read_text())
    (bad / "meta.json").write_text(json.dumps({**meta, "format_version": 99}))
    with pytest.raises(RecordingError, match="format version 99"):
        Recording(bad)
    with pytest.raises(RecordingError, match="does not exist"):
        Recording(tmp_path / "nowhere")


def test_replay_refuses_a_recording_of_another_phantom_or_action_space(recording):
    with pytest.raises(RecordingError, match="phantom=fig1"):
        replay_env(recording, "phantom=fig8")
    with pytest.raises(RecordingError, match="action=discrete"):
        replay_env(recording, "action=continuous")


def test_prefill_loads_the_recorded_transitions_and_skips_a_damaged_episode(recording, tmp_path):
    import shutil

    import torch

    from vasctk.train.trainer import Trainer

    rec = Recording(recording)
    overrides = [*BASE, "reward=full", "experiment=smoke_train", "phantom=fig1",
                 "obs.image_size=64", "train.eval_every=0", "algo.pretrain_ae_steps=5"]  # fmt: skip
    trainer = Trainer(compose([*overrides, f"train.prefill={recording}"]), tmp_path / "run")
    steps = [rec.episode(k).steps for k in range(len(rec))]
    assert len(trainer.buffer) == sum(steps)
    stored = trainer.buffer.storage[: steps[0]]
    a = rec.episode(0).arrays
    assert torch.equal(stored["observation"], torch.as_tensor(a["obs"][:-1]))
    assert torch.equal(stored["next", "observation"], torch.as_tensor(a["obs"][1:]))
    assert torch.allclose(stored["next", "reward"][:, 0].double(), torch.as_tensor(a["reward"]))
    assert torch.equal(stored["action"].argmax(-1), torch.as_tensor(a["action"]))

    bad = tmp_path / "bad"
    shutil.copytree(recording, bad)
    (bad / "ep_000001.npz").write_bytes(b"not an npz")
    trainer = Trainer(compose([*overrides, f"train.prefill={bad}"]), tmp_path / "run2")
    assert len(trainer.buffer) == steps[0] + steps[2]  # the damaged episode skipped
    df = trainer.metrics.frame()
    skipped = df[(df.phase == "prefill") & (df.metric == "skipped_episodes")].value
    assert skipped.iloc[0] == 1


def test_eval_on_replay_reports_agreement_with_the_recorded_actions(recording):
    from vasctk.evaluation.episodes import run_episode

    env = replay_env(recording)
    forward = run_episode(env, scripted("forward", True), seed=0)
    a = Recording(recording).episode(0).arrays
    expected = np.mean(a["action"][: forward.steps] == 0)
    assert forward.action_agreement == pytest.approx(expected)


def test_demonstrations_keep_their_own_buffer_and_share_of_each_batch(recording, tmp_path):
    from vasctk.algos import discrete_sac as ds
    from vasctk.train.trainer import Trainer

    rec = Recording(recording)
    n = sum(rec.episode(k).steps for k in range(len(rec)))
    overrides = [*BASE, "reward=full", "experiment=smoke_train", "phantom=fig1",
                 "obs.image_size=64", "train.eval_every=0", "algo.demo_fraction=0.25",
                 "algo.bc_weight=1.0",
                 "algo.batch_size=16", f"train.prefill={recording}"]  # fmt: skip
    trainer = Trainer(compose(overrides), tmp_path / "run")
    assert len(trainer.demo_buffer) == n and len(trainer.buffer) == 0
    # new experience goes to the replay buffer only; a batch is 3/4 own, 1/4 demonstrations
    trainer.buffer.extend(trainer.demo_buffer.storage[:n])
    batch = trainer.replay.sample()
    assert batch.obs.shape[0] == 16 and int(batch.demo.sum()) == 4
    assert bool(batch.demo[-4:].all())
    # the behaviour-cloning term is −log π(a_demo|o) on the demonstrations alone
    h = trainer.agent.encoder(batch.obs)
    losses = trainer.agent.actor_losses(h, batch)
    log_pi = trainer.agent.actor.policy(h.detach()).log_softmax(-1)
    hand = ds.behaviour_cloning_loss(log_pi[batch.demo], batch.action[batch.demo].float())
    assert losses["bc"].item() == pytest.approx(hand.item(), rel=1e-5)
    assert "bc" not in trainer.agent.actor_losses(h, None)
    trainer.metrics.close()


def test_prefill_expert_records_demonstrations_once_and_refuses_a_bad_count(tmp_path):
    from vasctk.train.trainer import Trainer, TrainingError

    overrides = [*BASE, "experiment=smoke_train", "phantom=fork", "obs=state", "algo=sac_discrete",
                 "env.max_steps=60", "train.eval_every=0", "algo.demo_fraction=0.25",
                 "train.prefill=expert:2"]  # fmt: skip
    trainer = Trainer(compose(overrides), tmp_path / "run")
    demos = Recording(tmp_path / "run" / "demonstrations")
    assert len(demos) == 2 and demos.meta["phantom"]["name"] == "fork"
    assert len(trainer.demo_buffer) == sum(demos.episode(k).steps for k in range(2))
    trainer.metrics.close()
    # the same run directory, resumed: the demonstrations are read again, not re-recorded
    mtime = (tmp_path / "run" / "demonstrations" / "index.jsonl").stat().st_mtime_ns
    again = Trainer(compose(overrides), tmp_path / "run")
    assert (tmp_path / "run" / "demonstrations" / "index.jsonl").stat().st_mtime_ns == mtime
    again.metrics.close()
    with pytest.raises(TrainingError, match=r"train\.prefill=expert:20"):
        Trainer(compose([*overrides[:-1], "train.prefill=expert:many"]), tmp_path / "run3")


def _copy(recording, tmp_path, name):
    import shutil

    dest = tmp_path / name
    shutil.copytree(recording, dest)
    return dest


def test_record_check_finds_what_a_checksum_cannot(recording, tmp_path):
    import hashlib
    import io

    no_index = _copy(recording, tmp_path, "no_index")
    (no_index / "index.jsonl").unlink()
    assert any("no index.jsonl" in p for p in Recording(no_index).check())

    torn = _copy(recording, tmp_path, "torn")
    with open(torn / "index.jsonl", "a") as f:
        f.write('{"episode": 3, "file": "ep_0000')
    problems = Recording(torn).check()
    assert len(Recording(torn)) == 3 and any("line 4 is torn" in p for p in problems)

    garbage = _copy(recording, tmp_path, "garbage")
    lines = (garbage / "index.jsonl").read_text().splitlines()
    (garbage / "index.jsonl").write_text("\n".join([lines[0], "garbage", *lines[1:]]) + "\n")
    res = vasctk("record", "check", str(garbage))
    assert res.returncode == 2 and "line 2 is damaged" in res.stdout + res.stderr

    short = _copy(recording, tmp_path, "short")
    with np.load(short / "ep_000000.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["action"] = arrays["action"][:-3]  # a checksum over wrong data still matches
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    (short / "ep_000000.npz").write_bytes(buf.getvalue())
    index = [json.loads(x) for x in (short / "index.jsonl").read_text().splitlines()]
    index[0].update(bytes=len(buf.getvalue()), sha256=hashlib.sha256(buf.getvalue()).hexdigest())
    (short / "index.jsonl").write_text("".join(json.dumps(e) + "\n" for e in index))
    (short / "ep_000009.npz.tmp").write_bytes(b"half")
    problems = Recording(short).check()
    assert any("episode 0" in p and "action" in p and "steps but" in p for p in problems)
    assert any("ep_000009.npz.tmp" in p for p in problems)
    env = replay_env(short)  # the replay skips the episode it cannot replay
    env.backend.pin(None)
    env.reset(seed=0)
    assert env.backend.episode.index == 1 and env.backend.skipped == 1


def test_eval_on_an_unreadable_recording_is_an_error_line_not_a_traceback(recording, tmp_path):
    broken = _copy(recording, tmp_path, "broken")
    for f in broken.glob("ep_*.npz"):
        f.write_bytes(b"x")
    res = vasctk("eval", "policy=forward", *BASE, "backend=replay", f"backend.path={broken}",
                 "eval.episodes=1", f"hydra.run.dir={tmp_path / 'ev'}")  # fmt: skip
    out = res.stdout + res.stderr
    assert res.returncode == 2 and "verifies" in out, out[-2000:]
    assert "Traceback" not in out


def test_eval_on_replay_evaluates_each_recorded_episode_once_and_reports_agreement(
    recording, tmp_path
):
    import pandas as pd

    res = vasctk("eval", "policy=forward", *BASE, "backend=replay", f"backend.path={recording}",
                 "eval.episodes=5", f"hydra.run.dir={tmp_path / 'ev'}")  # fmt: skip
    out = res.stdout + res.stderr
    assert res.returncode == 0, out[-3000:]
    assert "holds 3 episodes that verify, so eval.episodes=5 evaluates those 3" in out  # said
    episodes = pd.read_parquet(tmp_path / "ev" / "episodes.parquet")
    assert len(episodes) == 3
    summary = pd.read_csv(tmp_path / "ev" / "summary.csv").set_index("metric")
    agreement = summary.loc["action_agreement", "mean"]
    assert 0.0 <= agreement < 1.0 and summary.loc["action_agreement", "n"] == 3
    assert f"agreement with the recorded actions {100 * agreement:.0f}%" in out


def test_a_replay_serves_only_the_episodes_that_verify_and_counts_the_rest(recording, tmp_path):
    import shutil

    from vasctk.evaluation.protocols import cases

    bad = tmp_path / "bad"
    shutil.copytree(recording, bad)
    f = bad / "ep_000001.npz"
    f.write_bytes(f.read_bytes()[:300])  # truncated
    cfg = compose([*BASE, "backend=replay", f"backend.path={bad}", "eval.episodes=3"])
    (case,) = cases(cfg)
    assert len(case.seeds) == 2  # n = 2 intact episodes, not 3 with a repeat
    env = make_env(cfg)
    served = []
    for _ in range(2):
        env.reset()
        served.append(env.backend.episode.index)
    assert served == [0, 2] and env.backend.skipped == 1


def test_record_repair_rebuilds_a_lost_index_from_the_episodes_that_verify(recording, tmp_path):
    import shutil

    lost = tmp_path / "lost"
    shutil.copytree(recording, lost)
    (lost / "index.jsonl").unlink()
    res = vasctk("record", "check", str(lost))
    out = res.stdout + res.stderr
    assert res.returncode != 0 and "3 episode files are there unlisted" in out, out[-2000:]
    assert f"vasctk record repair {lost}" in out
    (lost / "ep_000002.npz").write_bytes(b"not an npz")  # damaged: left out of the new index
    res = vasctk("record", "repair", str(lost))
    assert res.returncode == 0, res.stderr[-2000:]
    assert "2 episodes that verify are listed, 1 files left out" in res.stdout + res.stderr
    rec = Recording(lost)
    assert [e["file"] for e in rec.index] == ["ep_000000.npz", "ep_000001.npz"]
    assert rec.intact() == [0, 1]
    original = Recording(recording)
    for k in (0, 1):  # the same episodes, bit for bit
        np.testing.assert_array_equal(
            rec.episode(k).arrays["obs"], original.episode(k).arrays["obs"]
        )


def test_an_object_array_under_a_valid_checksum_is_refused_not_unpickled(recording, tmp_path):
    import hashlib
    import io
    import shutil

    evil = tmp_path / "evil"
    shutil.copytree(recording, evil)
    arrays = dict(Recording(recording).episode(0).arrays)
    arrays["reward"] = np.array([{"a": 1}] * len(arrays["reward"]), dtype=object)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    data = buf.getvalue()
    (evil / "ep_000000.npz").write_bytes(data)
    entries = [json.loads(line) for line in (evil / "index.jsonl").read_text().splitlines()]
    entries[0].update(bytes=len(data), sha256=hashlib.sha256(data).hexdigest())
    (evil / "index.jsonl").write_text("".join(json.dumps(e) + "\n" for e in entries))
    with pytest.raises(RecordingError, match="not plain data"):
        Recording(evil).episode(0)
    res = vasctk("record", "check", str(evil))
    out = res.stdout + res.stderr
    assert res.returncode != 0 and "not plain data" in out and "Traceback" not in out


def test_a_run_on_a_recording_of_another_plate_replays_each_episode_once(recording, dsac_run):
    """A run trained on `straight`, evaluated on a replay recorded on `fig1`: the recording
    is the plate, so each of its episodes is evaluated once, as a named transfer (no plate
    evaluation with scripted baselines that would only follow the recording again)."""
    import pandas as pd

    res = vasctk("eval", f"run={dsac_run}", "backend=replay", f"backend.path={recording}",
                 "phantom=fig1", "eval.episodes=5")  # fmt: skip
    out = res.stdout + res.stderr
    assert res.returncode == 0, out[-3000:]
    assert "holds 3 episodes that verify, so eval.episodes=5 evaluates those 3" in out
    written = [line.rsplit("-> ", 1)[1].strip() for line in out.splitlines() if "-> " in line]
    folder = Path(written[-1])
    assert folder.parent == dsac_run / "eval"
    assert folder.name.startswith("transfer-pybullet-to-replay-")
    assert len(pd.read_parquet(folder / "episodes.parquet")) == 3
    assert not (folder / "baselines").exists()
