"""numeric.memory: refusing rounds that would exceed memory (issue 5 "Bad input").

The model is checked against what the code really holds: the Jacobian of the
problem numeric.flexion builds (numeric.problem.Problem), the dense blocks of
its block-arrow partition, the multifrontal factor and SuperLU's fill of its
normal matrix, and the peak of a real refinement measured by tracemalloc in a
fresh interpreter.
"""
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from numeric import MeshError
from numeric.mesh import grid_faces
from numeric.jacobian_model import jacobian_pattern
from numeric.meminfo import available_memory_bytes
from numeric.memory import FILL_TABLE, check_memory, estimate_refine_memory, factor_fill_ratio
from numeric.subdivision import catmull_clark
from numeric.energies import Weights
from numeric.flexion import _build
from numeric.lm import normal_equations
from numeric.sparse import MultifrontalCholesky, dense_rows, factor_statistics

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


def _real_problem(V, F, N, k, norm=True, seed=0):
    """The joint problem numeric.refine solves (every position free, Table 1's weights;
    c_fl,norm (17) unless ``norm`` is False) at random positions near ``V``."""
    rng = np.random.default_rng(seed)
    P = np.asarray(V, dtype=float)[None] + 0.05 * rng.normal(size=(N,) + np.shape(V))
    D1, D2 = rng.normal(size=P.shape), rng.normal(size=P.shape)
    _, prob = _build(P, F, reference=0, fixed=[], order=k, fixed_face=0,
                     weights=Weights() if norm else Weights(n2=0.0), handle_s=None,
                     D1=D1 if k >= 1 else None, D2=D2 if k == 2 else None)
    return prob


def _grid_vertices(r, c):
    i, j = np.meshgrid(np.arange(r), np.arange(c), indexing="ij")
    return np.stack([j, i, 0.3 * np.sin(i + 2 * j)], -1).reshape(-1, 3).astype(float)


@pytest.mark.parametrize("N,k,norm", [(1, 2, False), (3, 0, False), (3, 1, False),
                                      (4, 2, False), (3, 2, True)])
def test_jacobian_counts_match_the_real_problem(N, k, norm):
    """Rows, columns and nonzeros of the Jacobian and of J^T J of the model are those of
    the Problem numeric.flexion builds; the model's explicit pattern has the same sizes."""
    for V, F in [(_grid_vertices(3, 5), grid_faces(3, 5)), star(5)]:
        nV = len(V)
        est = estimate_refine_memory(F, nV, 0, N, flexion_order=k, flexion_norm=norm).levels[0]
        prob = _real_problem(V, F, N, k, norm)
        J = prob.jacobian(prob.x0)
        assert J.shape == (est.jacobian_rows, est.jacobian_cols)
        assert J.nnz == est.jacobian_nnz
        assert (J.T @ J).nnz == est.normal_nnz
        P = jacobian_pattern(F, nV, N, k, norm)
        assert P.shape == J.shape and P.nnz == J.nnz and (P.T @ P).nnz == (J.T @ J).nnz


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


@pytest.mark.parametrize("N,k", [(2, 0), (4, 1), (5, 2)])
def test_dense_block_arrow_bytes_bound_the_real_partition(N, k):
    """The dense blocks the block-arrow solver holds for the real problem
    (BlockArrow.dense_bytes of its partition): the model counts every block and
    one (3 nV)^2 hub coupling per position -- at most one coupling more than held."""
    V, F = _grid_vertices(4, 4), grid_faces(4, 4)
    real = _real_problem(V, F, N, k).block_structure.dense_bytes()
    model = estimate_refine_memory(F, 16, 0, N, flexion_order=k).levels[0].dense_bytes
    assert real <= model <= real + 8 * (3 * 16) ** 2


def test_multifrontal_model_follows_the_measured_table():
    """The multifrontal factor model grows with the mesh between and beyond the table's
    sizes, with the derivative order; "auto" takes it above the block-arrow threshold."""
    from numeric.memory import MULTIFRONTAL_TABLE, multifrontal_entries
    sizes = [4, 16, 100, 625, 5000, 10 ** 5]
    ent = [multifrontal_entries(n)[0] for n in sizes]
    assert all(b > a for a, b in zip(ent, ent[1:]))
    assert multifrontal_entries(169, 0)[0] < multifrontal_entries(169, 2)[0]
    est = estimate_refine_memory(grid_faces(4, 4), 16, 3, 20)
    lv = est.levels[-1]                                   # 625 vertices
    assert lv.auto_solver(24 * 2 ** 30) == "multifrontal" and est.levels[0].auto_solver(2 ** 30) == "blockarrow"
    assert lv.multifrontal_bytes >= 8 * 20 * MULTIFRONTAL_TABLE[3][1] + 2 * 8 * (3 * 625) ** 2
    assert lv.multifrontal_bytes < lv.dense_bytes / 5


