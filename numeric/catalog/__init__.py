"""Catalogue of known flexible quad meshes with exact flexions, and rigid controls.

Like PyRigi's ``frameworkDB``: named generators of reference data for the
solver and the certifier (DESIGN.md section 4; paper 1.2, 3.4.1, 4.3.2).  Every
generator returns a :class:`numeric.MeshSequence` of N positions of a
**closed-form or exactly constructed** flexion (no optimisation): the
positions are mutually isometric with rigid faces to rounding (all six vertex
distances of every face, (10)), orientation preserving (11), and planar where
the class has planar faces.  Grid meshes have ``grid_shape`` and the faces of
:func:`numeric.mesh.grid_faces`; sizes are given in *faces* (``rows x cols``
faces = ``(rows+1) x (cols+1)`` vertices).

Each sequence carries ``meta`` with ``name``, ``flexible``, ``planar``,
``parameter`` (what the flexion parameter is), ``parameter_values`` (N,),
``domain`` (the open interval of the parameter on which the closed form
exists), ``seed`` and class-specific construction data; and, unless
``velocities=False``, ``velocities`` = d positions / d parameter: exact for
the explicit closed forms (Miura-ori, translational nets, T-nets), otherwise
Richardson-extrapolated five-point differences of the exact construction
(error ~1e-12 relative); so they are 1st-order infinitesimal flexions (15) to
that accuracy.  Self-intersection of the surface is never checked.

Registry: :func:`names`, :func:`entries`, :func:`get`; rigid controls for
certification: ``rigid_planar`` and ``rigid_skew``; :func:`perturb` moves
vertices for calibration tests.

One class per module (as gpytoolbox keeps one function per file): ``miura``,
``translational``, ``revolution`` (T-nets), ``voss``, ``flat_foldable``,
``strip``, ``star``, ``rigid``; ``perturbation``; ``registry``; the shared
helpers in ``common``.  This package only re-exports them.

Classes (parameter; where the closed form stops existing)
---------------------------------------------------------
``miura_ori``
    Miura-ori of congruent parallelograms (sides ``a``, ``b``, angle
    ``gamma``).  ``V(i, j) = A_i + B_j`` with zigzag profiles
    ``A_{i+1} - A_i = (a cos psi, 0, (-1)^i a sin psi)`` (xz-plane) and
    ``B_{j+1} - B_j = ((-1)^j s, v, 0)``, ``s = b cos(gamma) / cos(psi)``,
    ``v = sqrt(b^2 - s^2)``: parameter ``psi`` (elevation of the a-edges),
    domain ``(0, gamma)`` (flat at 0, folded flat at ``gamma``).  Every vertex
    has sectors ``(g, g, pi - g, pi - g)`` going round: flat-foldable, opposite
    sectors supplementary; reversing one edge of each vertex star makes it
    isogonal, the sense in which Miura-ori is a (degenerate) Voss net.
``translational_net``
    ``V(i, j) = a_i + b_j`` with ``a`` in the xz-plane and ``b`` in the
    yz-plane (parallelogram faces; Miura-ori is the case of zigzag profiles with
    the common axis along x).  Increments ``(p_i, 0, z_i)`` and ``(0, q_j, w_j)``;
    the flexion keeps ``|a_{i+1} - a_i|``, ``|b_{j+1} - b_j|`` and every
    product ``z_i w_j`` (the face angles): ``z -> lambda z``,
    ``w -> w / lambda``, ``p, q`` recomputed with their signs.  Parameter
    ``log(lambda)``, domain ``lambda in (max_j |w_j|/|db_j|, min_i |da_i|/|z_i|)``
    (an increment turns vertical at either end).
``t_net``
    Discrete surface of revolution ``V(i, j) = (r_i cos j theta, r_i sin j
    theta, z_i)`` of isosceles trapezoids, each fixed by its bases (chords
    ``2 r_i sin(theta/2)``) and legs.  Parameter ``theta``; domain
    ``2 asin(max_i |c_{i+1} - c_i| / (2 l_i)) < theta < pi`` (a leg turns
    horizontal at the lower end).
``voss_net``
    Discrete Voss net (planar faces, every interior vertex isogonal: opposite
    sector angles equal), not a Miura-ori, built by
    :func:`numeric.angle_mesh.planar_mesh_from_angles`.  At an isogonal vertex
    with sectors ``(alpha, beta, alpha, beta)`` opposite folds are equal and
    ``P = tan(psi/2) tan(phi/2)`` of a row and a column edge solves
    ``sin(alpha-beta) P^2 + 2 sin(beta) P - sin(alpha+beta) = 0`` (the vertex
    relation of :mod:`numeric.linkage` with ``a1 = a3``, ``a2 = a4``).  So the
    folds are constant along every polyline (``psi_i`` on row ``i``,
    ``phi_j`` on column ``j``) and the flexion is
    ``tan(psi_i/2) -> tau tan(psi_i/2)``, ``tan(phi_j/2) -> tan(phi_j/2)/tau``.
    Parameter ``log(tau)``, domain the whole real line (folds tend to 0 or
    pi at the ends).  The angles are marched from smooth data around the
    egg-box net (congruent parallelograms, alternately elliptic and hyperbolic
    vertices) through the face closure ``alpha + beta' + alpha'' + beta''' =
    2 pi``; sizes up to about 20 x 20 faces with the default shape amplitude.
``flat_foldable_3x3``
    A flexible planar 3 x 3 of another type, from sector angles: every inner
    vertex flat-foldable (``alpha, beta, pi - alpha, pi - beta``), so the
    vertex relations are linear in the tan-half folds and the flexion is
    ``tan(psi_e / 2) = kappa_e t`` on every edge; one angle is solved so that
    the factors close around the central face.  Parameter ``t``, domain the
    real line (flat at 0).
``strip_2xn``
    ``2 x n`` faces, skew or planar: each interior vertex is a spherical 4-bar;
    fixing the first face and turning the hinge between the first two faces
    by ``t`` (radians), the next middle vertex is where two circles on a sphere
    meet (:func:`numeric.linkage.sphere_circle_intersection`, the branch of the
    reference) and the next two faces follow by rigid motions.  Domain: the
    interval around 0 where every intersection exists (found by scanning).
``vertex_star``
    One interior vertex of valence ``n`` (4..8) with ``n`` quads (planar or
    skew): not a grid (``grid_shape`` None).  A spherical n-bar has
    ``n - 3`` degrees of freedom; the flexion turns ``n - 3`` hinges by
    ``t * drive`` and closes the last one by a circle intersection.
``rigid_planar``, ``rigid_skew``
    Generic rigid controls (not flexible): a random Q-net (planar faces,
    each vertex projected onto the plane of the other three vertices of its
    face) and a random skew grid.  ``mode="noisy"`` (default): N positions,
    each built from independently perturbed data (NOT isometric, E_max of
    order ``noise``); ``"rigid_motions"``: N copies of one mesh under random
    rigid motions (exactly isometric, but a trivial flexion: fold angles
    constant); ``"single"``: one position.
"""
from .flat_foldable import flat_foldable_3x3
from .miura import miura_ori
from .perturbation import perturb
from .registry import CatalogEntry, entries, get, names
from .revolution import t_net
from .rigid import rigid_planar, rigid_skew
from .star import vertex_star
from .strip import strip_2xn
from .translational import translational_net
from .voss import voss_angles, voss_net

# private helpers that tests of other branches import from numeric.catalog
# (tests/test_collisions.py, tests/multiconfig_local.py): still found here
from . import common as _common, miura as _miura

_qnet, _wavy_grid, _miura_positions = _common._qnet, _common._wavy_grid, _miura._miura_positions

__all__ = ["CatalogEntry", "names", "entries", "get", "perturb", "miura_ori", "translational_net",
           "t_net", "voss_net", "flat_foldable_3x3", "strip_2xn", "vertex_star", "rigid_planar", "rigid_skew",
           "voss_angles"]
