"""The certified loop's CPU by stage on Table 1 rows (issue 12 item 1, loop6).

Run:  python benchmarks/certified_loop.py [--rows 17a,17b,17c,18b,18c,f17a,f22,f5/23l] [--repeat R]
                                           [--tree /path/to/other/checkout] [--markdown]

Per row, the route that certifies it:
  17a            table1's interpolation row (N = 4, the loop densifies to Theorem 3.2's count)
  5/23l 16a 16c 18a  table1's other flexion rows (their ``certify``: the certified loop of the row's flexion)
  17b 17c 18b 18c  (also 16b 16d 23r)  table1's class route (qmm.pipelines.class_refine.class_refinement: the class fits,
                 then the certified loop of the nearest class's exact flexion)
  f17a f22 f5/23l  benchmarks/flex_table1.py's flexion rows at N = 20 (solve + certified loop)
  xvoss xtnet xrigid xmiura  inputs not in Table 1 (EXTRA below)
and, inside its certified loop (qmm.pipelines.certified.certified_sequence), the CPU seconds
(time.process_time) of each stage: polish (numeric.polish behind qmm.pipelines.polishing), certify
(algebra.certificate), densify (numeric.densify), collisions (algebra.collisions, once on the final
sequence) and the rest of the loop (assessment, metrics, partial motion), measured by wrapping the
loop module's names.  Also the route's whole CPU, the verdict, N and E_max of the certified sequence.

``--tree`` runs another checkout's numeric / algebra / qmm (and its benchmarks' row builders) with this
script: alternate it with this tree under the same load for a before/after table.  Per row the run
with the least route CPU of ``--repeat`` is shown (caches emptied between runs, _common.cold_caches).
"""
from __future__ import annotations

import argparse
import sys
import time

import _common  # noqa: E402,I001  (benchmarks/_common.py: the repository and benchmarks/ on sys.path)

ROWS = ("17a", "17b", "17c", "18b", "18c", "f17a", "f22", "f5/23l")
#: table1 rows certified as computed (table1.certify: the row's own flexion, no class route).
DIRECT = ("17a", "5/23l", "16a", "16c", "18a")
#: Inputs not in Table 1 (``--rows x...``): another seed of a catalogue class refined in its class, a
#: rigid mesh that must stay rigid, and a flexion through Miura-ori's flat-folded state (self-intersecting:
#: its collision must still be reported).
EXTRA = ("xvoss", "xtnet", "xrigid", "xmiura")
STAGES = ("polish", "certify", "densify", "collisions")


class _Clock:
    """CPU seconds per stage of the certified loop, by wrapping qmm.pipelines.certified's names."""

    def __init__(self):
        import qmm.pipelines.certified as C
        self.C = C
        self.cpu = dict.fromkeys(STAGES + ("loop",), 0.0)
        self.calls = dict.fromkeys(STAGES + ("loop",), 0)
        for stage, name in (("polish", "polish"), ("certify", "certify_once"), ("densify", "densify"),
                            ("collisions", "_with_collisions")):
            setattr(C, name, self._wrap(stage, getattr(C, name)))
        # the loop itself, under every name it was imported as
        import importlib
        loop = self._wrap("loop", C.certified_sequence)
        for mod in ("qmm.pipelines.certified", "qmm.pipelines", "qmm.pipelines.class_refine",
                    "qmm.pipelines.flexion", "qmm.pipelines.remesh"):
            m = importlib.import_module(mod)
            if hasattr(m, "certified_sequence"):
                setattr(m, "certified_sequence", loop)

    def _wrap(self, stage, fn):
        def timed(*a, **k):
            c0 = time.process_time()
            try:
                return fn(*a, **k)
            finally:
                self.cpu[stage] += time.process_time() - c0
                self.calls[stage] += 1
        return timed

    def reset(self):
        for k in self.cpu:
            self.cpu[k], self.calls[k] = 0.0, 0


def _route(name, cache):
    """Run row ``name``'s certifying route: ``(PipelineResult, route CPU seconds)``.  As in the
    tables: a flex row's CPU is its solve and certified loop; table1's 17a the interpolation (its
    ``Row.cpu``) plus the certified loop; a class row the class route (fits and loop), the coarse
    row it starts from built once beforehand (not timed)."""
    if name.startswith("x"):
        return _extra(name)
    if name.startswith("f"):
        import flex_table1
        kind, data = flex_table1.starts()[name[1:]]
        c0 = time.process_time()
        res = flex_table1.run_row(kind, data)
        from qmm.pipelines import PipelineOptions, StageTime, certified_sequence
        free = not res.exact and (kind == "interpolate" or res.meta.get("input_position", 0) is None)
        pr = certified_sequence(res.sequence, PipelineOptions(free_base=free), reference=int(res.reference),
                                solve=StageTime(res.time, res.iterations, 1))
        return pr, time.process_time() - c0
    import table1
    if name in DIRECT:
        row = table1.build_rows([name])[0]          # its cpu: the solve alone (table1's column)
        c0 = time.process_time()
        pr = table1.certify(row)[0]
        return pr, row.cpu + time.process_time() - c0
    _route_rows(name, cache)
    c0 = time.process_time()
    run, _, _ = table1.class_route(cache[name])
    return run.pipeline, time.process_time() - c0


