"""Monte Carlo machinery: specs, seeds, results file, statistics (missions themselves: test_monte_carlo)."""

import json
import math

import pytest

from plumesim.evaluation.batch import MissionSpec, expand_batch, parse_seeds, parse_sweep, run_batch
from plumesim.evaluation.reports import summary_markdown
from plumesim.evaluation.results import ResultsFile
from plumesim.evaluation.statistics import summarize, wilson_interval


@pytest.mark.parametrize(
    "k, n, low, high",
    [
        # Reference values: Newcombe (1998), Stat. Med. 17:857, table I (Wilson score, 95 %).
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
        # and the symmetric case computed by hand: p = 0.5, n = 10
        (5, 10, 0.2366, 0.7634),
    ],
)
def test_wilson_interval_against_published_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=5e-4)
    assert hi == pytest.approx(high, abs=5e-4)


def test_wilson_interval_edges_and_errors():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    lo, hi = wilson_interval(10, 10)
    assert hi == 1.0 and lo == pytest.approx(0.7225, abs=5e-4)
    with pytest.raises(ValueError, match="need 0 <= successes <= n"):
        wilson_interval(11, 10)


def test_parse_seeds_and_sweeps():
    assert parse_seeds("0-3,7,2") == [0, 1, 2, 3, 7]
    assert parse_seeds("5") == [5]
    for bad in ("", "3-1", "a", "-2"):
        with pytest.raises(ValueError, match="seeds"):
            parse_seeds(bad)
    assert parse_sweep("planner.theta_tr_deg=15,25,35") == ("planner.theta_tr_deg", [15, 25, 35])
    assert parse_sweep("sensor.separation_m=0.05,1") == ("sensor.separation_m", [0.05, 1])
    with pytest.raises(ValueError, match="PATH=V1"):
        parse_sweep("theta")
    with pytest.raises(ValueError, match="section.field"):
        parse_sweep("theta=1")


def test_expand_batch_is_the_full_product_with_canonical_keys():
    specs = expand_batch(["straight", "dynamic"], ["dual", "flow"], [0, 1, 2], {"planner.theta_tr_deg": [15, 25]})
    assert len(specs) == 2 * 2 * 3 * 2
    assert len({s.key for s in specs}) == len(specs)
    a = MissionSpec(task="t", strategy="s", seed=1, overrides=(("b.y", 2), ("a.x", 1)))
    b = MissionSpec(task="t", strategy="s", seed=1, overrides=(("a.x", 1), ("b.y", 2)))
    assert a.key == b.key and MissionSpec.from_dict(a.to_dict()) == a


def _row(key, status="ok"):
    return {"key": key, "task": "straight", "strategy": "dual", "seed": 0, "status": status}


def test_results_file_repairs_a_cut_off_last_line(tmp_path):
    path = tmp_path / "results.jsonl"
    line_a = json.dumps(_row("a"), separators=(",", ":")) + "\n"
    path.write_text(line_a + '{"key": "b", "succ')
    results = ResultsFile(path)
    assert results.done_keys == {"a"}
    assert results.repairs == [f"{path}: dropped a cut-off last line (18 bytes)"]
    assert path.read_text() == line_a
    results.append(_row("c"))
    assert ResultsFile(path).done_keys == {"a", "c"}
    path.write_text(line_a + "not json\n" + json.dumps(_row("b")) + "\n")
    with pytest.raises(ValueError, match="line 2 is not JSON"):
        ResultsFile(path)


def _deterministic_runner(spec):
    if spec.seed == 3:
        raise RuntimeError("seed 3 breaks")
    error = 0.5 * spec.seed
    return {
        "declared": True,
        "success": error < 1.2,
        "error_m": error,
        "t_declared_s": 100.0 + spec.seed,
        "t_first_detection_s": 10.0 * spec.seed,
    }


