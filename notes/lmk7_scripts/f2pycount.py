import sys, collections
sys.path.insert(0,'benchmarks'); sys.path.insert(0,'.')
import lm_iteration as li
import scipy.linalg.blas as blas, scipy.linalg.lapack as lapack
from numeric.lm import _CachedNormalEquations
from numeric.sparse import dense_rows, make_spd_solver
cnt = collections.Counter()
for mod in (blas, lapack):
    for name in dir(mod):
        f = getattr(mod, name)
        if type(f).__name__ == "fortran":
            def w(*a, _f=f, _n=name, **k):
                cnt[_n] += 1; return _f(*a, **k)
            setattr(mod, name, w)
for pb in ("joint","positions"):
  for nv in (16,49,169):
    res = {}
    for N in (4, 20):
        prob,_ = li.build(nv, N, pb)
        r,J = prob.evaluate(prob.x0); A,G,g = _CachedNormalEquations()(r,J,dense_rows(J))
        sol = make_spd_solver("auto", structure=prob.block_structure)
        sol(A, 1e-3, -g, lowrank=G)
        cnt.clear(); sol(A, 1e-3, -g, lowrank=G); res[N] = dict(cnt)
    per = {k: (res[20].get(k,0)-res[4].get(k,0))/16 for k in set(res[20])|set(res[4])}
    print(pb, nv, sol.name, "per added position per solve:", {k: round(v,1) for k,v in sorted(per.items())}, "total", round(sum(per.values()),1))
