import sys, time, collections
tree = sys.argv[1]; rows = sys.argv[2].split(",")
sys.path.insert(0, tree + "/benchmarks"); sys.path.insert(0, tree)
import class_fits as cf
import qmm.pipelines.class_refine as cr, qmm.pipelines.certified as ce, qmm.pipelines.flexion as fl
import algebra.certificate as ac, algebra.collisions as acol
acc = collections.Counter()
def wrap(mod, name, label=None):
    f = getattr(mod, name)
    def g(*a, **k):
        c0 = time.process_time()
        try: return f(*a, **k)
        finally: acc[label or name] += time.process_time() - c0
    setattr(mod, name, g)
wrap(cr, "subdivided_reference"); wrap(cr, "aligned_distance")
for c in ("translational", "voss", "tnet", "helical", "skew_vhedron"):
    f = cr._FITTERS[c]
    def mk(f, c):
        def g(*a, **k):
            c0 = time.process_time()
            try: return f(*a, **k)
            finally: acc["fit " + c] += time.process_time() - c0
        return g
    cr._FITTERS[c] = mk(f, c)
wrap(cr, "_deferred")
import numeric.voss_refine as vr
orig_cs = cr.certified_sequence
def cs(exact, *a, **k):
    c0 = time.process_time()
    try: return orig_cs(exact, *a, **k)
    finally: acc["certified_sequence"] += time.process_time() - c0
cr.certified_sequence = cs
orig_flex = cr._certified
def _cert(fit, n, *a):
    f0 = fit.flexion
    def flex(k):
        c0 = time.process_time()
        try: return f0(k)
        finally: acc["flexion"] += time.process_time() - c0
    object.__setattr__(fit, "flexion", flex) if False else None
    c0 = time.process_time()
    ex = f0(n); acc["flexion(n) once"] += time.process_time() - c0
    return orig_flex(fit, n, *a)
wrap(ce, "certify_sequence") if hasattr(ce, "certify_sequence") else None
wrap(ac, "certify_sequence"); wrap(acol, "check_collisions")
wrap(ce._Loop, "polish") if hasattr(ce, "_Loop") else None
wrap(ce, "_result")
data = cf.table_rows(set(rows))
for r in rows:
    seq, rounds, ref, n = data[r]
    cr.class_refinement(seq, rounds, reference=ref, n_positions=n)
    best = None
    for k in range(5):
        acc.clear()
        c0 = time.process_time()
        run = cr.class_refinement(seq, rounds, reference=ref, n_positions=n)
        tot = time.process_time() - c0
        if best is None or tot < best[0]: best = (tot, dict(acc))
    tot, a = best
    print(r, f"total {tot:.3f}")
    for kk, v in sorted(a.items(), key=lambda x: -x[1]): print(f"   {kk:25s} {v:.4f}")
    known = sum(v for kk, v in a.items() if kk.startswith("fit") or kk in ("subdivided_reference", "certified_sequence", "aligned_distance", "_deferred"))
    print("   other", f"{tot - known:.4f}")
