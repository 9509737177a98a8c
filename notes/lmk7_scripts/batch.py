import os; os.environ["OPENBLAS_NUM_THREADS"]="1"
import time, numpy as np, scipy.linalg as sla
from scipy.linalg import lapack
rng=np.random.default_rng(0)
def best(f,n=30):
    b=1e9
    for _ in range(n):
        c=time.process_time(); f(); b=min(b,time.process_time()-c)
    return 1e6*b
print("g x p | scipy dpotrf loop | cho_factor loop | np.linalg.cholesky stack | dpotrf one block-diagonal | np==scipy bits")
for g,p in [(19,9),(19,36),(19,54),(19,81),(19,135),(20,144),(40,144),(4,144)]:
    M=rng.normal(size=(g,p,p)); S=M@M.transpose(0,2,1)+p*np.eye(p)
    def loop():
        T=S.copy()
        for i in range(g):
            L,info=lapack.dpotrf(T[i].T,lower=1,clean=0,overwrite_a=1)
        return T
    def cho():
        T=S.copy()
        for i in range(g):
            sla.cho_factor(T[i].T,lower=True,overwrite_a=True,check_finite=False)
        return T
    def npc():
        return np.linalg.cholesky(S)
    BD=sla.block_diag(*S)
    def bd():
        T=np.asfortranarray(BD)
        lapack.dpotrf(T,lower=1,clean=0,overwrite_a=1)
    def copy(): S.copy()
    c=best(copy)
    a=best(loop)-c; b=best(cho)-c; d=best(npc); e=best(bd,5) if g*p<=3000 else float('nan')
    T=loop(); Ls=np.tril(T.transpose(0,2,1)); Ln=npc()
    print(f"{g} x {p} | {a:.0f} | {b:.0f} | {d:.0f} | {e:.0f} | {np.array_equal(Ls,Ln)} (max diff {np.abs(Ls-Ln).max():.1e})")
