"""Fuzzed inputs (issue 10, item 4): every reader and the certifier either answer or
raise a one-line MeshError / AlgebraInputError; the CLI exits 0 or 2 (`qmm: error:`),
never with a traceback; no input file changes; no case runs past CASE_LIMIT.

Property-based (hypothesis).  The fast suite runs a bounded number of cases per
property (FAST); ``-m slow`` runs many more (SLOW) and the 10^5-vertex inputs.
"""
import hashlib
import io
import json
import os
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import numeric.catalog as cat
from algebra.certificate import Certificate, certify_sequence
from algebra.errors import AlgebraInputError
from algebra.exact import read_exact
from numeric import MeshError
from numeric.io import read_npz, read_obj, read_sequence

CASE_LIMIT = 60.0        # CPU seconds: the stated limit for one fuzz case (3x3 inputs: under 2 s)
BIG_LIMIT = 120.0        # CPU seconds: a 10^5-vertex input read and rejected, or a 10^4-vertex one certified
_clock = time.process_time   # CPU time: the limits hold on a loaded machine too
_HC = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large]
FAST = settings(max_examples=15, deadline=None, suppress_health_check=_HC, database=None)
FAST_CHEAP = settings(max_examples=60, deadline=None, suppress_health_check=_HC, database=None)
SLOW = settings(max_examples=400, deadline=None, suppress_health_check=_HC, database=None)

ROOT = os.path.join(os.path.dirname(__file__), "..")
SPECIAL = ["nan", "NaN", "inf", "-inf", "+Infinity", "1e308", "1e309", "-1e308", "1e-308", "5e-324", "1e-400",
           "0", "-0", "1e15", "1e-15", "0x10", "1_0", "", "--1", "1e", "\u0661", "9" * 400]


def _sha(path):
    with open(path, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def _one_line(exc):
    msg = str(exc)
    assert msg and "\n" not in msg and len(msg) < 2000, msg[:300]


def _mesh():
    q = cat.get("voss_net", rows=3, cols=3, n_positions=2)
    return q.positions, q.faces, q.grid_shape


def _obj_text(V, F, gs=None):
    head = f"# qmm grid_shape {gs[0]} {gs[1]}\n" if gs else ""
    return head + "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in V) + \
        "".join("f " + " ".join(str(int(i) + 1) for i in f) + "\n" for f in F)


def _check_reader(fn, path):
    """fn(path) gives a result or a one-line MeshError / AlgebraInputError; the file is unchanged."""
    before = _sha(path)
    t = _clock()
    try:
        out = fn(path)
    except (MeshError, AlgebraInputError) as exc:
        _one_line(exc)
        out = None
    assert _clock() - t < CASE_LIMIT
    assert _sha(path) == before
    return out


# ----------------------------------------------------------------------------- OBJ

@st.composite
def obj_texts(draw):
    P, F, gs = _mesh()
    lines = _obj_text(P[0], F, gs if draw(st.booleans()) else None).splitlines()
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["truncate", "coord", "index", "dup", "garbage", "drop", "grid", "extra"]))
        if op == "truncate":
            text = "\n".join(lines)
            lines = text[:draw(st.integers(0, len(text)))].splitlines()
        elif op == "coord" and lines:
            k = draw(st.integers(0, len(lines) - 1))
            lines[k] = "v " + " ".join(draw(st.sampled_from(SPECIAL)) for _ in range(3))
        elif op == "index" and lines:
            k = draw(st.integers(0, len(lines) - 1))
            n = draw(st.integers(0, 6))
            lines[k] = "f " + " ".join(str(draw(st.integers(-40, 40))) for _ in range(n))
        elif op == "dup" and lines:
            a, b = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
            lines[a] = lines[b]
        elif op == "garbage":
            lines.insert(draw(st.integers(0, len(lines))), draw(st.text(max_size=40)))
        elif op == "drop" and lines:
            del lines[draw(st.integers(0, len(lines) - 1))]
        elif op == "grid":
            lines.insert(0, f"# qmm grid_shape {draw(st.integers(-3, 20))} {draw(st.integers(-3, 20))}")
        elif op == "extra":
            lines.append("f " + " ".join(str(draw(st.integers(1, 16))) for _ in range(4)))
    return "\n".join(lines) + "\n"


