"""Results as tables (plumesim.evaluation.tables): results.csv / results.parquet beside results.jsonl, a mission log per step."""

import builtins
import csv
import json

import numpy as np
import pytest

from plumesim.evaluation import tables
from plumesim.evaluation.batch import MissionSpec, run_batch
from plumesim.evaluation.reports import write_report
from plumesim.mission.log import SUMMARY_KEYS, MissionRecorder, load_npz
from plumesim.mission.runners import kinematic_runner

QUICK = (("scenario.spin_up_s", 60.0), ("scenario.allow_short_spin_up", True), ("scenario.time_limit_s", 120.0))


@pytest.fixture(scope="module")
def batch(tmp_path_factory):
    """Two real (kinematic) missions and a failing one, through run_batch and write_report."""
    out = tmp_path_factory.mktemp("batch")
    specs = [MissionSpec("straight", "dual", s, vehicle="kinematic", overrides=QUICK) for s in (0, 1)]
    specs.append(MissionSpec("straight", "dual", 2, vehicle="kinematic", overrides=(("scenario.spin_up_s", -1.0),)))
    rows = run_batch(specs, out / "results.jsonl", kinematic_runner, backend="serial", progress=False)
    paths = write_report(rows, out)
    return out, rows, paths


def _has_pyarrow():
    try:
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def _read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_flatten_row():
    row = {"a": 1, "b": {"c": None, "d": {"e": np.float64(2.5)}}, "f": [1.0, 2.0], "g": (3, 4), "h": np.array([5, 6]), "i": True}
    flat = tables.flatten_row(row)
    assert flat == {"a": 1, "b.c": None, "b.d.e": 2.5, "f": "[1.0, 2.0]", "g": "[3, 4]", "h": "[5, 6]", "i": True}
    assert type(flat["b.d.e"]) is float


def test_batch_writes_csv_and_parquet_beside_the_jsonl(batch):
    out, rows, paths = batch
    assert out / "results.csv" in paths
    assert (out / "results.parquet" in paths) == _has_pyarrow()
    assert (out / "results.jsonl").exists()
    table = _read_csv(out / "results.csv")
    assert len(table) == 3 == len(rows)
    ok = [r for r in rows if r["status"] == "ok"]
    assert len(ok) == 2
    columns = list(table[0])
    # every summary key is there, nested ones flattened with dots
    for key in SUMMARY_KEYS:
        assert key in columns or any(c.startswith(key + ".") for c in columns), key
    assert "evidence.n_remaps" in columns and "time_in_behaviour_s.find_plume" in columns
    assert "overrides.scenario.spin_up_s" in columns and "error" in columns
    for line, row in zip(table, rows):
        assert int(line["seed"]) == row["seed"]
        assert line["status"] == row["status"]
        if row["status"] != "ok":
            assert "spin_up_s" in line["error"] and line["error_m"] == ""
            continue
        assert json.loads(line["source_true"]) == row["source_true"]
        assert float(line["sim_time_s"]) == row["sim_time_s"]
        assert float(line["time_in_behaviour_s.find_plume"]) == row["time_in_behaviour_s"]["find_plume"]
        assert line["declared"] == ("true" if row["declared"] else "false")
        assert line["error_m"] == ("" if row["error_m"] is None else repr(row["error_m"]))


def test_parquet_is_the_same_table_with_units(batch):
    pd = pytest.importorskip("pandas")
    pq = pytest.importorskip("pyarrow.parquet")
    out, rows, _ = batch
    frame = pd.read_parquet(out / "results.parquet")
    assert list(frame.columns) == list(_read_csv(out / "results.csv")[0])
    assert frame["seed"].tolist() == [r["seed"] for r in rows]
    ok = frame[frame["status"] == "ok"]
    np.testing.assert_array_equal(ok["distance_m"].to_numpy(), [r["distance_m"] for r in rows if r["status"] == "ok"])
    schema = pq.read_schema(out / "results.parquet")
    assert schema.field("error_m").metadata == {b"unit": b"m"}
    assert schema.field("time_in_behaviour_s.track_in").metadata == {b"unit": b"s"}
    assert tables.column_unit("t_declared_s") == "s" and tables.column_unit("no_such_column") is None


def test_without_pyarrow_the_csv_is_still_written(tmp_path, monkeypatch):
    real_import = builtins.__import__

    def no_pyarrow(name, *args, **kwargs):
        if name.startswith("pyarrow"):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pyarrow)
    rows = [{"key": "k", "task": "straight", "seed": 0, "evidence": {"n_remaps": 0}}]
    with pytest.warns(
        RuntimeWarning, match=r"results.parquet not written: Parquet needs pyarrow: pip install 'plumesim\[data\]'"
    ):
        paths = tables.write_results_tables(rows, tmp_path)
    assert paths == [tmp_path / "results.csv"]
    assert not (tmp_path / "results.parquet").exists()
    assert _read_csv(tmp_path / "results.csv") == [{"key": "k", "task": "straight", "seed": "0", "evidence.n_remaps": "0"}]


def test_a_row_that_cannot_be_written_leaves_no_file(tmp_path):
    with pytest.raises(TypeError):
        tables.write_results_csv([{"a": [object()]}], tmp_path / "results.csv")
    assert list(tmp_path.iterdir()) == []


def _recorder():
    rec = MissionRecorder(task="straight", strategy="dual", seed=4, source_true_xy=(50.0, 0.0))
    for i in range(5):
        rec.record(
            time_s=0.1 * i,
            position_xy=(500.0 - i, -250.0 + 2 * i),
            heading_rad=1.7,
            velocity_xyz=(0.1, 2.0, -0.01 * i),
            depth_m=10.0 + 0.01 * i,
            c_left=0.001 * i,
            c_right=0.002 * i,
            detect_left=i > 2,
            detect_right=i > 3,
            behaviour="find_plume" if i < 3 else "track_in",
            sub_behaviour=None if i < 3 else "left",
        )
    rec.finish(end_reason="time_limit")
    return rec


def test_mission_log_exports_per_step_to_parquet(tmp_path):
    pd = pytest.importorskip("pandas")
    pq = pytest.importorskip("pyarrow.parquet")
    rec = _recorder()
    npz = rec.save_npz(tmp_path / "mission.npz")
    for source in (npz, load_npz(npz), rec):
        path = tables.write_mission_parquet(source, tmp_path / "steps.parquet")
        frame = pd.read_parquet(path)
        arrays = rec.arrays()
        assert len(frame) == 5
        assert list(frame.columns) == [c for cols in tables.STEP_COLUMNS.values() for c in cols]
        np.testing.assert_array_equal(frame["x_m"], arrays["position_xy"][:, 0])
        np.testing.assert_array_equal(frame["y_m"], arrays["position_xy"][:, 1])
        np.testing.assert_array_equal(frame["velocity_z_mps"], arrays["velocity_xyz"][:, 2])
        np.testing.assert_array_equal(frame["c_right"], arrays["c_right"])
        assert frame["detect_left"].tolist() == [False, False, False, True, True]
        assert frame["behaviour"].tolist() == ["find_plume"] * 3 + ["track_in"] * 2
        assert frame["sub_behaviour"].tolist() == ["", "", "", "left", "left"]
        schema = pq.read_schema(path)
        assert schema.field("c_left").metadata == {b"unit": b"g m-3"}
        assert json.loads(schema.metadata[b"summary"])["end_reason"] == "time_limit"
    with pytest.raises(TypeError, match="source = 3"):
        tables.write_mission_parquet(3, tmp_path / "x.parquet")
