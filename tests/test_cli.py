"""qmm.cli: commands registered explicitly, the exit-code contract of DESIGN.md section 7."""
from pathlib import Path

import pytest

import qmm.commands
from qmm import cli
from qmm.exit_codes import EXIT_BAD_INPUT, EXIT_OK, EXIT_SOLVER_FAILED


def test_every_command_module_is_registered_and_none_is_missing(capsys):
    files = {p.stem for p in Path(qmm.commands.__file__).parent.glob("*.py") if p.stem != "__init__"}
    assert set(cli.COMMANDS) == files
    assert all(c.__name__ == f"qmm.commands.{name}" for name, c in cli.COMMANDS.items())
    for name in files:                    # the parser knows each one: its --help exits 0
        with pytest.raises(SystemExit) as exc:
            cli.build_parser().parse_args([name, "--help"])
        assert exc.value.code == 0


def test_exit_codes_are_the_documented_ones():
    assert (EXIT_OK, EXIT_SOLVER_FAILED, EXIT_BAD_INPUT) == (0, 1, 2)


def test_unknown_command_is_bad_input(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["design"])
    assert exc.value.code == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("qmm: error:") and err.count("\n") == 1


def test_no_command_prints_help_and_is_bad_input(capsys):
    assert cli.main([]) == EXIT_BAD_INPUT
    assert "COMMAND" in capsys.readouterr().err


def test_bad_input_of_a_command_is_one_line_exit_2(tmp_path, capsys):
    assert cli.main(["certify", str(tmp_path / "missing.npz")]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith("qmm: error:") and err.count("\n") == 1