@FAST_CHEAP
@given(st.binary(max_size=600))
def test_read_obj_random_bytes(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("obj") / "m.obj"
    p.write_bytes(data)
    _check_reader(read_obj, p)


@FAST_CHEAP
@given(obj_texts())
def test_read_obj_mutated(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("obj") / "m.obj"
    p.write_text(text, encoding="utf-8")
    m = _check_reader(read_obj, p)
    if m is not None:
        assert np.isfinite(m.V).all() and m.F.shape[1] == 4


# ----------------------------------------------------------------------------- npz

_DTYPES = [np.float64, np.float32, np.int64, np.int8, np.uint64, np.complex128, np.bool_, "U8", "S8"]


@st.composite
def npz_payloads(draw):
    with np.errstate(all="ignore"):      # casts and products that overflow are the point here
        return _npz_payload(draw)


def _npz_payload(draw):
    P, F, gs = _mesh()
    arrays = {}
    if draw(st.booleans()):
        A = P.copy()
        if draw(st.booleans()):
            A[draw(st.integers(0, 1)), draw(st.integers(0, 15)), draw(st.integers(0, 2))] = \
                draw(st.sampled_from([np.nan, np.inf, -np.inf, 1e308, 5e-324, 0.0]))
        if draw(st.booleans()):
            A = A * 10.0 ** draw(st.integers(-320, 308))
        if draw(st.booleans()):
            A = A.astype(draw(st.sampled_from(_DTYPES)))[..., :draw(st.integers(1, 3))]
        arrays[draw(st.sampled_from(["positions", "V", "pos"]))] = A
    if draw(st.booleans()):
        arrays[draw(st.sampled_from(["faces", "F"]))] = (F + draw(st.integers(-2, 2))).astype(
            draw(st.sampled_from(_DTYPES)))
    if draw(st.booleans()):
        arrays["grid_shape"] = np.array(draw(st.lists(st.one_of(st.integers(-5, 20), st.floats(allow_nan=True)),
                                                      max_size=3)))
    if draw(st.booleans()):
        arrays[draw(st.sampled_from(["velocities", "accelerations"]))] = np.full(
            (2, draw(st.integers(1, 16)), 3), draw(st.sampled_from([0.0, np.nan, 1.0])))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    data = buf.getvalue()
    if draw(st.booleans()):
        data = data[:draw(st.integers(0, len(data)))]
    return data


@FAST_CHEAP
@given(st.binary(max_size=400))
def test_read_npz_random_bytes(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("npz") / "m.npz"
    p.write_bytes(data)
    _check_reader(read_npz, p)


@FAST_CHEAP
@given(npz_payloads())
def test_read_npz_fuzzed_arrays(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("npz") / "m.npz"
    p.write_bytes(data)
    s = _check_reader(read_sequence, p)
    if s is not None:
        assert np.isfinite(s.positions).all() and s.positions.dtype == np.float64


def test_read_npz_zip_bomb_like(tmp_path):
    """A zip archive whose member is not an array, and one with a huge declared shape."""
    p = tmp_path / "z.npz"
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("positions.npy", b"\x93NUMPY\x01\x00v\x00{'descr': '<f8', 'fortran_order': False, "
                                    b"'shape': (100000000000, 3), }" + b" " * 40 + b"\n")
        z.writestr("faces.npy", b"not an array")
    _check_reader(read_npz, p)


# ----------------------------------------------------------------------------- exact JSON

_json = st.recursive(st.none() | st.booleans() | st.integers(-10**30, 10**30) | st.floats() |
                     st.text(max_size=12) | st.sampled_from(["1/2", "-3/4", "1/0", " 7/9 ", "abc", "1e5"]),
                     lambda kids: st.lists(kids, max_size=5) | st.dictionaries(
                         st.sampled_from(["format", "kind", "vertices", "faces", "grid_shape", "corner_tan_half",
                                          "x"]), kids, max_size=6), max_leaves=40)


@st.composite
def exact_docs(draw):
    names = sorted(f for f in os.listdir(os.path.join(ROOT, "examples")) if f.endswith(".json"))
    with open(os.path.join(ROOT, "examples", draw(st.sampled_from(names)))) as fh:
        doc = json.load(fh)
    for _ in range(draw(st.integers(1, 3))):
        key = draw(st.sampled_from(sorted(doc) + ["vertices", "faces"]))
        if draw(st.booleans()) and isinstance(doc.get(key), list) and doc[key]:
            lst = list(doc[key])
            lst[draw(st.integers(0, len(lst) - 1))] = draw(_json)
            doc[key] = lst
        else:
            doc[key] = draw(_json)
    text = json.dumps(doc)
    if draw(st.integers(0, 9)) == 0:
        text = text[:draw(st.integers(0, len(text)))]
    return text


@FAST_CHEAP
@given(st.one_of(st.binary(max_size=300).map(lambda b: b.decode("latin-1")), _json.map(json.dumps), exact_docs()))
def test_read_exact_fuzzed(tmp_path_factory, text):
    p = tmp_path_factory.mktemp("ex") / "m.json"
    p.write_text(text, encoding="utf-8")
    _check_reader(read_exact, p)


@pytest.mark.parametrize("text", ["[" * 100000 + "]" * 100000,
                                  '{"format": "qmm-exact", "kind": "coordinates", "vertices": [[' + "9" * 5000 + ", 0, 0]]}",
                                  '{"format": "qmm-exact", "kind": "' + "x" * 5000 + '"}'])
def test_read_exact_pathological(tmp_path, text):
    """Found by fuzzing: deep nesting (RecursionError) and 5000-digit integers (ValueError)."""
    p = tmp_path / "m.json"
    p.write_text(text)
    with pytest.raises(AlgebraInputError) as ei:
        read_exact(p)
    _one_line(ei.value)
    assert len(str(ei.value)) < 300


# ----------------------------------------------------------------------------- certify_sequence

@st.composite
def certify_inputs(draw):
    P, F, gs = _mesh()
    P = P.copy()
    F = F.copy()
    kw = {}
    op = draw(st.sampled_from(["special", "scale", "shift", "dup", "collapse", "bowtie", "faces", "disconnected",
                               "nonmanifold", "flip", "dtype", "options", "grid", "velocities"]))
    if op == "special":
        P[draw(st.integers(0, 1)), draw(st.integers(0, 15)), draw(st.integers(0, 2))] = \
            draw(st.sampled_from([np.nan, np.inf, -np.inf]))
    elif op == "scale":
        P = P * 10.0 ** draw(st.integers(-320, 308))
    elif op == "shift":
        P = P + 10.0 ** draw(st.integers(0, 300))
    elif op == "dup":
        a, b = draw(st.integers(0, 15)), draw(st.integers(0, 15))
        P[:, a] = P[:, b]
    elif op == "collapse":          # a zero-area face: its four vertices on a line
        f = F[draw(st.integers(0, 8))]
        d = P[:, f[1]] - P[:, f[0]]
        for k, t in zip(f[2:], (2.0, 3.0)):
            P[:, k] = P[:, f[0]] + t * d
    elif op == "bowtie":            # a self-intersecting face
        a, b = draw(st.sampled_from([(0, 1), (1, 5), (5, 4), (2, 3)]))
        P[:, [a, b]] = P[:, [b, a]]
    elif op == "faces":
        F = np.array(draw(st.lists(st.lists(st.integers(-3, 20), min_size=0, max_size=5), max_size=10)), dtype=object)
    elif op == "disconnected":
        F = np.concatenate([F, F + 16])
        P = np.concatenate([P, P + 10.0], axis=1)
        gs = None
    elif op == "nonmanifold":
        F = np.concatenate([F, [[5, 6, 16, 17]]])
        P = np.concatenate([P, P[:, :2] + 3.0], axis=1)
        gs = None
    elif op == "flip":
        F[draw(st.integers(0, 8))] = F[draw(st.integers(0, 8))][::-1]
    elif op == "dtype":
        P = P.astype(draw(st.sampled_from([np.complex128, np.bool_, "U12", np.float32, object])))
    elif op == "options":
        name = draw(st.sampled_from(["tol", "iso_tol", "planar_tol", "data_tol", "length"]))
        kw[name] = draw(st.sampled_from([np.nan, np.inf, -1.0, 0.0, 1e-300, 1e300, "x", None, 3.0]))
        if kw[name] is None and name in ("tol", "iso_tol", "planar_tol"):
            kw[name] = 1e-3
    elif op == "grid":
        gs = draw(st.sampled_from([(4, 4), (2, 8), (-4, -4), (4.0, 4.0), (4.5, 4), ("a", "b"), (16,), (0, 0)]))
    elif op == "velocities":
        kw["velocities"] = np.full(P.shape if draw(st.booleans()) else (1, 3), draw(st.sampled_from([0.0, np.nan])))
    return P, F, gs, kw


def _check_certify(P, F, gs, kw):
    Pc = np.array(P, copy=True)
    t = _clock()
    try:
        c = certify_sequence(P, F, gs, **kw)
    except AlgebraInputError as exc:
        _one_line(exc)
        c = None
    assert _clock() - t < CASE_LIMIT
    if c is not None:
        assert isinstance(c, Certificate) and c.verdict in ("flexible", "rigid", "inconclusive")
    if isinstance(P, np.ndarray) and P.dtype.kind == "f":
        np.testing.assert_array_equal(P, Pc)     # the caller's array is not modified
    return c


@FAST
@given(certify_inputs())
def test_certify_sequence_fuzzed(case):
    _check_certify(*case)


def test_certify_sequence_rejects_options_that_fake_flexible():
    """Found by fuzzing: length NaN or <= 0 gave `flexible` (defect 0) on a rigid mesh;
    tol inf said flexible."""
    q = cat.get("rigid_skew", rows=3, cols=3, seed=1, mode="single")
    for kw in (dict(length=np.nan), dict(length=-1.0), dict(length=0.0), dict(tol=np.inf), dict(tol=np.nan),
               dict(data_tol=-1.0), dict(iso_tol=0.0)):
        with pytest.raises(AlgebraInputError):
            certify_sequence(q.positions, q.faces, q.grid_shape, **kw)


# ----------------------------------------------------------------------------- the CLI

@st.composite
def cli_files(draw):
    kind = draw(st.sampled_from(["obj", "npz", "json", "bytes"]))
    if kind == "obj":
        return ".obj", draw(obj_texts()).encode()
    if kind == "npz":
        return ".npz", draw(npz_payloads())
    if kind == "json":
        return ".json", draw(exact_docs()).encode()
    return draw(st.sampled_from([".obj", ".npz", ".json", ".txt", ""])), draw(st.binary(max_size=300))


def _run_cli(args, capsys):
    from qmm.cli import main
    t = _clock()
    rc = main(args)                  # an uncaught exception fails the test: no traceback path
    assert _clock() - t < CASE_LIMIT
    err = capsys.readouterr().err
    assert rc in (0, 2), (rc, err[-300:])
    if rc == 2:
        lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("qmm: certify")]
        assert len(lines) == 1 and lines[0].startswith("qmm: error: "), err[-300:]
    assert "Traceback" not in err
    return rc


@FAST
@given(cli_files(), st.sampled_from([[], ["--tol", "1e-4"], ["--tol", "inf"], ["--tol", "nan"], ["--length", "nan"],
                                      ["--length", "-1"], ["--data-tol", "-1"], ["--iso-tol", "0"]]))
def test_cli_certify_fuzzed(tmp_path_factory, capsys, case, opts):
    suffix, data = case
    d = tmp_path_factory.mktemp("cli")
    p = d / f"input{suffix}"
    p.write_bytes(data)
    before = _sha(p)
    out = d / "cert.json"
    _run_cli(["certify", str(p), "--quiet", "--json", str(out)] + opts, capsys)
    assert _sha(p) == before
    assert sorted(os.listdir(d)) in (["cert.json", p.name], [p.name])


def test_cli_subprocess_bad_input_one_line(tmp_path):
    """The real entry point: exit 2, one `qmm: error:` line, no traceback, file unchanged."""
    p = tmp_path / "bad.npz"
    p.write_bytes(b"PK\x03\x04 truncated zip")
    before = _sha(p)
    r = subprocess.run([sys.executable, "-m", "qmm", "certify", str(p)], cwd=ROOT, capture_output=True, text=True,
                       timeout=CASE_LIMIT * 2)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert lines[-1].startswith("qmm: error: ") and "Traceback" not in r.stderr
    assert _sha(p) == before


# ----------------------------------------------------------------------------- slow: more cases, 10^5 vertices

@pytest.mark.slow
@SLOW
@given(obj_texts())
def test_read_obj_mutated_many(tmp_path_factory, text):
    test_read_obj_mutated.hypothesis.inner_test(tmp_path_factory, text)


@pytest.mark.slow
@SLOW
@given(npz_payloads())
def test_read_npz_fuzzed_many(tmp_path_factory, data):
    test_read_npz_fuzzed_arrays.hypothesis.inner_test(tmp_path_factory, data)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=_HC, database=None)
@given(certify_inputs())
def test_certify_sequence_fuzzed_many(case):
    _check_certify(*case)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=_HC, database=None)
@given(cli_files(), st.sampled_from([[], ["--tol", "1e-4"], ["--tol", "inf"], ["--length", "nan"]]))
def test_cli_certify_fuzzed_many(tmp_path_factory, capsys, case, opts):
    test_cli_certify_fuzzed.hypothesis.inner_test(tmp_path_factory, capsys, case, opts)


def _big_grid(m, seed=1):
    from numeric.mesh import grid_faces
    g = np.stack(np.meshgrid(np.arange(m, dtype=float), np.arange(m, dtype=float), indexing="ij"), -1).reshape(-1, 2)
    z = 0.1 * np.sin(g[:, 0]) * np.cos(0.7 * g[:, 1]) + 0.01 * np.random.default_rng(seed).standard_normal(len(g))
    return np.c_[g, z], grid_faces(m, m)


@pytest.mark.slow
def test_cli_1e5_vertices_bad_input_and_1e4_verdict(tmp_path, capsys):
    """A 317 x 317-vertex OBJ (100,489 vertices) with one NaN coordinate: `qmm: error:` within
    BIG_LIMIT; a 101 x 101-vertex one (10,201 vertices): a verdict within BIG_LIMIT.  Files
    unchanged.  (Certifying the 10^5-vertex mesh itself took more than 4.5 CPU minutes in
    this session: a performance matter, not a hang.)"""
    from numeric import QuadMesh
    from numeric.io import write_obj
    from qmm.cli import main
    V, F = _big_grid(317)
    bad = tmp_path / "big_nan.obj"
    write_obj(bad, QuadMesh(V, F, (317, 317)))
    bad.write_text(bad.read_text().replace("v ", "v nan ", 1))
    before = _sha(bad)
    t = _clock()
    rc = main(["certify", str(bad), "--quiet"])
    assert _clock() - t < BIG_LIMIT and rc == 2 and "qmm: error:" in capsys.readouterr().err
    assert _sha(bad) == before
    V, F = _big_grid(101)
    p = tmp_path / "mid.obj"
    write_obj(p, QuadMesh(V, F, (101, 101)))
    before = _sha(p)
    t = _clock()
    rc = main(["certify", str(p), "--quiet"])
    assert _clock() - t < BIG_LIMIT and rc == 0
    assert _sha(p) == before
