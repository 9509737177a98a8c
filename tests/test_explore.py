"""`qmm explore`: a Dask sweep on a LocalCluster with 2 workers; a task that raises is recorded
as failed and the others finish; the catalogue is resumable."""
import json

import pytest

from qmm.cli import main
from qmm.errors import CommandError
from qmm.explore import Task, parse_spec, read_catalogue, run_sweep

from numeric import read_sequence


def test_sweep_on_two_workers_records_failures_and_resumes(tmp_path):
    tasks = [Task("linear_conjugate", 0, 4), Task("isogonal", 1, 4), Task("no_such_type", 0, 4)]
    c = run_sweep(tasks, tmp_path, n_workers=2)
    assert (c["ok"], c["failed"], c["skipped"]) == (2, 1, 0)
    recs = {r["id"]: r for r in read_catalogue(tmp_path)}
    assert set(recs) == {t.id for t in tasks}
    bad = recs[Task("no_such_type", 0, 4).id]
    assert bad["status"] == "failed" and "unknown 3x3 design type" in bad["error"]
    for t in tasks[:2]:
        r = recs[t.id]
        assert r["status"] == "ok" and r["verdict"] == "flexible" and r["defect"] < 1e-8 and r["seconds"] > 0
        assert read_sequence(tmp_path / r["mesh"]).n_positions == 4
    again = run_sweep(tasks + [Task("voss", 3, 4)], tmp_path, n_workers=2)
    assert (again["ok"], again["failed"], again["skipped"]) == (1, 0, 3)
    assert len(read_catalogue(tmp_path)) == 4


@pytest.mark.parametrize("spec, msg", [
    ([], "JSON object"), ({"types": []}, "types"), ({"types": ["nope"]}, "unknown types"),
    ({"types": ["voss"], "seeds": {"start": 0}}, "count"), ({"types": ["voss"], "positions": 1}, "positions"),
])
def test_bad_specs(spec, msg):
    with pytest.raises(CommandError, match=msg):
        parse_spec(spec)


def test_spec_expands_types_by_seeds():
    tasks = parse_spec({"types": ["voss", "orthodiagonal"], "seeds": {"start": 5, "count": 3}, "positions": 6})
    assert [t.id for t in tasks][:2] == ["voss-s5-n6", "voss-s6-n6"] and len(tasks) == 6


def test_cli_explore(tmp_path, capsys):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"types": ["linear_conjugate"], "seeds": [2], "positions": 4}))
    assert main(["explore", str(spec), "--out", str(tmp_path / "cat"), "--workers", "1", "-q"]) == 0
    out = capsys.readouterr().out
    assert "1 ok, 0 failed, 0 skipped" in out
    assert main(["explore", str(spec), "--out", str(tmp_path / "cat"), "-q"]) == 0
    assert "0 ok, 0 failed, 1 skipped" in capsys.readouterr().out
    spec.write_text("{")
    assert main(["explore", str(spec), "--out", str(tmp_path / "cat2")]) == 2


def test_combescure_grid_sweep(tmp_path):
    from numeric.design import design_3x3
    from numeric.io import write_npz
    src = tmp_path / "v.npz"
    write_npz(src, design_3x3("voss", seed=3, n_positions=5).sequence)
    tasks = parse_spec({"combescure": {"input": str(src), "row": [0.8, 1.2], "col": [1.0, 8.0]}})
    assert len(tasks) == 4
    c = run_sweep(tasks, tmp_path / "cat", n_workers=2)
    recs = {r["id"]: r for r in read_catalogue(tmp_path / "cat")}
    assert c["ok"] + c["failed"] == 4 and len(recs) == 4
    for r in recs.values():                          # every transform either flexes or is refused
        assert (r["status"] == "ok" and r["verdict"] == "flexible") or \
            (r["status"] == "failed" and "turn face" in r["error"])
    assert any(r["status"] == "ok" for r in recs.values())


def test_cli_explore_parquet_matches_the_json_lines(tmp_path, capsys):
    pq = pytest.importorskip("pyarrow.parquet")
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"types": ["linear_conjugate"],
                                "seeds": [2, 4], "positions": 4}))
    assert main(["explore", str(spec), "--out", str(tmp_path / "cat"), "--workers", "1", "-q",
                 "--format", "parquet"]) == 0
    assert "catalogue.parquet" in capsys.readouterr().out
    t = pq.read_table(tmp_path / "cat" / "catalogue.parquet").to_pylist()
    recs = {r["id"]: r for r in read_catalogue(tmp_path / "cat")}
    assert len(t) == 2 and {r["id"] for r in t} == set(recs)
    for r in t:
        j = recs[r["id"]]
        assert r["verdict"] == j["verdict"] == "flexible" and r["defect"] == j["defect"]
        assert json.loads(r["params"]) == j["params"] and r["mesh"] == j["mesh"]
