"""In one process: the solver of main f15ca04 (/tmp/base7, loaded as numeric_old) and this branch's,
alternating on the same normal equations; CPU ms per factorisation + solve (as LM calls it), best of R."""
import os, sys, time, importlib.util
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, "/work/wt/lmk7/benchmarks"); sys.path.insert(0, "/work/wt/lmk7")
spec = importlib.util.spec_from_file_location("numeric_old", "/tmp/base7/numeric/__init__.py",
                                              submodule_search_locations=["/tmp/base7/numeric"])
old = importlib.util.module_from_spec(spec); sys.modules["numeric_old"] = old; spec.loader.exec_module(old)
import numeric_old.sparse as old_sparse
import numeric_old.sparse.blockarrow as old_ba
import numpy as np
import lm_iteration as li
from numeric.lm import _CachedNormalEquations
from numeric.sparse import dense_rows, make_spd_solver
from numeric.sparse.heap import retained_heap
R = int(sys.argv[1]) if len(sys.argv) > 1 else 10
print(f"# solver A/B in one process (load {os.getloadavg()[0]:.1f}, {time.strftime('%H:%M')}), CPU ms per call, best of {R}, alternating")
print("| problem | N | |V| | solver | main f15ca04 | lmk7 | change | same bits |")
print("|---|---|---|---|---|---|---|---|")
for pb in ("joint", "positions"):
    for N in (4, 20):
        for nv in (16, 49, 169):
            prob, _ = li.build(nv, N, pb)
            r, J = prob.evaluate(prob.x0)
            A, G, g = _CachedNormalEquations()(r, J, dense_rows(J))
            mu = 1e-6 * float(A.diagonal().max())
            new = make_spd_solver("auto", structure=prob.block_structure)
            st = prob.block_structure
            oldst = old_ba.BlockArrow(st.blocks, coupled=st.coupled)
            olds = old_sparse.make_spd_solver("auto", structure=oldst)
            assert olds.name == new.name
            with retained_heap():
                h_new = new(A, mu, -g, lowrank=G); h_old = olds(A, mu, -g, lowrank=G)
                bo = bn = 1e9
                for _ in range(R):
                    c = time.process_time(); olds(A, mu, -g, lowrank=G); bo = min(bo, time.process_time() - c)
                    c = time.process_time(); new(A, mu, -g, lowrank=G); bn = min(bn, time.process_time() - c)
            print(f"| {pb} | {N} | {nv} | {new.name} | {1e3*bo:.2f} | {1e3*bn:.2f} | {100*(bn/bo-1):+.1f} % | {np.array_equal(h_new, h_old)} |", flush=True)
print(f"load at the end {os.getloadavg()[0]:.1f}")