def _extra(name):
    import numpy as np
    from qmm.pipelines import PIPELINE_OPTIONS, certified_sequence
    from numeric import MeshSequence
    from numeric.catalog import miura_ori, rigid_skew, t_net, voss_net
    c0 = time.process_time()
    if name in ("xvoss", "xtnet"):
        from qmm.pipelines.class_refine import class_refinement
        seq = voss_net(3, 4, seed=7, n_positions=4) if name == "xvoss" else t_net(3, 4, seed=3, n_positions=4)
        pr = class_refinement(seq, 1, n_positions=4).pipeline
    elif name == "xrigid":
        pr = certified_sequence(rigid_skew(3, 3, seed=9, n_positions=4), PIPELINE_OPTIONS)
    else:
        gamma = np.pi / 3
        seq = miura_ori(3, 4, n_positions=6, t_range=(0.5 * gamma, 0.97 * gamma))
        mirror = seq.positions[::-1].copy()
        mirror[..., 1] *= -1                 # past psi = gamma: the mirror image, through the flat-folded state
        P = np.concatenate([seq.positions, mirror])
        pr = certified_sequence(MeshSequence(P, seq.faces, seq.grid_shape), PIPELINE_OPTIONS)
    return pr, time.process_time() - c0


#: The coarse row each class row starts from (table1.build_rows builds its chain).
COARSE = {"16b": "16a", "16d": "16c", "17b": "17a", "17c": "17a", "18b": "18a", "18c": "18a", "23r": "5/23l"}


def _route_rows(name, cache):
    """Build (once) the row a class route starts from (with its coarse row), before its timing."""
    import table1
    if name not in cache:
        cache.update({r.name: r for r in table1.build_rows([COARSE[name], name])})


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default=",".join(ROWS))
    ap.add_argument("--repeat", type=_common.positive_int, default=1)
    ap.add_argument("--tree", default=None, help="another checkout to measure (before/after tables)")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    known = tuple(dict.fromkeys((*ROWS, *DIRECT, *COARSE, *EXTRA)))
    unknown = sorted(set(r for r in args.rows.split(",") if r) - set(known))
    if unknown:
        ap.error(f"unknown rows {', '.join(unknown)}; choose from {', '.join(known)}")
    tree = _common.use_tree(args.tree) if args.tree else _common.ROOT
    n_mod = _common.warm_imports()
    clock = _Clock()
    print(_common.header("certified loop by stage", repeat=args.repeat,
                         extra=(f"tree {tree} at commit {_common.commit(tree)}", f"{n_mod} modules imported")))
    wanted = [r for r in args.rows.split(",") if r]
    cache, out = {}, []
    for name in wanted:
        best = None
        for _ in range(max(1, args.repeat)):
            _common.cold_caches()
            if name in COARSE:
                _route_rows(name, cache)
            clock.reset()
            pr, cpu = _route(name, cache)
            if best is None or cpu < best[0]:
                best = (cpu, dict(clock.cpu), pr)
        cpu, st, pr = best
        rest = st["loop"] - sum(st[k] for k in STAGES)
        out.append([name, f"{cpu:.2f}", f"{st['loop']:.2f}"] + [f"{st[k]:.2f}" for k in STAGES]
                   + [f"{rest:.2f}", pr.verdict + (" (premises hold)" if pr.premises_hold else
                                                    " (rests on the defect)" if pr.rests_on_defect else ""),
                      str(pr.n_positions), f"{pr.e_max:.1e}",
                      "-" if pr.certificate is None or pr.certificate.collisions is None
                      else pr.certificate.collisions["status"]])
        print(f"  [{name}] {pr.summary()}", file=sys.stderr, flush=True)
    import flex_table1
    flex_table1._table(["row", "route CPU [s]", "loop CPU [s]", "polish", "certify", "densify", "collisions",
                        "rest of loop", "verdict", "N", "E_max", "collisions"], out, args.markdown)


if __name__ == "__main__":
    main()
