import numpy as np
import pytest

from vasctk import phantoms
from vasctk.config.schema import PhantomConfig
from vasctk.phantoms.anatomy_sets import ANATOMY_SETS
from vasctk.phantoms.builtin import fig1, fig8
from vasctk.phantoms.mask import from_mask, sharp_corner_mask, write_mask
from vasctk.phantoms.procedural import generate
from vasctk.phantoms.tracking import PathTracker
from vasctk.phantoms.tree import Branch, PhantomError, VesselTree

from .conftest import telemetry_at


def t_phantom() -> VesselTree:
    """A T: trunk up the middle, a left and a right arm at y = 50; target on the right."""
    branches = [
        Branch(np.array([[50, 0], [50, 50]]), 2.0, None),
        Branch(np.array([[50, 50], [20, 50]]), 2.0, 0),
        Branch(np.array([[50, 50], [80, 50]]), 2.0, 0),
    ]
    return VesselTree.from_branches("T", branches, targets_mm=[(80, 50)], plate_size=(100.0, 100.0))


def test_dijkstra_on_known_graph():
    tree = t_phantom()
    path = tree.correct_path()
    assert path.length == pytest.approx(80.0, abs=0.6)
    d = tree.distance_to_target()
    _, left_end = tree.kdtree.query([20, 50])
    _, outset = tree.kdtree.query([50, 0])
    assert d[outset] == pytest.approx(80.0, abs=0.6)
    assert d[left_end] == pytest.approx(60.0, abs=0.6)  # back to the junction, then right


def test_on_path_and_wrong_branch():
    tracker = PathTracker(t_phantom())
    on = tracker.query(telemetry_at([50, 30]), 0.0)
    junction = tracker.query(telemetry_at([50.5, 50]), 0.0)
    wrong = tracker.query(telemetry_at([30, 50]), 0.0)
    outside = tracker.query(telemetry_at([10, 10]), 0.0)
    assert on.on_path and on.in_model
    assert on.distance_to_target == pytest.approx(50.0, abs=0.7)
    assert junction.on_path
    assert not wrong.on_path and wrong.in_model
    assert not outside.in_model


@pytest.mark.parametrize("make", [fig1, fig8])
def test_builtin_phantoms_are_connected_with_bifurcations(make):
    tree = make()
    assert tree.n_components() == 1
    assert len(tree.branch_points()) >= 3
    assert 100.0 < tree.correct_path().length < 300.0


def test_mask_round_trip_keeps_path_length(tmp_path):
    for tree in (fig1(), fig8()):
        png = write_mask(tree, tmp_path / f"{tree.name}.png", width_px=600)
        s = 600 / tree.plate_size[0]
        px = tree.to_pixels(tree.nodes[[tree.outset, *tree.targets]], s, s, 600)
        loaded = from_mask(png, tuple(px[0]), [tuple(p) for p in px[1:]])
        ratio = loaded.correct_path().length / tree.correct_path().length
        assert abs(ratio - 1.0) < 0.05, (tree.name, ratio)
        # staircase steps and corner twigs of the pixel skeleton are not bifurcations
        assert len(loaded.branch_points()) == len(tree.branch_points()), tree.name


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sharp_corners_of_a_mask_grow_no_spurs(seed):
    img, outset, target = sharp_corner_mask(seed)
    tree = from_mask(img, outset, [target])
    degree = np.bincount(tree.edges.ravel(), minlength=len(tree.nodes))
    # one vessel: two ends (the outset and the closed end), no junction, although thinning
    # grows a twig into every convex corner (3-6 of them per mask before they were pruned)
    assert (degree == 1).sum() == 2
    assert len(tree.branch_points()) == 0
    # away from the rounded closed end, every centerline point lies mid-vessel (2.25 mm
    # from the walls), none on a twig running towards a corner
    ends = tree.nodes[degree == 1]
    away = np.min(np.linalg.norm(tree.nodes[:, None] - ends[None], axis=2), axis=1) > 3.0
    assert tree.radius[away].min() > 1.5


def test_procedural_is_seeded_and_sets_are_disjoint():
    a, b, c = generate(0), generate(0), generate(1)
    np.testing.assert_array_equal(a.nodes, b.nodes)
    assert a.nodes.shape != c.nodes.shape or not np.allclose(a.nodes, c.nodes)
    seeds = [set(v) for v in ANATOMY_SETS.values()]
    assert not (seeds[0] & seeds[1]) and not (seeds[0] & seeds[2]) and not (seeds[1] & seeds[2])
    assert len(ANATOMY_SETS["train"]) == 4 and len(ANATOMY_SETS["val"]) == 2
    for name in phantoms.anatomy_set("test"):
        tree = phantoms.load(PhantomConfig(name=name))
        assert tree.n_components() == 1 and tree.correct_path().length > 20


