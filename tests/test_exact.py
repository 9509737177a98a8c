"""Exact certification (JSON input): angles and Pythagorean coordinates."""
from fractions import Fraction as Fr

import numpy as np
import pytest

from algebra.errors import AlgebraInputError
from algebra.exact import certify_exact, parse_exact


def grid_faces(r, c):
    return [[i * c + j, i * c + j + 1, (i + 1) * c + j + 1, (i + 1) * c + j] for i in range(r - 1) for j in range(c - 1)]


def tan_add(a, b):
    return (a + b) / (1 - a * b)


def angles(rows, gs=(4, 4)):
    return {"format": "qmm-exact", "kind": "sector_angles", "grid_shape": list(gs),
            "corner_tan_half": [[None if t is None else str(t) for t in row] for row in rows]}


def random_angles(seed):
    rnd = np.random.default_rng(seed)
    out = []
    interior = {5, 6, 9, 10}
    for f in grid_faces(4, 4):
        inner = [v in interior for v in f]
        if all(inner):
            t = [Fr(int(rnd.integers(3, 10)), int(rnd.integers(4, 10))) for _ in range(3)]
            t.append(-tan_add(tan_add(t[0], t[1]), t[2]))     # half angles sum to pi: a planar quad
            out.append(t)
        else:
            out.append([Fr(int(rnd.integers(2, 10)), int(rnd.integers(3, 10))) if x else None for x in inner])
    return angles(out)


def tnet_angles(g):
    # isosceles trapezoids: base angles g_i at row i, pi - g_i at row i+1 (a discrete surface of revolution)
    return angles([[g[n // 3], g[n // 3], 1 / g[n // 3], 1 / g[n // 3]] for n in range(9)])


def miura_angles(t=Fr(1, 2)):
    return angles([[t, 1 / t, t, 1 / t] if (n // 3) % 2 == 0 else [1 / t, t, 1 / t, t] for n in range(9)])


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_generic_rational_3x3_is_rigid_with_H_nonzero_even(seed):
    c = certify_exact(parse_exact(random_angles(seed)))
    assert c.verdict == "rigid" and c.proof == "exact"
    s = c.submeshes[0]
    assert not s.H["is_zero"] and not s.H["has_odd_powers"] and s.H["degree"] <= 32
    if all(v == "certified" for v in s.genericity.values()):
        assert s.H["degree"] == 32


def test_miura_type_gives_H_zero_but_proves_nothing():
    c = certify_exact(parse_exact(miura_angles()))
    s = c.submeshes[0]
    assert s.H["is_zero"]
    assert s.genericity["(29) A22,B22,C22,D22 != 0"] == "violated"
    assert c.verdict == "inconclusive"
    # Miura angles also admit a realisation folding about a straight row (the flat state): reported first
    assert any("proves nothing" in r or "straight line" in r for r in c.reasons)


def test_straight_lines_are_flexions_exactly():
    V = [[str(j), str(i), "0"] for i in range(4) for j in range(4)]          # a flat square grid
    c = certify_exact(parse_exact({"format": "qmm-exact", "kind": "coordinates", "vertices": V, "grid_shape": [4, 4]}))
    assert c.verdict == "flexible" and c.proof == "exact" and "straight line" in c.reasons[0]
    c = certify_exact(parse_exact(angles([[Fr(1)] * 4 for _ in range(9)])))   # rectangles by their angles
    assert c.verdict == "inconclusive" and "straight line" in c.reasons[0]


@pytest.mark.parametrize("g", [(Fr(2, 3), Fr(3, 5), Fr(4, 7)), (Fr(1, 2), Fr(1, 3), Fr(2, 5))])
def test_surface_of_revolution_angles_are_flexible_exactly(g):
    c = certify_exact(parse_exact(tnet_angles(g)))
    assert c.verdict == "flexible" and c.proof == "exact"
    assert c.submeshes[0].H["is_zero"]
    assert "real branch" in c.submeshes[0].note


def _pythagorean_miura():
    # translational net with zigzag profiles: da = (15, 0, +-8) (|da| = 17), db = (0, 56, +-33) (|db| = 65);
    # cos of every face angle = +-(8/17)(33/65), and 1 - cos^2 is a rational square, so all sines are rational
    A = [(0, 0, 0)]
    for i in range(3):
        x, y, zz = A[-1]
        A.append((x + 15, y, zz + (8 if i % 2 == 0 else -8)))
    B = [(0, 0, 0)]
    for j in range(3):
        x, y, zz = B[-1]
        B.append((x, y + 56, zz + (33 if j % 2 == 0 else -33)))
    V = [[str(a[k] + b[k]) for k in range(3)] for a in A for b in B]
    return {"format": "qmm-exact", "kind": "coordinates", "vertices": V, "grid_shape": [4, 4]}


def test_pythagorean_coordinates_agree_with_angles():
    from algebra.domains import QQ
    from algebra.exact import exact_submesh_system
    from algebra.geometry import corner_cos_sin
    from algebra.submeshes import find_submeshes
    data = _pythagorean_miura()
    mesh = parse_exact(data)
    c = certify_exact(mesh)
    assert c.faces == "planar" and c.submeshes[0].H["is_zero"]
    # the same mesh given by its exact corner angles (tan of half angles from the coordinates)
    V = mesh.vertices
    rows = []
    for f in grid_faces(4, 4):
        row = []
        for k in range(4):
            cs, sn = corner_cos_sin(QQ, V[f[k]], V[f[(k + 1) % 4]], V[f[(k - 1) % 4]])
            row.append(sn / (1 + cs))
        rows.append(row)
    mesh2 = parse_exact(angles(rows))
    sub = find_submeshes(mesh.faces, 16, (4, 4))
    T1 = exact_submesh_system(mesh, sub, 0).T
    T2 = exact_submesh_system(mesh2, sub, 0).T
    assert all(T1[k][i][j] == T2[k][i][j] for k in range(4) for i in range(3) for j in range(3))


def test_irrational_data_gets_a_clear_message():
    V = [[str(j), str(i), str((i * j) % 3)] for i in range(4) for j in range(4)]
    with pytest.raises(AlgebraInputError, match="irrational"):
        certify_exact(parse_exact({"format": "qmm-exact", "kind": "coordinates", "vertices": V, "grid_shape": [4, 4]}))


@pytest.mark.parametrize("data,msg", [
    ({"format": "nope"}, "qmm-exact"),
    ({"format": "qmm-exact", "kind": "angles"}, "kind"),
    ({"format": "qmm-exact", "kind": "coordinates", "vertices": [[0, 0, 0.5]], "faces": [[0, 0, 0, 0]]}, "floats"),
    ({"format": "qmm-exact", "kind": "sector_angles", "grid_shape": [4, 4], "corner_tan_half": []}, "9 faces"),
])
def test_bad_exact_input(data, msg):
    with pytest.raises(AlgebraInputError, match=msg):
        parse_exact(data)


def test_open_face_angles_are_rejected():
    d = random_angles(1)
    d["corner_tan_half"][4] = ["1/2", "1/2", "1/2", "1/2"]      # central face: half angles sum != pi
    with pytest.raises(AlgebraInputError, match="sum to 2 pi"):
        parse_exact(d)
