"""`import wayframe` stays cheap, and every public name resolves lazily to what it names."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import wayframe

HEAVY = ("numba", "pycrfsuite", "pandas", "scipy", "sklearn", "matplotlib", "textual")


def _modules_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", f"import json, sys\n{code}\nprint(json.dumps(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        check=True,
    )
    return set(json.loads(out.stdout.splitlines()[-1]))


def test_import_wayframe_loads_no_heavy_library() -> None:
    loaded = _modules_after("import wayframe")
    assert not [m for m in HEAVY if m in loaded]
    assert "wayframe" in loaded and "wayframe.api" not in loaded  # nothing of the API until asked


def test_touching_the_api_names_loads_no_model_library() -> None:
    """Names resolve one module at a time: the API functions and estimators need no model code yet."""
    loaded = _modules_after(
        "import wayframe as w\nw.train, w.load_model, w.Model, w.score, w.cross_validate, w.CRF, w.Pose, w.__version__"
    )
    assert not [m for m in HEAVY if m in loaded]


def test_all_names_resolve_and_are_listed() -> None:
    assert len(set(wayframe.__all__)) == len(wayframe.__all__)
    for name in wayframe.__all__:
        assert getattr(wayframe, name) is not None, name
        assert name in dir(wayframe)
    from wayframe.api import train
    from wayframe.schema.pose import Pose

    assert wayframe.train is train and wayframe.Pose is Pose
    assert isinstance(wayframe.__version__, str) and wayframe.__version__


def test_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'nonesuch'"):
        wayframe.nonesuch  # noqa: B018


def test_wayframe_follow_with_the_shipped_model_loads_no_table_library() -> None:
    """`wayframe follow` (parser, shipped model, map, decode) needs neither pyarrow nor pandas: the
    store imports pyarrow only for its table functions, the import command's module only for an import."""
    loaded = _modules_after("from wayframe.cli import main\nmain(['follow', 'take the second door on the left'])")
    assert not [m for m in ("pyarrow", "pandas", "scipy", "textual") if m in loaded]
    assert "wayframe.model.systems.frame_segment" in loaded  # it did decode with fs-backend


def _follow_env(set_before: str) -> dict[str, str | None]:
    """The thread-pool variables as a `follow` in a fresh process leaves them (after `set_before`)."""
    code = (
        "import json, os\n"
        "for name in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):\n"
        "    os.environ.pop(name, None)\n"
        f"{set_before}\n"
        "from wayframe.cli import main\n"
        "main(['follow', 'take the second door on the left', '--no-map'])\n"
        "print(json.dumps({n: os.environ.get(n) for n in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def test_follow_runs_numpy_with_one_thread_unless_told_otherwise() -> None:
    """A single decode gains nothing from BLAS/OpenMP worker threads: `follow` asks for one before
    numpy loads; a user's own setting stands, and a process that already has numpy is left alone."""
    assert _follow_env("") == dict.fromkeys(("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"), "1")
    assert _follow_env("os.environ['OMP_NUM_THREADS'] = '2'")["OMP_NUM_THREADS"] == "2"
    assert set(_follow_env("import numpy").values()) == {None}
