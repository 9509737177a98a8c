"""tests/voss_eval_reference10.py: verbatim copies (ast) of main a340f28's functions that veval10 changed (run in /tmp/veval10_base)."""
import ast, sys
def grab(path, names):
    src = open(path).read(); lines = src.split("\n"); out = {}
    for node in ast.parse(src).body:
        if isinstance(node, ast.FunctionDef) and node.name in names:
            out[node.name] = "\n".join(lines[node.lineno - 1:node.end_lineno])
    assert set(out) == set(names), (path, set(names) - set(out))
    return [out[n] for n in names]
parts = []
parts += grab("numeric/angle_mesh.py", ["_glue_frames", "_place_vertices", "planar_mesh_from_angles", "_glue_values",
                                         "_glue_tangents", "planar_mesh_tangents"])
parts += grab("numeric/catalog/voss.py", ["voss_sectors", "voss_sectors_tangents"])
parts += grab("numeric/rigid_motion.py", ["aligned_onto_derivative", "_rows_times"])
parts += grab("numeric/voss_refine.py", ["positions_jacobian", "_barrier_jacobian"])
parts += grab("numeric/trust_region.py", ["_step", "trust_region_lsq"])
head = '''"""The Voss fit's evaluation functions as they were before veval10 (main a340f28), verbatim: numeric/angle_mesh.py's
``_glue_frames``, ``_place_vertices``, ``planar_mesh_from_angles`` (the residual's march), ``_glue_values``,
``_glue_tangents``, ``planar_mesh_tangents`` (the Jacobian's); numeric/catalog/voss.py's ``voss_sectors``,
``voss_sectors_tangents``; numeric/rigid_motion.py's ``aligned_onto_derivative``, ``_rows_times``;
numeric/voss_refine.py's ``positions_jacobian`` (its tangent path) and ``_barrier_jacobian``; numeric/trust_region.py's
``_step`` and ``trust_region_lsq``.  Bound to the unchanged helpers of those modules (so each copy calls the other
copies, not the current functions).  Made by notes/veval10_scripts/make_reference.py.

tests/test_voss_eval10.py compares them with the current ones (``np.array_equal`` and the bytes) on Table 1's
Voss targets and random data, and installs them in numeric.voss_refine to run whole fits against the current code.
Do not edit: this is the reference.
"""
# flake8: noqa
import numpy as np
from scipy.linalg import LinAlgError

from numeric.angle_mesh import (AngleMesh, _ROW_FRAME, _cross, _frame, _lengths, _mm, _mv, _place_boundary,
                                _place_tangents, _ray_meet, _re, _wrap, vertex_stars)
from numeric.catalog.voss import _isogonal_beta, _isogonal_beta_slopes
from numeric.errors import MeshError
from numeric.rigid_motion import proper_rigid_motion
from numeric.trust_region import (TrustRegionResult, _Cholesky, _Singular, _check_termination, _jac_scale, _radius,
                                  _subproblem)
from numeric.voss_refine import (BARRIER_WEIGHT, JACOBIAN_METHOD, JACOBIAN_METHODS, _LENGTH_KEYS, _barrier,
                                 _complex_step_jacobian, _folds, _unpack)

'''
open(sys.argv[1], "w").write(head + "\n\n".join(parts) + "\n")
