"""`qmm remesh` names the held base "the remeshed M_0", not "input" (engineer user8): the certified mesh is
extracted from the user's surfaces (here an 8 x 8 Voss net remeshed from two positions of a 5x6 discrete Voss
net of tests/user8_fixtures.py), not the user's mesh; before, the summary said "base = input" and the JSON
"base": "input"."""
import json

import numpy as np
import pytest

import user8_fixtures as U
from qmm.cli import main


@pytest.mark.slow
def test_remesh_summary_names_the_remeshed_base(tmp_path, capsys):
    P, F, gs = U.voss_net(5, 6, seed=3, amp=0.3)
    h = (0, gs[0] * gs[1] - 1)
    d = U.handle_distance(P[0], h)
    Q = U.flex(P[0], F, h, [0.95 * d])
    src = tmp_path / "pair.npz"
    np.savez(src, positions=np.stack([P[0], Q[0]]), faces=F, grid_shape=np.array(gs))
    out = tmp_path / "o.npz"
    rc = main(["remesh", str(src), "--planar", "--out", str(out), "-q"])
    assert rc == 0, capsys.readouterr().err
    line = capsys.readouterr().out
    rec = json.loads((tmp_path / "o.certificate.json").read_text())
    assert rec["certificate"]["verdict"] == "flexible"
    assert rec["base"] == "the remeshed M_0"
    assert "base = the remeshed M_0" in line or "from the remeshed M_0" in line
    assert "base = input" not in line
