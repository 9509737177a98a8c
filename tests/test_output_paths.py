"""Output paths checked before any work, inputs never overwritten, file modes
following the umask (issue 10: output paths and modes; DESIGN.md section 7)."""
import os
import time
from pathlib import Path

import pytest

from numeric import MeshError, MeshSequence, grid_faces, write_npz, write_obj_folder
from numeric.io import atomic_write, check_output_path, write_text
from qmm.cli import main

from conftest import miura_positions


@pytest.fixture
def miura_npz(tmp_path):
    p = tmp_path / "miura.npz"
    write_npz(p, MeshSequence(miura_positions([0.4, 0.5, 0.6]), grid_faces(4, 4), (4, 4)))
    return p


# ------------------------------------------------------------------ the library function

def test_check_output_path_accepts_a_new_file(tmp_path):
    assert check_output_path(tmp_path / "new.npz", [tmp_path / "in.npz"]) == tmp_path / "new.npz"


def test_check_output_path_refuses_folder_missing_folder_and_input(tmp_path, miura_npz):
    with pytest.raises(MeshError, match="is an existing folder"):
        check_output_path(tmp_path, [miura_npz])
    with pytest.raises(MeshError, match="does not exist"):
        check_output_path(tmp_path / "missing" / "o.npz", [miura_npz])
    with pytest.raises(MeshError, match="would overwrite the input"):
        check_output_path(miura_npz, [miura_npz])
    # the same file by another spelling
    other = tmp_path / "." / ".." / tmp_path.name / "miura.npz"
    with pytest.raises(MeshError, match="would overwrite the input"):
        check_output_path(other, [str(miura_npz)])


def test_check_output_path_symlink_to_input(tmp_path, miura_npz):
    link = tmp_path / "link.npz"
    link.symlink_to(miura_npz)
    with pytest.raises(MeshError, match="would overwrite the input"):
        check_output_path(link, [miura_npz])


def test_check_output_path_folder_inputs(tmp_path):
    seq = MeshSequence(miura_positions([0.4, 0.5]), grid_faces(4, 4), (4, 4))
    objs = write_obj_folder(tmp_path / "objs", seq)
    with pytest.raises(MeshError, match="would overwrite the input"):
        check_output_path(objs[1], [tmp_path / "objs"])
    with pytest.raises(MeshError, match="is an existing folder"):
        check_output_path(tmp_path / "objs", [tmp_path / "objs"])
    # an output folder holding the input is refused, a fresh one is fine
    with pytest.raises(MeshError, match="would write over the input"):
        check_output_path(tmp_path, [objs[0]], kind="folder")
    assert check_output_path(tmp_path / "a" / "b", [objs[0]], kind="folder") == tmp_path / "a" / "b"
    with pytest.raises(MeshError, match="is an existing file"):
        check_output_path(objs[0], kind="folder")


def test_check_output_path_unwritable_folder(tmp_path):
    if os.geteuid() == 0:
        pytest.skip("root can write anywhere")
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        with pytest.raises(MeshError, match="not writable"):
            check_output_path(ro / "o.npz")
    finally:
        ro.chmod(0o700)


# ------------------------------------------------------------------ every command, before any work

def _fails_fast(argv, capsys, pattern):
    t0 = time.perf_counter()
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith("qmm: error: ") and err.count("\n") == 1, err
    assert pattern in err, err
    assert ".tmp" not in err
    return time.perf_counter() - t0


@pytest.mark.parametrize("command", [["flex", "--method", "handle"], ["refine"]])
def test_flex_and_refine_outputs_checked_first(command, miura_npz, tmp_path, capsys):
    before = miura_npz.read_bytes()
    base = [command[0], str(miura_npz), *command[1:], "-q", "--out"]
    _fails_fast(base + [str(tmp_path)], capsys, "is an existing folder")
    _fails_fast(base + [str(tmp_path / "no" / "o.npz")], capsys, "does not exist")
    _fails_fast(base + [str(miura_npz)], capsys, "would overwrite the input")
    assert miura_npz.read_bytes() == before


def test_flex_refuses_to_overwrite_an_obj_of_a_folder_input(tmp_path, capsys):
    seq = MeshSequence(miura_positions([0.4, 0.5]), grid_faces(4, 4), (4, 4))
    objs = write_obj_folder(tmp_path / "objs", seq)
    before = objs[0].read_bytes()
    _fails_fast(["flex", str(tmp_path / "objs"), "--method", "interpolate", "-q", "--out", str(objs[0])],
                capsys, "would overwrite the input")
    assert objs[0].read_bytes() == before


