"""The wheel: one top-level name, `wayframe`, and the package data the code reads at run time.

Built offline from a copy of the sources (no build isolation: the venv's setuptools is the backend),
so the test writes nothing into the working tree."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel_names(tmp_path_factory: pytest.TempPathFactory) -> list[str]:
    src = tmp_path_factory.mktemp("src")
    folders = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"].values())
    for folder in sorted(folders):
        shutil.copytree(ROOT / folder, src / folder, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(ROOT / name, src / name)
    out = tmp_path_factory.mktemp("dist")
    cmd = [sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(out), str(src)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    (wheel,) = out.glob("wayframe-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        return zf.namelist()


def test_the_only_top_level_name_is_wayframe(wheel_names: list[str]) -> None:
    tops = {name.split("/")[0] for name in wheel_names}
    dist_info = {t for t in tops if t.startswith("wayframe-") and t.endswith(".dist-info")}
    assert len(dist_info) == 1 and tops == {"wayframe"} | dist_info


def test_the_layers_are_subpackages_of_wayframe(wheel_names: list[str]) -> None:
    for package in ("schema", "corpus", "corpus/world", "model", "model/systems", "annotate", "commands"):
        assert f"wayframe/{package}/__init__.py" in wheel_names
    assert "wayframe/cli.py" in wheel_names


def test_the_package_data_is_in_the_wheel(wheel_names: list[str]) -> None:
    names = set(wheel_names)
    for table in ("instructions", "annotations"):
        assert f"wayframe/corpus/data/default/{table}.parquet" in names
    assert "wayframe/corpus/data/default/maps/default.json" in names
    assert "wayframe/corpus/data/default_map.json" in names
    assert "wayframe/model/data/fs-backend.npz" in names
    assert "wayframe/annotate/app.tcss" in names
    # every file of the data folders ships, whatever is added to them later
    for folder in ("corpus/data", "model/data"):
        for path in (ROOT / folder).rglob("*"):
            if path.is_file() and "__pycache__" not in path.parts:
                assert f"wayframe/{path.relative_to(ROOT).as_posix()}" in names, path
