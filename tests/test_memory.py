"""numeric.memory: refusing rounds that would exceed memory (issue 5 "Bad input")."""
import numpy as np
import pytest

from numeric import MeshError
from numeric.mesh import grid_faces
from numeric.jacobian_model import jacobian_pattern
from numeric.meminfo import available_memory_bytes
from numeric.memory import FILL_TABLE, check_memory, estimate_refine_memory, factor_fill_ratio
from numeric.subdivision import catmull_clark

from meshes_for_tests import cube, cylinder, star, strip_2xn


def _meshes():
    yield "grid", grid_faces(4, 4), 16
    yield "strip", strip_2xn(16)[1], 51
    for n in (3, 6):
        V, F = star(n)
        yield f"star{n}", F, len(V)
    V, F = cube()
    yield "cube", F, 8
    V, F = cylinder()
    yield "cylinder", F, len(V)


@pytest.mark.parametrize("name,F,nV", list(_meshes()), ids=[m[0] for m in _meshes()])
def test_counts_match_real_subdivision(name, F, nV):
    est = estimate_refine_memory(F, nV, rounds=3, n_positions=5)
    assert est.rounds == 3
    for level in est.levels[1:]:
        sub = catmull_clark(F, nV)
        F, nV = sub.F, sub.n_fine
        assert (level.n_vertices, level.n_faces, level.nnz_S) == (sub.n_fine, sub.F.shape[0], sub.S.nnz)


@pytest.mark.parametrize("N,k,norm", [(1, 2, False), (3, 0, False), (3, 1, False),
                                      (4, 2, False), (3, 2, True)])
def test_jacobian_counts_match_the_explicit_pattern(N, k, norm):
    for F, nV in [(grid_faces(3, 5), 15), (star(5)[1], 11)]:
        est = estimate_refine_memory(F, nV, 0, N, flexion_order=k, flexion_norm=norm).levels[0]
        J = jacobian_pattern(F, nV, N, k, norm)
        assert J.shape == (est.jacobian_rows, est.jacobian_cols)
        assert J.nnz == est.jacobian_nnz
        assert (J.T @ J).nnz == est.normal_nnz


def test_table1_row_sizes():
    # Table 1 row 16b: 585 vertices, 512 faces after two rounds of the 2 x 16 strip
    est = estimate_refine_memory(strip_2xn(16)[1], 51, rounds=2, n_positions=6)
    assert [(lv.n_vertices, lv.n_faces) for lv in est.levels] == [(51, 32), (165, 128), (585, 512)]
    assert est.peak_bytes >= est.levels[-1].jacobian_bytes + est.levels[-1].normal_bytes


def test_peak_grows_with_rounds_and_huge_rounds_do_not_overflow():
    F = grid_faces(4, 4)
    peaks = [estimate_refine_memory(F, 16, r, 20).peak_bytes for r in range(5)]
    assert all(b > a for a, b in zip(peaks, peaks[1:]))
    big = estimate_refine_memory(F, 16, 30, 20)
    assert big.levels[-1].n_faces == 9 * 4 ** 30
    with pytest.raises(MeshError, match=r"refusing: 30 round\(s\) of N=20 positions.*GiB"):
        check_memory(big, available=24 * 2 ** 30)


def test_check_memory_passes_when_it_fits():
    est = estimate_refine_memory(grid_faces(4, 4), 16, 2, 20)
    check_memory(est, available=est.peak_bytes)          # the upper bound fits
    sparse = est.peak_bytes_for(2 ** 20)                 # little memory: the multifrontal model
    assert est.levels[-1].auto_solver(2 ** 20) == "multifrontal"
    assert sparse < est.peak_bytes
    check_memory(est, available=sparse)
    with pytest.raises(MeshError) as err:
        check_memory(est, available=sparse - 1)
    assert "\n" not in str(err.value) and "169 vertices" in str(err.value)