def test_bad_inputs_raise_clear_errors(tmp_path):
    with pytest.raises(PhantomError, match="empty"):
        from_mask(np.zeros((50, 50), bool), (0, 0), [(1, 1)])
    two = np.zeros((100, 100), bool)
    two[10:90, 10:15] = True
    two[10:90, 60:65] = True
    with pytest.raises(PhantomError, match="disconnected: 2"):
        from_mask(two, (12, 89), [(62, 12)])
    one = np.zeros((100, 100), bool)
    one[10:90, 10:15] = True
    with pytest.raises(PhantomError, match=r"target 0 at pixel .* outside every vessel"):
        from_mask(one, (12, 89), [(50, 50)])
    with pytest.raises(PhantomError, match="does not exist"):
        from_mask(tmp_path / "missing.png", (0, 0), [(1, 1)])
    (tmp_path / "junk.png").write_bytes(b"not a png")
    with pytest.raises(PhantomError, match="not a readable image"):
        from_mask(tmp_path / "junk.png", (0, 0), [(1, 1)])
    detached = [
        Branch(np.array([[50, 0], [50, 50]]), 2.0, None),
        Branch(np.array([[80, 60], [80, 90]]), 2.0, None),
    ]
    tree = VesselTree.from_branches(
        "detached", detached, targets_mm=[(80, 80)], plate_size=(100.0, 100.0)
    )
    with pytest.raises(PhantomError, match="not reachable from the outset"):
        tree.correct_path()
    with pytest.raises(PhantomError, match="outside every vessel"):
        VesselTree.from_branches("T", detached[:1], targets_mm=[(10, 10)])
    with pytest.raises(PhantomError, match="unknown phantom 'fig9'"):
        phantoms.load(PhantomConfig(name="fig9"))
    with pytest.raises(PhantomError, match="target index 3 does not exist"):
        phantoms.load(PhantomConfig(name="fig1", target=3))


def test_mask_pixels_may_be_written_as_integers_on_the_command_line(tmp_path):
    """`phantom.targets_px=[[415,150]]`, as users type it (and conf/phantom/mask.yaml shows),
    composes; a target that is not a pair names the key."""
    from vasctk.config.compose import compose

    png = write_mask(fig1(), tmp_path / "fig1.png", width_px=600)
    tree, s = fig1(), 600 / fig1().plate_size[0]
    out, target = tree.to_pixels(tree.nodes[[tree.outset, tree.targets[0]]], s, s, 600).round()
    cfg = compose([
        "phantom=mask", f"phantom.mask_path={png}",
        f"phantom.outset_px=[{int(out[0])},{int(out[1])}]",
        f"phantom.targets_px=[[{int(target[0])},{int(target[1])}]]",
    ])  # fmt: skip
    assert phantoms.load(cfg.phantom).correct_path().length > 100
    bad = PhantomConfig(name="mask", mask_path=str(png), outset_px=[1.0, 2.0], targets_px=[[3]])
    with pytest.raises(PhantomError, match=r"phantom.targets_px\[0\]=\[3\]: give \[col,row\]"):
        phantoms.load(bad)


def _plate(tmp_path, name: str, image: np.ndarray) -> str:
    import cv2

    path = tmp_path / name
    assert cv2.imwrite(str(path), image)
    return str(path)


def test_masks_in_other_encodings_read_as_the_same_vessel(tmp_path):
    """0/1 values, 16 bits, colour and an alpha-only drawing: the same lumen, the same path."""
    png = write_mask(fig1(), tmp_path / "fig1.png", width_px=600)
    import cv2

    grey = cv2.imread(str(png), cv2.IMREAD_GRAYSCALE)
    shape = grey > 127
    alpha = np.zeros((*grey.shape, 4), np.uint8)
    alpha[..., 3] = grey
    variants = {
        "zero_one.png": shape.astype(np.uint8),
        "sixteen_bit.png": shape.astype(np.uint16) * 65535,
        "colour.png": np.dstack([grey, grey // 2, grey]),
        "alpha_only.png": alpha,
    }
    for name, image in variants.items():
        from vasctk.phantoms.mask import read_mask

        assert np.array_equal(read_mask(_plate(tmp_path, name, image)), shape), name


def test_masks_that_are_not_white_vessels_on_black_are_named(tmp_path):
    png = write_mask(fig1(), tmp_path / "fig1.png", width_px=600)
    import cv2

    grey = cv2.imread(str(png), cv2.IMREAD_GRAYSCALE)
    inverted = _plate(tmp_path, "inverted.png", 255 - grey)
    with pytest.raises(PhantomError, match=r"looks inverted.*invert the image"):
        from_mask(inverted, (300, 599), [(500, 200)])
    white = _plate(tmp_path, "white.png", np.full((200, 200), 255, np.uint8))
    with pytest.raises(PhantomError, match="white everywhere"):
        from_mask(white, (100, 199), [(100, 10)])
    specks = (grey // 3).copy()  # dim vessels, and a bright marker in a corner
    specks[2:5, 2:5] = 255
    with pytest.raises(PhantomError, match=r"only 9 pixels .* outshine the vessels"):
        from_mask(_plate(tmp_path, "specks.png", specks), (300, 599), [(500, 200)])
    one = np.zeros((100, 100), bool)
    one[10:90, 40:50] = True
    with pytest.raises(PhantomError, match=r"target 0 .* mm from the outset"):
        from_mask(one, (45, 80), [(45, 80)])


def test_phantom_show_of_a_bad_mask_is_one_line_not_a_traceback(tmp_path):
    from .conftest import vasctk

    res = vasctk("phantom", "show", "phantom=mask", f"phantom.mask_path={tmp_path / 'no.png'}",
                 "phantom.outset_px=[1,2]", "phantom.targets_px=[[3,4]]")  # fmt: skip
    assert res.returncode == 2
    assert "does not exist" in res.stdout + res.stderr
    assert "Traceback" not in res.stdout + res.stderr
