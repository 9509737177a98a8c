"""tests/voss_eval_reference11.py: verbatim copies (ast) of main bbcd02e's functions that voss11 changed (run in a
`git archive` of main: python make_reference.py OUT)."""
import ast, sys
def grab(path, names):
    src = open(path).read(); lines = src.split("\n"); out = {}
    for node in ast.parse(src).body:
        if isinstance(node, ast.FunctionDef) and node.name in names:
            out[node.name] = "\n".join(lines[node.lineno - 1:node.end_lineno])
    assert set(out) == set(names), (path, set(names) - set(out))
    return [out[n] for n in names]
parts = grab("numeric/angle_mesh.py", ["_glue_tangents", "_skew_march", "_place_tangents", "planar_mesh_tangents"])
head = '''"""numeric/angle_mesh.py's ``_glue_tangents``, ``_skew_march``, ``_place_tangents`` and ``planar_mesh_tangents`` as they
were before voss11 (main bbcd02e), verbatim, bound to the unchanged helpers of that module (so each copy calls the
other copies, not the current functions).  Made by notes/voss11_scripts/make_reference.py.

tests/test_voss_eval11.py compares them with the current ones (``np.array_equal`` and the bytes).
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np

from numeric.angle_mesh import (MeshError, _ROW_FRAME, _cross, _frame, _glue_values, _mm, _mv, _ray_linear,
                                _ray_weights, _skewed, vertex_stars)

'''
open(sys.argv[1], "w").write(head + "\n\n".join(parts) + "\n")
