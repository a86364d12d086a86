"""Build a tree of symlinks laid out as the installed `wayframe` package, and print its root.

grimp (import-linter's graph builder) finds a package's modules by walking the package's folder, but
pyproject maps wayframe's subpackages from sibling folders (`corpus/` -> `wayframe.corpus`, ...), so
walking `wayframe/` alone misses them. With the printed folder first on PYTHONPATH, `wayframe`
resolves to the link tree and grimp sees every module. Usage: python .ci/package_tree.py DEST
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path


def package_tree(repo: Path, dest: Path) -> Path:
    """Links under `dest/wayframe` for every entry of `wayframe/` and every mapped subpackage folder."""
    mapping = tomllib.loads((repo / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    root = dest / "wayframe"
    root.mkdir(parents=True)
    for entry in (repo / mapping["wayframe"]).iterdir():
        if entry.name != "__pycache__":
            (root / entry.name).symlink_to(entry.resolve())
    for package, folder in mapping.items():
        parts = package.split(".")
        if len(parts) == 2:  # wayframe.corpus -> corpus/ (deeper packages are found inside these)
            (root / parts[1]).symlink_to((repo / folder).resolve())
    return dest


if __name__ == "__main__":
    print(package_tree(Path(__file__).resolve().parent.parent, Path(sys.argv[1])))
