"""The size budget of certify_sequence / `qmm certify` (issue 10, item 4: 10^5-vertex inputs give a verdict
within a stated limit, never a hang): ``max_submeshes`` (algebra.tolerances.MAX_SUBMESHES)."""
import time

import numpy as np
import pytest

import numeric.catalog as cat
from algebra.certificate import certify_sequence
from algebra.errors import AlgebraInputError
from algebra.tolerances import MAX_SUBMESHES


def test_flexible_needs_every_submesh_within_the_budget():
    """A closed-form translational net (36 submeshes) is `flexible`; certified on 5 of them it is
    `inconclusive`, and the reason says why (the full certification is the independent check)."""
    q = cat.get("translational_net", rows=8, cols=8, n_positions=5)
    full = certify_sequence(q.positions, q.faces, q.grid_shape)
    assert full.verdict == "flexible" and full.budget is None and len(full.submeshes) == 36
    part = certify_sequence(q.positions, q.faces, q.grid_shape, max_submeshes=5)
    assert part.verdict == "inconclusive" and len(part.submeshes) == 5
    assert part.budget == {"n_submeshes": 36, "certified": 5, "max_submeshes": 5}
    assert "5 of the mesh's 36" in part.reasons[0] and "needs every submesh" in part.reasons[0]
    origins = {s.origin for s in part.submeshes}            # spread over the mesh, not the first five
    assert (0, 0) in origins and (5, 5) in origins


def test_rigid_from_part_of_the_submeshes():
    """A random rigid grid: one certifiably rigid submesh of the budget makes it rigid, as the full
    certification says too."""
    q = cat.get("rigid_skew", rows=7, cols=7, seed=2, mode="single")
    full = certify_sequence(q.positions, q.faces, q.grid_shape)
    part = certify_sequence(q.positions, q.faces, q.grid_shape, max_submeshes=3)
    assert full.verdict == part.verdict == "rigid" and len(part.submeshes) == 3
    assert "one certifiably rigid submesh" in part.reasons[-1]
    assert not any(r.startswith("with --tol above") for r in part.reasons)


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "10"])
def test_bad_budget_is_a_one_line_error(bad):
    q = cat.get("translational_net", rows=4, cols=4, n_positions=2)
    with pytest.raises(AlgebraInputError, match="max_submeshes"):
        certify_sequence(q.positions, q.faces, q.grid_shape, max_submeshes=bad)


def test_cli_max_submeshes(tmp_path, capsys):
    from qmm.cli import main
    q = cat.get("translational_net", rows=6, cols=6, n_positions=3)
    p = tmp_path / "t.npz"
    np.savez(p, positions=q.positions, faces=q.faces, grid_shape=np.array(q.grid_shape))
    assert main(["certify", str(p), "-q", "--max-submeshes", "4"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("inconclusive") and "4 of the mesh's 16" in out
    assert main(["certify", str(p), "-q", "--max-submeshes", "0"]) == 2
    assert "qmm: error: --max-submeshes must be positive" in capsys.readouterr().err


BIG_CPU_LIMIT = 600.0     # CPU seconds: the stated limit for a 10^5-vertex input (notes/soundbranch.md)


@pytest.mark.slow
def test_1e5_vertices_single_and_sequence_within_the_limit(tmp_path, capsys):
    """`qmm certify` on a 317 x 317-vertex OBJ (100,489 vertices, one position, rigid) and on a
    316 x 316-face translational net in 3 positions: a verdict within BIG_CPU_LIMIT CPU seconds, from
    MAX_SUBMESHES submeshes (the budget named in the output); the input files unchanged."""
    import hashlib
    from numeric import QuadMesh
    from numeric.io import write_obj
    from numeric.mesh import grid_faces
    from qmm.cli import main
    m = 317
    g = np.stack(np.meshgrid(np.arange(m, dtype=float), np.arange(m, dtype=float), indexing="ij"), -1).reshape(-1, 2)
    z = 0.1 * np.sin(g[:, 0]) * np.cos(0.7 * g[:, 1]) + 0.01 * np.random.default_rng(1).standard_normal(len(g))
    single = tmp_path / "big.obj"
    write_obj(single, QuadMesh(np.c_[g, z], grid_faces(m, m), (m, m)))
    q = cat.get("translational_net", rows=m - 1, cols=m - 1, n_positions=3)
    seq = tmp_path / "big.npz"
    np.savez(seq, positions=q.positions, faces=q.faces, grid_shape=np.array(q.grid_shape))
    for path, verdict in ((single, "rigid"), (seq, None)):
        before = hashlib.sha256(path.read_bytes()).hexdigest()
        t = time.process_time()
        assert main(["certify", str(path), "-q"]) == 0
        assert time.process_time() - t < BIG_CPU_LIMIT
        out = capsys.readouterr().out
        assert f"{MAX_SUBMESHES} of the mesh's {(m - 3) ** 2}" in out
        assert verdict is None or out.startswith(verdict)
        assert hashlib.sha256(path.read_bytes()).hexdigest() == before
