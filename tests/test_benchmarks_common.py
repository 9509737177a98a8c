"""benchmarks/_common.py: the one header (machine, commit, load, repeats), best-of-R timing and
argparse boilerplate that every script of benchmarks/ uses."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))

import _common  # noqa: E402


def test_header_names_machine_commit_load_and_repeats():
    h = _common.header("a table", repeat=3, extra=("N = 20",))
    assert h.startswith("# a table (") and h.endswith(", best of 3, N = 20)")
    assert f"{_common.machine()}" in h and re.search(r"commit (\w+|unknown)", h) and re.search(r"load \d", h)
    assert "numpy" in _common.machine(libraries=True)


def test_best_of_keeps_the_least_time_and_the_last_result():
    calls = []
    out, wall, cpu = _common.best_of(lambda: calls.append(1) or len(calls), 4)
    assert out == 4 and len(calls) == 4 and 0 <= wall and 0 <= cpu


def test_parser_has_repeat_when_asked():
    ap = _common.parser("First line.\n\nmore", repeat=5)
    assert ap.description == "First line." and ap.parse_args([]).repeat == 5
    assert not hasattr(_common.parser(None).parse_args([]), "repeat")


def test_every_script_takes_its_header_from_common():
    """No script of benchmarks/ assembles the header itself (git, platform) or puts the repository
    on sys.path by hand: they import _common."""
    own = re.compile(r"rev-parse|platform\.python_version|platform\.machine|sys\.path\.insert")
    offenders = []
    for p in sorted(BENCH.glob("*.py")):
        if p.name == "_common.py":
            continue
        text = p.read_text()
        if own.search(text) or "import _common" not in text:
            offenders.append(p.name)
    assert not offenders, offenders


def test_repeat_below_one_refused():
    """user9: ``--repeat 0`` / ``-3`` timed nothing (best_of's ``max(1, .)``, class_fits' loop) and printed a
    header saying "best of 0": now argparse's error, exit 2."""
    ap = _common.parser("Doc.", repeat=3)
    assert ap.parse_args(["--repeat", "1"]).repeat == 1
    for bad in ("0", "-3", "x"):
        with pytest.raises(SystemExit) as exc:
            ap.parse_args(["--repeat", bad])
        assert exc.value.code == 2


def test_use_tree_refuses_a_folder_that_is_not_a_checkout(tmp_path, capsys):
    """user9: ``--tree /tmp`` (or a missing folder) ran the whole table on this checkout's code while the
    header named the other tree; now one line on stderr, exit 2, and sys.path untouched."""
    before = list(sys.path)
    for bad in (tmp_path, tmp_path / "missing"):
        with pytest.raises(SystemExit) as exc:
            _common.use_tree(bad)
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "error: --tree" in err[0] and "not a checkout" in err[0]
    assert sys.path == before
    assert _common.use_tree(_common.ROOT) == _common.ROOT.resolve()
    sys.path[:] = before


@pytest.mark.parametrize("script, argv", [("collisions.py", ["--rows", ""]), ("collisions.py", ["--tree", "/"]),
                                          ("class_fits.py", ["--rows", ","]), ("class_fits.py", ["--tree", "/"]),
                                          ("table1.py", ["--repeat", "0"]), ("flex_table1.py", ["--repeat", "-1"]),
                                          ("certified_loop.py", ["--repeat", "0"]),
                                          ("certify_speed.py", ["--repeat", "0"])])
def test_benchmark_bad_options_exit_2(script, argv):
    """user9: ``--rows ""`` ended in a TypeError traceback (an empty table); a bad ``--tree`` was not refused."""
    out = subprocess.run([sys.executable, str(_common.HERE / script), *argv], capture_output=True, text=True,
                         timeout=120, cwd=str(_common.ROOT))
    assert out.returncode == 2 and out.stdout == ""
    assert "Traceback" not in out.stderr and out.stderr.strip().splitlines()[-1].startswith(f"{script}: error: ")
