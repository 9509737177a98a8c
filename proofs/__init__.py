"""proofs: executable reproductions of the paper's Appendix A and B statements.

Each statement module has ``prove(reduced=False) -> ProofRecord`` (see
:mod:`proofs.record`): the statement in the paper's words, the conventions,
the formulas computed, a status (``established`` / ``erratum`` / ``refuted`` /
``undecided``), the evidence, errata and timings.  The polynomials are those
of ``algebra`` (same functions, same conventions); sympy and python-flint do
the symbolic work and the independent cross-checks.  proofs/ imports
algebra/, never numeric/ or qmm/.

=========  =======================  ==================================================
key        module                   statement
=========  =======================  ==================================================
F-shape    ``shape_of_F``           (31): shape of F, C4(v) vs the printed formula
A.1        ``lemma_a1``             Lemma A.1 and the analogue for D4(v) (Groebner)
H-degree   ``degrees``              deg H <= 32, evenness (planar), odd powers (skew)
N-table    ``sample_counts``        N of Props. A.3-A.5 / Th. 3.2 from degrees
A.4        ``tangency``             Prop. A.4: tangency, double root (exact example)
A.4-2      ``second_order``         Prop. A.4, order 2: triple root of H (exact example)
B          ``appendix_b``           Appendix B reconstructed, solved, H == 0
classes    ``known_classes``        Voss, flat-foldable/Miura-ori, T-nets
2.2        ``prop22``               Prop. 2.2 sanity on a 5x5 Miura-ori
=========  =======================  ==================================================
"""
from __future__ import annotations

import importlib

from .errors import ProofInputError
from .record import ProofRecord, is_success

__all__ = ["STATEMENTS", "statement_keys", "resolve_keys", "run_statement", "run_all", "ProofRecord",
           "ProofInputError", "is_success"]

STATEMENTS = (("F-shape", "shape_of_F"), ("A.1", "lemma_a1"), ("H-degree", "degrees"), ("N-table", "sample_counts"),
              ("A.4", "tangency"), ("A.4-2", "second_order"), ("B", "appendix_b"), ("classes", "known_classes"), ("2.2", "prop22"))


def statement_keys():
    return tuple(k for k, _ in STATEMENTS)


def resolve_keys(keys):
    """Map user keys (case-insensitive) to statement keys, in registry order;
    ``None`` or empty means all.  Unknown keys raise :class:`ProofInputError`."""
    if not keys:
        return statement_keys()
    lower = {k.lower(): k for k in statement_keys()}
    wanted = []
    for k in keys:
        k2 = k.strip().lower()
        if k2 not in lower:
            raise ProofInputError(f"unknown statement {k!r}; known: {', '.join(statement_keys())}")
        wanted.append(lower[k2])
    return tuple(k for k in statement_keys() if k in wanted)


def run_statement(key: str, reduced: bool = False) -> ProofRecord:
    mod = dict(STATEMENTS)[resolve_keys([key])[0]]
    return importlib.import_module(f".{mod}", __name__).prove(reduced=reduced)


def run_all(keys=None, reduced: bool = False, progress=None):
    """Run the statements ``keys`` (all by default); ``progress(k, n, key)`` is
    called before each one.  Returns the list of records."""
    ks = resolve_keys(keys)
    out = []
    for n, k in enumerate(ks):
        if progress is not None:
            progress(n, len(ks), k)
        out.append(run_statement(k, reduced))
    if progress is not None:
        progress(len(ks), len(ks), "done")
    return out
