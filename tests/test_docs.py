"""The documentation site builds with warnings as errors, and its gallery is complete."""

import os
import subprocess
import sys
from pathlib import Path

from vasctk.phantoms.builtin import BUILTIN

ROOT = Path(__file__).resolve().parents[1]


def test_the_docs_site_builds_without_a_warning(tmp_path):
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    res = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
        cwd=ROOT, capture_output=True, text=True, timeout=300, env=env,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    api_page = (tmp_path / "site" / "api" / "api" / "index.html").read_text()
    assert "vasctk.api.train" in api_page  # pages generated from the docstrings
    assert (tmp_path / "site" / "gallery" / "phantom_fig1.png").is_file()


def test_the_gallery_draws_every_built_in_phantom():
    gallery = (ROOT / "docs" / "gallery" / "phantoms.md").read_text()
    for name in BUILTIN:
        assert (ROOT / "docs" / "gallery" / f"phantom_{name}.png").is_file(), name
        assert f"phantom_{name}.png" in gallery, name