def test_demo_out_checked_first(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    _fails_fast(["demo", "-q", "--out", str(f)], capsys, "is an existing file")
    assert f.read_text() == "x"


def test_certify_outputs_checked_first(miura_npz, tmp_path, capsys):
    before = miura_npz.read_bytes()
    _fails_fast(["certify", str(miura_npz), "--quiet", "--json", str(tmp_path)], capsys, "--json")
    _fails_fast(["certify", str(miura_npz), "--quiet", "--report", str(tmp_path / "no" / "c.md")],
                capsys, "does not exist")
    _fails_fast(["certify", str(miura_npz), "--quiet", "--json", str(miura_npz)], capsys,
                "would overwrite the input")
    _fails_fast(["certify", str(miura_npz), "--quiet", "--json", str(tmp_path / "c"), "--report",
                 str(tmp_path / "c")], capsys, "name the same file")
    assert miura_npz.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["miura.npz"]


def test_proofs_outputs_checked_first(tmp_path, capsys):
    dt = _fails_fast(["proofs", "--quiet", "--json", str(tmp_path)], capsys, "is an existing folder")
    _fails_fast(["proofs", "--quiet", "--report", str(tmp_path / "no" / "r.md")], capsys, "does not exist")
    assert dt < 5.0 and list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ modes follow the umask

@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_written_files_follow_the_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        write_text(tmp_path / "r.md", "text\n")
        write_npz(tmp_path / "s.npz", MeshSequence(miura_positions([0.5]), grid_faces(4, 4), (4, 4)))
        atomic_write(tmp_path / "raw.bin", lambda tmp: open(tmp, "wb").write(b"\0"))
    finally:
        os.umask(old)
    for name in ("r.md", "s.npz", "raw.bin"):
        assert (tmp_path / name).stat().st_mode & 0o777 == mode, name


def test_replaced_file_keeps_its_mode(tmp_path):
    p = tmp_path / "r.md"
    p.write_text("old")
    p.chmod(0o640)
    write_text(p, "new")
    assert p.read_text() == "new" and p.stat().st_mode & 0o777 == 0o640


def test_proofs_files_follow_the_umask(tmp_path, capsys):
    old = os.umask(0o022)
    try:
        rc = main(["proofs", "--only", "F-shape", "--reduced", "--quiet", "--json", str(tmp_path / "p.json"),
                   "--report", str(tmp_path / "p.md")])
    finally:
        os.umask(old)
    capsys.readouterr()
    assert rc == 0
    for name in ("p.json", "p.md"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o644, name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.json", "p.md"]


# ------------------------------------------------------------------ special files (user10)

def test_atomic_write_into_a_device_keeps_the_device(tmp_path):
    """A link to /dev/null stays a link to the device: the bytes go into the device (the old code renamed a
    temporary file onto the path, so as root ``--json /dev/full`` replaced the device node by a file)."""
    if not os.path.exists("/dev/null"):
        pytest.skip("no /dev/null")
    link = tmp_path / "sink.json"
    link.symlink_to("/dev/null")
    write_text(link, "{}")
    assert link.is_symlink() and os.readlink(link) == "/dev/null"
    assert check_output_path(link) == link
    assert [q.name for q in tmp_path.iterdir()] == ["sink.json"]       # no temporary file left


def test_atomic_write_into_a_fifo(tmp_path):
    """A named pipe (e.g. /dev/stdout in a pipeline) receives the text; it stays a pipe."""
    import stat
    import threading
    fifo = tmp_path / "pipe.md"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, encoding="utf-8").read()), daemon=True)
    reader.start()
    write_text(fifo, "# report\n")
    reader.join(10)
    assert got == ["# report\n"] and stat.S_ISFIFO(os.stat(fifo).st_mode)


def test_cli_json_into_a_full_device_is_a_one_line_error(tmp_path, miura_npz, capsys):
    """``--json`` onto /dev/full (through a link): exit 2 with one line naming the path, the device kept."""
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    link = tmp_path / "full.json"
    link.symlink_to("/dev/full")
    assert main(["certify", "-q", str(miura_npz), "--json", str(link)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "full.json: cannot write (No space left on device)" in err[0], err
    assert link.is_symlink() and os.readlink(link) == "/dev/full"


def test_atomic_write_through_a_descriptor_link_to_a_regular_file(tmp_path):
    """``--json /dev/stdout > out.json``: the output is a link to ``/proc/self/fd/1`` whose target is a
    regular file; the text goes into that file after what was printed before it, and the link stays (the
    old code renamed a file onto the link: as root it replaced /dev/stdout itself).  A link of our own
    stands for /dev/stdout here."""
    import subprocess
    import sys
    if not os.path.isdir("/proc/self/fd"):
        pytest.skip("no /proc/self/fd")
    link = tmp_path / "stdout"
    link.symlink_to("/proc/self/fd/1")
    out = tmp_path / "out.json"
    code = f"from numeric.io import check_output_path, write_text; check_output_path({str(link)!r}); " \
           f"print('before'); write_text({str(link)!r}, '{{}}\\n'); print('after')"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[1]),
                                                        os.environ.get("PYTHONPATH", "")]))
    with open(out, "w") as fh:
        subprocess.run([sys.executable, "-c", code], stdout=fh, check=True, env=env, timeout=60)
    assert out.read_text() == "before\n{}\nafter\n"          # through the descriptor: nothing overwritten
    assert link.is_symlink() and os.readlink(link) == "/proc/self/fd/1"


def test_cli_json_to_stdout_keeps_the_summary_off_it(tmp_path, miura_npz):
    """``qmm certify ... --json /dev/stdout | jq``: stdout holds the JSON alone (it parses), the summary
    lines go to stderr; without an output on stdout the summary stays on stdout (qmm.cli)."""
    import json
    import subprocess
    import sys
    if not os.path.isdir("/proc/self/fd"):
        pytest.skip("no /proc/self/fd")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[1]),
                                                        os.environ.get("PYTHONPATH", "")]))
    run = [sys.executable, "-m", "qmm", "certify", "-q", str(miura_npz)]
    got = subprocess.run(run + ["--json", "/dev/stdout"], capture_output=True, text=True, env=env, timeout=120)
    assert got.returncode == 0, got.stderr
    assert json.loads(got.stdout)["verdict"] == "flexible"
    assert got.stderr.startswith("flexible")               # the summary line, on stderr
    plain = subprocess.run(run, capture_output=True, text=True, env=env, timeout=120)
    assert plain.returncode == 0 and plain.stdout.splitlines()[0] == got.stderr.splitlines()[0]
    from numeric.io import writes_own_stdout
    assert writes_own_stdout("/dev/stdout") and writes_own_stdout("/proc/self/fd/1")
    assert not writes_own_stdout("/dev/stderr") and not writes_own_stdout(tmp_path / "x.json")
    assert not writes_own_stdout("1e-8")