def test_serial_batch_resumes_and_records_failures(tmp_path):
    path = tmp_path / "r.jsonl"
    specs = expand_batch(["straight"], ["dual"], range(6))
    calls = []

    def runner(spec):
        calls.append(spec.seed)
        return _deterministic_runner(spec)

    run_batch(specs[:3], path, runner, backend="serial", progress=False)
    rows = run_batch(specs, path, runner, backend="serial", progress=False)
    assert calls == [0, 1, 2, 3, 4, 5]  # nothing ran twice
    assert sorted(r["seed"] for r in rows) == list(range(6))
    failed = [r for r in rows if r["status"] == "error"]
    assert len(failed) == 1 and failed[0]["seed"] == 3 and "seed 3 breaks" in failed[0]["error"]
    (s,) = summarize(rows)
    assert (s["n"], s["successes"], s["failed_runs"]) == (5, 3, 1)  # errors 0, .5, 1.0 succeed; 2.0, 2.5 fail
    assert s["error_mean_m"] == pytest.approx((0 + 0.5 + 1.0 + 2.0 + 2.5) / 5)
    assert s["error_max_m"] == 2.5 and s["t_first_detection_mean_s"] == pytest.approx((0 + 10 + 20 + 40 + 50) / 5)
    assert "| straight | dual | mujoco | - | 5 | 3/5 (60 %)" in summary_markdown([s])


def test_unknown_backend_is_refused(tmp_path):
    with pytest.raises(ValueError, match="backend = 'gpu': must be one of local, ray, serial"):
        run_batch([], tmp_path / "r.jsonl", _deterministic_runner, backend="gpu")


def test_summary_lists_tasks_in_the_papers_order():
    rows = [
        {
            "task": task,
            "strategy": "dual",
            "seed": 0,
            "status": "ok",
            "declared": True,
            "success": True,
            "error_m": 1.0,
            "t_declared_s": 600.0,
            "t_first_detection_s": 120.0,
        }
        for task in ("dynamic", "custom", "straight", "meander")
    ]
    assert [s["task"] for s in summarize(rows)] == ["straight", "meander", "dynamic", "custom"]


def _summary_row(seed, error, *, strategy="dual", radius=None, points=None, cl=180.0):
    declared = error is not None
    return {
        "key": f"straight/{strategy}/{seed}",
        "task": "straight",
        "strategy": strategy,
        "seed": seed,
        "status": "ok",
        "overrides": {},
        "declared": declared,
        "success": declared and error <= 5.0,
        "error_m": error,
        "source_true": [50.0, 0.0],
        "t_declared_s": 600.0 if declared else None,
        "t_first_detection_s": 120.0,
        "evidence": {"radius_m": radius, "lcdp_s_used": points, "cl_dir_deg": cl if points else None},
    }


def test_summary_counts_far_off_declarations_and_the_radius_coverage():
    from plumesim.evaluation.statistics import summarize

    rows = [
        _summary_row(0, 1.0, radius=2.0),
        _summary_row(1, 3.0, radius=2.0),
        _summary_row(2, 12.0, radius=3.0),
        _summary_row(3, None),
        _summary_row(4, 4.0, radius=5.0),
    ]
    (s,) = summarize(rows)
    assert (s["successes"], s["declared"], s["far_off"]) == (3, 4, 1)
    assert s["radius_coverage"] == pytest.approx(2 / 4)  # 1.0 <= 2 and 4.0 <= 5; 3.0 > 2, 12 > 3
    assert s["error_mean_success_m"] == pytest.approx((1.0 + 3.0 + 4.0) / 3)
    assert summarize([_summary_row(0, 1.0)])[0]["radius_coverage"] is None  # no radius stated: no coverage


