"""vasctk installed as a library (a wheel, not this checkout) finds its configs and runs
from any directory."""

import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

from .conftest import slow

REPO = Path(__file__).resolve().parents[1]
GYM = (
    "import gymnasium as gym, vasctk; "
    "e = gym.make('vasctk/GuidewireNav-v0', obs='state'); print(e.reset(seed=0)[0].shape)"
)


def _run(cmd: list, cwd: Path) -> str:
    res = subprocess.run(
        [str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=slow(300)
    )
    assert res.returncode == 0, f"{cmd}:\n{res.stdout[-2000:]}\n{res.stderr[-3000:]}"
    return res.stdout.strip()


def test_a_wheel_installed_into_a_fresh_venv_runs_its_commands_from_any_directory(tmp_path):
    # built from a copy, so the checkout gets no build/ or egg-info of its own
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(REPO / "pyproject.toml", src)
    shutil.copy(REPO / "README.md", src)
    shutil.copytree(REPO / "conf", src / "conf")
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(REPO / "vasctk", src / "vasctk", symlinks=True, ignore=ignore)
    wheels = tmp_path / "wheels"
    pip_wheel = ["-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", wheels]
    _run([sys.executable, *pip_wheel, src], tmp_path)
    (wheel,) = wheels.glob("vasctk-*.whl")
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv], tmp_path)
    python, vasctk = venv / "bin" / "python", venv / "bin" / "vasctk"
    _run([python, "-m", "pip", "install", "--no-deps", "-q", wheel], tmp_path)
    # the dependencies (torch, pybullet, ...) come from this environment, vasctk from the wheel
    purelib = "import sysconfig; print(sysconfig.get_path('purelib'))"
    site = Path(_run([python, "-c", purelib], tmp_path))
    (site / "deps.pth").write_text(sysconfig.get_path("purelib") + "\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    conf = Path(_run([python, "-c", "import vasctk; print(vasctk.CONF_DIR)"], elsewhere))
    assert conf.is_relative_to(venv) and (conf / "config.yaml").is_file(), conf
    job = _run([vasctk, "train", "--cfg", "job", "algo=sac_discrete"], elsewhere)
    assert "sac_discrete" in job and "phantom:" in job
    _run([vasctk, "phantom", "show", "phantom=arch", "out=arch.png"], elsewhere)
    assert (elsewhere / "arch.png").stat().st_size > 1000
    assert _run([python, "-c", GYM], elsewhere).endswith("(12,)")
    # the certification of the generated anatomy sets ships with the package
    certified = (
        "from vasctk.phantoms.anatomy_sets import manifest; print(len(manifest()['anatomies']))"
    )
    assert int(_run([python, "-c", certified], elsewhere)) >= 64
