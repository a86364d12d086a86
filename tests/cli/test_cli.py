"""The CLI entry point: sub-command discovery, one-line errors, exit statuses."""

import subprocess
import sys

from wayframe.cli import build_parser, main


def test_every_command_group_is_registered() -> None:
    choices = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    assert {"annotate", "corpus", "dataset", "evaluate", "follow", "map", "report", "train"} <= set(choices)


def test_user_error_is_one_line_and_exit_2(capsys) -> None:
    assert main(["map", "show", "--pose", "J2@north"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("wayframe: error: ") and "J2@north" in err[0]


def test_no_command_prints_help_and_exits_2(capsys) -> None:
    assert main([]) == 2
    assert "usage: wayframe" in capsys.readouterr().out


def test_closed_pipe_is_not_reported_as_success() -> None:
    # `wayframe map show | head -1` with more output than a pipe holds: the status must say so.
    proc = subprocess.Popen(
        [sys.executable, "-m", "wayframe.cli", "map", "show", "--width", "1000", "--height", "1000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None
    proc.stdout.readline()
    proc.stdout.close()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 141, err.decode()
    assert b"Traceback" not in err


def test_version_prints_the_installed_version_and_exits_0() -> None:
    from importlib.metadata import version

    done = subprocess.run([sys.executable, "-m", "wayframe.cli", "--version"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout == f"wayframe {version('wayframe')}\n"


def test_parsing_a_command_does_not_read_the_package_metadata() -> None:
    # --version is looked up only when asked for: every `follow` would otherwise pay for it.
    code = (
        "import sys; from wayframe.cli import build_parser; "
        "build_parser().parse_args(['map', 'show']); print('importlib.metadata' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.strip() == "False", done.stderr