def test_paper_estimators_recomputes_both_estimates_from_the_evidence():
    from plumesim.evaluation.statistics import paper_estimators

    points = [[53.0, 4.0], [50.5, 3.0], [52.0, -4.0], [51.0, 0.0]]  # eq. 6: y = 0; most left: (50.5, 3.0)
    rows = [_summary_row(0, 2.5, points=points), _summary_row(1, None)]
    table = {r["estimator"]: r for r in paper_estimators(rows)}
    assert table["eq56"]["error_mean_m"] == pytest.approx(0.5) and table["eq56"]["successes"] == 1
    assert table["most_left"]["error_mean_m"] == pytest.approx(math.hypot(0.5, 3.0))
    assert table["eq56"]["n"] == 2 and table["eq56"]["declared"] == 1


def test_paper_estimators_and_the_report_take_the_rows_of_a_scenario_file(tmp_path):
    from plumesim.evaluation.reports import paper_estimators_markdown, write_report
    from plumesim.evaluation.statistics import paper_estimators

    points = [[53.0, 4.0], [50.5, 3.0], [52.0, -4.0], [51.0, 0.0]]
    rows = [dict(_summary_row(s, 2.5, points=points), task="straight_turned_90") for s in range(2)]
    table = {r["estimator"]: r for r in paper_estimators(rows)}
    # The registry does not hold the file's task: the errors are recomputed, successes are not counted.
    assert table["eq56"]["error_mean_m"] == pytest.approx(0.5) and table["eq56"]["declared"] == 2
    assert table["eq56"]["successes"] is None and table["eq56"]["error_mean_success_m"] is None
    assert "| straight_turned_90 | dual | - | eq56 | - | 0.50 |" in paper_estimators_markdown(list(table.values()))
    names = {p.name for p in write_report(rows, tmp_path)}
    assert {"summary.json", "estimators.md"} <= names


def test_paired_times_compare_a_strategy_with_dual_on_the_same_seeds():
    from plumesim.evaluation.statistics import paired_times

    dual = [_summary_row(0, 1.0), _summary_row(1, 6.0), _summary_row(2, None)]
    robust = [
        dict(_summary_row(s, e, strategy="dual_robust"), t_declared_s=t)
        for s, e, t in [(0, 1.0, 660.0), (1, 2.0, 700.0), (2, 3.0, 800.0)]
    ]
    (row,) = paired_times(dual + robust)
    assert (row["n"], row["both_declared"]) == (3, 2)
    assert row["time_ratio"] == pytest.approx((660.0 + 700.0) / 2 / 600.0)
    assert (row["only_strategy_succeeded"], row["only_baseline_succeeded"]) == (2, 0)


def test_a_report_groups_rows_by_vector_and_text_overrides(tmp_path):
    # regression: a vector value (--set "planner.model_diffusivity_m2ps=[0.01,0.005]") is a JSON list
    # in the rows, and grouping by it raised TypeError (unhashable) after the whole batch had run
    from plumesim.evaluation.reports import summary_markdown, write_report

    values = ([0.01, 0.005], [0.04, 0.02])
    rows = [
        dict(_summary_row(seed, 1.0 if seed % 2 else 7.0, points=[[51.0, 0.0]]), overrides={"planner.d": d, "planner.s": s})
        for d in values
        for s in ("a", "b")
        for seed in range(3)
    ]
    summary = summarize(rows)
    assert [(s["overrides"]["planner.d"], s["overrides"]["planner.s"], s["n"]) for s in summary] == [
        ([0.01, 0.005], "a", 3),
        ([0.01, 0.005], "b", 3),
        ([0.04, 0.02], "a", 3),
        ([0.04, 0.02], "b", 3),
    ]
    assert "planner.d=[0.04, 0.02], planner.s=b" in summary_markdown(summary)
    names = {p.name for p in write_report(rows, tmp_path, sweeps=["planner.d", "planner.s"])}
    assert {"summary.json", "estimators.md", "sweep_planner_d.png", "sweep_planner_s.png"} <= names
    assert json.loads((tmp_path / "summary.json").read_text())[3]["overrides"] == {"planner.d": [0.04, 0.02], "planner.s": "b"}