@pytest.mark.parametrize("rounds", [0, 1])
def test_multifrontal_table_is_the_real_factor(rounds):
    """MULTIFRONTAL_TABLE's stored entries per position (16 and 49 vertices) are
    those of MultifrontalCholesky on the real problem of a refined grid, N = 20."""
    from numeric.memory import multifrontal_entries
    from numeric.starts import random_skew_grid
    m = random_skew_grid(3, 3, seed=1)
    V, F, gs = m.V, m.F, (4, 4)
    for _ in range(rounds):
        sub = catmull_clark(F, len(V), gs)
        V, F, gs = sub.apply(V), np.asarray(sub.F), sub.grid_shape
    N = 20
    prob = _real_problem(V, F, N, 2, seed=3)
    J = prob.jacobian(prob.x0)
    r = prob.residuals(prob.x0)
    A, G, g = normal_equations(r, J, dense_rows(J))
    mf = MultifrontalCholesky(prob.block_structure.blocks)
    mf(A, 1e-3, g, lowrank=G)
    st = factor_statistics(mf)
    per_position = (st["factor_entries"] - st["hub"] ** 2) / N
    assert per_position == pytest.approx(multifrontal_entries(len(V))[0], rel=0.01)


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


@pytest.mark.parametrize("r,c", [(4, 4), (7, 7)])
def test_fill_table_is_superlu_fill_of_the_real_normal_matrix(r, c):
    """FILL_TABLE at 16 and 49 vertices is SuperLU's fill (symmetric mode, MMD on A^T + A)
    of the real problem's normal matrix (N = 20): within 10 % (measured 7.5 % and 0.1 %;
    the variables are numbered in another order than in benchmarks/factor_fill.py, and
    MMD breaks ties by that order)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    V, F = _grid_vertices(r, c), grid_faces(r, c)
    prob = _real_problem(V, F, 20, 2, norm=False)
    J = prob.jacobian(prob.x0)
    A = (J.T @ J).tocsc() + 1e-3 * sp.identity(J.shape[1], format="csc")
    lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True, "Equil": False})
    assert lu.L.nnz / sp.tril(A).nnz == pytest.approx(factor_fill_ratio(r * c), rel=0.10)
    assert dict(FILL_TABLE)[r * c] == factor_fill_ratio(r * c)


def test_fill_ratio_grows_with_the_mesh():
    sizes = [4, 16, 100, 625, 5000, 9409, 40000, 10 ** 6]
    fills = [factor_fill_ratio(n) for n in sizes]
    assert all(b >= a for a, b in zip(fills, fills[1:])) and fills[0] >= 1.0
    fixed = estimate_refine_memory(grid_faces(4, 4), 16, 2, 20, fill_ratio=3.0).levels[-1]
    lower = (fixed.normal_nnz + fixed.jacobian_cols) // 2
    assert fixed.factor_nnz == 3 * lower


def test_nnz_S_is_an_upper_bound_when_faces_share_two_edges():
    F = np.array([[0, 1, 2, 3], [0, 3, 2, 4]])
    est = estimate_refine_memory(F, 5, 1, 1).levels[1]
    assert est.nnz_S >= catmull_clark(F, 5).S.nnz


_PEAK = textwrap.dedent("""
    import json, sys, tracemalloc
    from numeric.catalog import miura_ori
    from numeric.meminfo import available_memory_bytes
    from numeric.memory import estimate_refine_memory
    from numeric.refine import refine_sequence
    m, N, rounds = map(int, sys.argv[1:4])
    seq = miura_ori(m, m, n_positions=N)
    est = estimate_refine_memory(seq.faces, seq.n_vertices, rounds, N)
    avail = available_memory_bytes()
    tracemalloc.start()
    res = refine_sequence(seq, rounds=rounds, tol=1e-4)
    peak = tracemalloc.get_traced_memory()[1]
    print(json.dumps(dict(estimate=est.peak_bytes_for(avail), peak=peak, ok=bool(res.success))))
""")


def _measured_peak(m, N, rounds):
    """(estimate, tracemalloc peak) of refining a Miura-ori m x m, in a fresh interpreter."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = dict(os.environ, PYTHONPATH=root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", _PEAK, str(m), str(N), str(rounds)], env=env,
                         capture_output=True, text=True, check=True, timeout=600)
    rec = json.loads(out.stdout.strip().splitlines()[-1])
    assert rec["ok"]
    return rec["estimate"], rec["peak"]


def test_estimate_is_the_measured_peak_of_a_small_refinement():
    """A Miura-ori 2x2 (N = 4) refined once (25 vertices): the estimate is the peak
    tracemalloc measures to within a factor 2 (measured 0.72: fixed costs the model
    leaves out weigh most at the smallest sizes)."""
    est, peak = _measured_peak(2, 4, 1)
    assert 0.5 * peak <= est <= 2.0 * peak


@pytest.mark.slow
def test_estimate_is_the_measured_peak_of_a_larger_refinement():
    """A Miura-ori 3x3 (N = 4) refined twice (169 vertices): within 25 % (measured 1.10)."""
    est, peak = _measured_peak(3, 4, 2)
    assert 0.75 * peak <= est <= 1.25 * peak