def test_memory_estimate_counts_the_dense_block_arrow_factor():
    """The dense blocks of numeric.sparse.linsolve's block-arrow solver: per position a
    (9 nV)^2 block and a (3 nV)^2 coupling (order 2), float64."""
    est = estimate_refine_memory(grid_faces(4, 4), 16, 2, 20)
    lv = est.levels[-1]
    assert lv.dense_bytes == 8 * 20 * ((9 * 169) ** 2 + (3 * 169) ** 2)
    assert est.peak_bytes >= lv.dense_bytes


def test_multifrontal_model_follows_the_measured_table():
    """The multifrontal factor model: the measured entries per position at the table's sizes,
    growing in between and beyond; "auto" takes it above the block-arrow threshold."""
    from numeric.memory import MULTIFRONTAL_TABLE, multifrontal_entries
    for nV, entries, work in MULTIFRONTAL_TABLE:
        e, w = multifrontal_entries(nV)
        assert e == pytest.approx(entries, rel=1e-12) and w == pytest.approx(work, rel=1e-12)
    sizes = [4, 16, 100, 625, 5000, 10 ** 5]
    ent = [multifrontal_entries(n)[0] for n in sizes]
    assert all(b > a for a, b in zip(ent, ent[1:]))
    assert multifrontal_entries(169, 0)[0] < multifrontal_entries(169, 2)[0]
    est = estimate_refine_memory(grid_faces(4, 4), 16, 3, 20)
    lv = est.levels[-1]                                   # 625 vertices
    assert lv.auto_solver(24 * 2 ** 30) == "multifrontal" and est.levels[0].auto_solver(2 ** 30) == "blockarrow"
    assert lv.multifrontal_bytes >= 8 * 20 * MULTIFRONTAL_TABLE[3][1] + 2 * 8 * (3 * 625) ** 2
    assert lv.multifrontal_bytes < lv.dense_bytes / 5


def test_available_memory_from_meminfo(tmp_path):
    p = tmp_path / "meminfo"
    p.write_text("MemTotal:       25165824 kB\nMemFree:         1000 kB\nMemAvailable:   2048 kB\n")
    assert available_memory_bytes(str(p)) == 2048 * 1024
    p.write_text("MemTotal:       25165824 kB\nMemFree:         1000 kB\n")
    assert available_memory_bytes(str(p)) == 1000 * 1024
    assert available_memory_bytes() > 0  # the real /proc/meminfo (or sysconf)


@pytest.mark.parametrize("kw,msg", [(dict(rounds=-1), "rounds"), (dict(n_positions=0), "n_positions"),
                                    (dict(flexion_order=3), "flexion_order"),
                                    (dict(fill_ratio=0.5), "fill_ratio")])
def test_bad_arguments(kw, msg):
    args = dict(rounds=1, n_positions=2)
    args.update(kw)
    with pytest.raises(MeshError, match=msg):
        estimate_refine_memory(grid_faces(3, 3), 9, **args)


def test_fill_ratio_follows_the_measured_table():
    for nV, fill in FILL_TABLE:
        assert factor_fill_ratio(nV) == pytest.approx(fill, rel=1e-12)
    sizes = [4, 16, 100, 625, 5000, 9409, 40000, 10 ** 6]
    fills = [factor_fill_ratio(n) for n in sizes]
    assert all(b >= a for a, b in zip(fills, fills[1:])) and fills[0] >= 1.0
    est = estimate_refine_memory(grid_faces(4, 4), 16, 2, 20)
    assert [lv.fill_ratio for lv in est.levels] == [factor_fill_ratio(n) for n in (16, 49, 169)]
    fixed = estimate_refine_memory(grid_faces(4, 4), 16, 2, 20, fill_ratio=3.0).levels[-1]
    lower = (fixed.normal_nnz + fixed.jacobian_cols) // 2
    assert fixed.factor_nnz == 3 * lower


def test_nnz_S_is_an_upper_bound_when_faces_share_two_edges():
    F = np.array([[0, 1, 2, 3], [0, 3, 2, 4]])
    est = estimate_refine_memory(F, 5, 1, 1).levels[1]
    assert est.nnz_S >= catmull_clark(F, 5).S.nnz
