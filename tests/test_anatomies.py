"""The generator of mixed anatomies and the certification of its sets (real MuJoCo runs)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from vasctk import phantoms
from vasctk.config.schema import PhantomConfig
from vasctk.evaluation.reachability import certify_anatomy
from vasctk.phantoms.anatomies import EDGE_MM, KINDS, PLATE_MM, generate_anatomy, kind_of
from vasctk.phantoms.anatomy_sets import (
    ANATOMY_SETS,
    certified_targets,
    geometry_digest,
    manifest,
    members,
)
from vasctk.phantoms.tree import Branch, PhantomError, VesselTree

from .conftest import slow, vasctk

MIXED = ("mixed_train", "mixed_val", "mixed_test")


def _curvature_radius(points: np.ndarray) -> np.ndarray:
    """The radius of the circle through each three consecutive centerline points."""
    a, b, c = points[:-2], points[1:-1], points[2:]
    ab, bc, ca = (np.linalg.norm(x, axis=1) for x in (b - a, c - b, a - c))
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    return ab * bc * ca / np.maximum(2 * cross, 1e-12)


def test_anatomies_are_seeded_and_of_every_kind():
    a, b = generate_anatomy(1002), generate_anatomy(1002)
    np.testing.assert_array_equal(a.nodes, b.nodes)
    a.targets.clear()  # a caller's change does not reach the next load
    assert generate_anatomy(1002).targets
    assert not np.array_equal(generate_anatomy(1006).nodes[:50], generate_anatomy(1002).nodes[:50])
    for name in MIXED:
        kinds = [kind_of(s) for s in ANATOMY_SETS[name]]
        assert {k: kinds.count(k) for k in KINDS} == {k: len(kinds) // 4 for k in KINDS}


@pytest.mark.parametrize("seed", [*range(3000, 3024)])
def test_test_anatomies_meet_the_generator_contract(seed):
    tree = generate_anatomy(seed)
    assert tree.n_components() == 1
    assert tree.radius.min() >= 1.25 - 1e-9 and tree.radius.max() <= 3.0 + 1e-9
    degree = np.bincount(tree.edges.ravel(), minlength=len(tree.nodes))
    ends = [i for i in np.flatnonzero(degree == 1) if i != tree.outset]
    # closed: every vessel end but the outset lies inside the plate, clear of its edge
    assert ((tree.nodes[ends] >= EDGE_MM - 1e-6) & (tree.nodes[ends] <= PLATE_MM - EDGE_MM)).all()
    assert len(tree.targets) >= 2
    for t in range(len(tree.targets)):
        assert tree.correct_path(t).length > 20
    if kind_of(seed) == "tortuous":  # bends down to 5 mm on the centerline, none tighter
        radius = _curvature_radius(tree.nodes[tree.nodes[:, 1] > 2 * EDGE_MM][:400])
        assert radius.min() > 4.5


def test_every_mixed_anatomy_is_certified_for_its_current_geometry():
    table = manifest()["anatomies"]
    for name in MIXED:
        for a in members(name):
            entry = table[a]  # make anatomy-sets certifies every member
            assert entry["digest"] == geometry_digest(generate_anatomy(int(a[4:]))), a
            assert entry["kept"] == [t for t, n in enumerate(entry["successes"]) if n == 3]
        counts = manifest()["sets"][name]
        # the sizes, and the dropped pairs counted
        assert counts["anatomies_kept"] >= (5 if name == "mixed_val" else 20)
        assert counts["pairs_kept"] >= 0.9 * counts["pairs"]
        assert counts["pairs_kept"] == sum(len(table[a]["kept"]) for a in members(name))


def test_loading_a_certified_anatomy_keeps_its_reached_targets_only():
    entry = next(
        (a, e) for a, e in manifest()["anatomies"].items() if 0 < len(e["kept"]) < e["targets"]
    )
    name, e = entry
    tree = phantoms.load(PhantomConfig(name=name))
    full = generate_anatomy(int(name[4:]))
    assert tree.targets == [full.targets[i] for i in e["kept"]]
    assert phantoms.anatomy_set("mixed_train")  # the sets list anatomies that kept a target


def test_a_changed_geometry_is_refused_under_an_old_certificate():
    moved = generate_anatomy(3000)
    other = VesselTree.from_branches(
        "anat3000", [Branch(np.array([[75.0, 0.0], [75.0, 100.0]]), 2.0, None)], [(75.0, 90.0)]
    )
    assert certified_targets(moved).targets
    with pytest.raises(PhantomError, match="make anatomy-sets"):
        certified_targets(other)


def test_the_expert_still_reaches_certified_targets_on_mujoco():
    # one anatomy of the side and tortuous kinds from the test set, one episode each target
    for name in ("anat3001", "anat3003"):
        entry = certify_anatomy(name, episodes=1)
        kept = manifest()["anatomies"][name]["kept"]
        assert all(entry["successes"][t] == 1 for t in kept), (name, entry)


def test_unknown_set_names_list_the_sets():
    with pytest.raises(PhantomError, match="mixed_test"):
        phantoms.anatomy_set("mixed_tset")


def test_training_across_a_mixed_set_then_its_split_evaluation(tmp_path):
    """Demonstrations go to (anatomy, target) pairs of the set, a folder each (a recording is
    of one phantom and target); eval=split on the mixed sets selects on mixed_val."""
    run = tmp_path / "run"
    res = vasctk(
        "train", "experiment=zero_shot", "hydra.mode=RUN", f"hydra.run.dir={run}",
        "phantom.name=set:mixed_val", "train.total_steps=200", "train.prefill=expert:3",
        "algo.random_steps=50", "algo.learning_starts=50", "algo.buffer_size=1000",
        "train.eval_every=0", "train.checkpoint_every=100", "train.log_every=100",
        timeout=slow(300),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    folders = sorted(p.name for p in (run / "demonstrations").iterdir())
    val = phantoms.anatomy_set("mixed_val")
    assert 1 <= len(folders) <= 3
    assert all(f.split("-target")[0] in val for f in folders), folders
    metrics = pd.read_parquet(run / "metrics.parquet")
    prefill = metrics[metrics.phase == "prefill"]
    assert prefill.set_index("metric").loc["episodes", "value"] == 3
    res = vasctk(
        "eval", f"run={run}", "eval.episodes=1", "eval.targets_per_anatomy=1",
        "eval.max_steps=10", "eval.splits=[val]", timeout=slow(300),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    (out,) = (run / "eval").iterdir()
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert set(episodes.split) == {"val"} and set(episodes.phantom) == set(val)
    assert (out / "selection.csv").is_file()


def test_the_published_zero_shot_policy_evaluates_on_a_plate_of_ones_own(tmp_path):
    """What the README promises a fresh clone: the committed policy on a user's mask."""
    import json
    import shutil
    from pathlib import Path

    results = Path(__file__).resolve().parents[1] / "docs" / "results" / "zero_shot"
    policy = tmp_path / "policy"  # a copy: the test writes nothing into the repository
    shutil.copytree(results / "policy", policy, ignore=shutil.ignore_patterns("eval"))
    plate = json.loads((results / "plates" / "plates.json").read_text())["renal"]
    res = vasctk(
        "eval", f"run={policy}", "phantom=mask",
        f"phantom.mask_path={results / 'plates' / 'renal.png'}",
        f"phantom.outset_px={plate['outset_px']}".replace(" ", ""),
        f"phantom.targets_px={plate['targets_px']}".replace(" ", ""), "eval.episodes=2",
        timeout=slow(300),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    (out,) = (policy / "eval").glob("plate-mask_renal-*")
    policies = pd.read_csv(out / "policies.csv").set_index("policy")
    assert policies.loc["best", "episodes"] == 2
    assert policies.loc["best", "success"] >= 0.5  # 10 of 10 at publication
