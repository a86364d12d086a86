"""`wayframe follow` on the default floor with a model file, and its user errors."""

from __future__ import annotations

import pytest

from tests.helpers.toydata import toy_examples, toy_map
from wayframe.cli import main
from wayframe.model.io.modelfile import save_model
from wayframe.model.systems.registry import train_system


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    folder = tmp_path_factory.mktemp("models")
    examples = toy_examples(80, seed=0)
    out = {}
    for system in ("perceptron", "perceptron-backend"):
        out[system] = folder / f"{system}.npz"
        save_model(train_system(system, examples, {"toy": toy_map()}), out[system])
    return out


def test_follows_to_a_room_on_the_default_floor(models, capsys) -> None:
    code = main(
        ["follow", "head straight and take the second door on the left", "--model", str(models["perceptron-backend"])]
    )
    out = capsys.readouterr().out
    assert code == 0
    assert "from J6@0 (default start" in out
    assert "EDL2  'take the second door on the left'" in out and "enter the second door on the left" in out
    assert "route: J6 -> D204 -> D301 -> D205 -> R205" in out
    assert "destination: room 205 (node R205)" in out
    assert any("━" in line for line in out.splitlines())  # the route is drawn on the map


def test_says_where_following_fails_and_why(models, capsys) -> None:
    code = main(
        [
            "follow",
            "take the third door on the right",
            "--pose",
            "J2@90",
            "--no-map",
            "--model",
            str(models["perceptron"]),
        ]
    )
    out = capsys.readouterr().out
    assert code == 1
    assert "EDR3" in out
    assert "following fails at frame 1 (EDR3) from J2@90: only two doors on the right" in out
    assert "'take the third door on the right'" in out


def test_backend_model_avoids_the_infeasible_reading(models, capsys) -> None:
    code = main(
        [
            "follow",
            "take the third door on the right",
            "--pose",
            "J2@90",
            "--no-map",
            "-k",
            "3",
            "--model",
            str(models["perceptron-backend"]),
        ]
    )
    out = capsys.readouterr().out
    assert code == 0 and "destination: room" in out
    lines = [line for line in out.splitlines() if line.lstrip()[:2] in ("1.", "2.", "3.")]
    assert len(lines) == 3
    scores = [float(line.split("score")[1].split()[0]) for line in lines]
    assert scores == sorted(scores, reverse=True)
    assert all("-> room" in line and "fails" not in line for line in lines)  # every alternative is feasible


@pytest.mark.parametrize(
    "argv, words",
    [
        (["turn left", "--pose", "J6"], "expected NODE@HEADING"),
        (["turn left", "--pose", "NOPE@0"], "has no node 'NOPE'"),
        (["turn left", "--pose", "R205@0"], "is a room"),
        (["turn left", "-k", "9"], "-k 9"),
        (["   "], "empty"),
        (["turn left", "--map", "/nonexistent.json"], "--pose"),
        (["turn left", "--model", "/nonexistent.npz"], "no such model file"),
        (["turn left", "--system", "svm"], "unknown"),
    ],
)
def test_user_errors(argv, words, models, capsys) -> None:
    full = ["follow", *argv]
    if "--model" not in argv and "--system" not in argv:
        full += ["--model", str(models["perceptron"])]
    assert main(full) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("wayframe: error:") and words in err and "\n" not in err
