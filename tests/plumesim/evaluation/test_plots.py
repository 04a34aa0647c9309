"""The plume figure: written whole, readable as a PNG, for a developed plume and an empty one."""

import os

import numpy as np

from plumesim.evaluation.plots import plume_figure
from plumesim.fields.config import PlumeConfig
from plumesim.fields.flow import UniformFlow
from plumesim.fields.plume import LagrangianPlume


def _png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_plume_figure_writes_a_png_in_place_of_the_old_file(tmp_path, seed):
    plume = LagrangianPlume(PlumeConfig(release_rate=50.0), UniformFlow((0.5, 0.0, 0.0)), seed=seed)
    plume.spin_up(300.0, dt=2.0)
    target = tmp_path / "figs" / "plume.png"
    target.parent.mkdir()
    target.write_bytes(b"old")
    assert plume_figure(plume, target, title="test") == target
    width, height = _png_size(target)
    assert width > 600 and height > 800
    assert sorted(os.listdir(target.parent)) == ["plume.png"]  # no temporary file left behind
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(target).st_mode & 0o777 == 0o666 & ~umask  # the mode of any file the user writes


def test_plume_figure_of_an_empty_plume(tmp_path):
    plume = LagrangianPlume(PlumeConfig(), UniformFlow(), seed=0)
    path = plume_figure(plume, tmp_path / "empty.png", depth_band_m=(-12.0, -8.0))
    assert _png_size(path)[0] > 0
    assert np.isfinite(plume.concentration([[50.0, 0.0, -10.0]])).all()


def test_sweep_figure_draws_one_curve_per_value_of_a_second_sweep(tmp_path, monkeypatch):
    # regression: with two --set sweeps two rows shared an x value and sorting compared dicts (TypeError)
    from plumesim.evaluation import plots

    summary = [
        {
            "task": "dynamic",
            "strategy": "dual",
            "n": 10,
            "overrides": {"sensor.separation_m": sep, "planner.theta_tr_deg": th},
            "success_rate": 0.5 + sep / 10,
            "ci95_low": 0.3,
            "ci95_high": 0.8,
            "error_median_m": 2.0,
            "error_p90_m": 4.0,
        }
        for sep in (0.5, 0.1, 1.0)
        for th in (15, 35)
    ]
    figures = []
    monkeypatch.setattr(plots, "_save_and_close", lambda fig, path: figures.append(fig) or path)
    plots.sweep_figure(summary, "sensor.separation_m", tmp_path / "sweep.png")
    ax_s = figures[0].axes[0]
    curves = {line.get_label(): line.get_xdata().tolist() for line in ax_s.get_lines()}
    assert curves == {
        "dynamic / dual, planner.theta_tr_deg=15": [0.1, 0.5, 1.0],
        "dynamic / dual, planner.theta_tr_deg=35": [0.1, 0.5, 1.0],
    }


def test_success_rate_figure_with_every_and_no_mission_successful(tmp_path):
    # regression: matplotlib refused a yerr that rounding had made a hair negative (100/100 and 0/10)
    from plumesim.evaluation.plots import success_rate_figure
    from plumesim.evaluation.statistics import wilson_interval

    summary = []
    for strategy, k, n in (("dual", 100, 100), ("flow", 0, 10)):
        lo, hi = wilson_interval(k, n)
        summary.append(
            {
                "task": "straight",
                "strategy": strategy,
                "n": n,
                "successes": k,
                "success_rate": k / n,
                "ci95_low": lo,
                "ci95_high": hi,
            }
        )
    path = success_rate_figure(summary, tmp_path / "rate.png")
    assert path.exists() and path.stat().st_size > 1000


def test_sweep_figure_of_a_vector_parameter_puts_one_tick_per_value(tmp_path, monkeypatch):
    # regression: a vector's value went through float() (TypeError)
    from plumesim.evaluation import plots

    summary = [
        {
            "task": "random_straight",
            "strategy": "infotaxis",
            "n": 10,
            "overrides": {"planner.model_diffusivity_m2ps": d},
            "success_rate": rate,
            "ci95_low": rate - 0.1,
            "ci95_high": rate + 0.1,
            "error_median_m": 2.0,
            "error_p90_m": 4.0,
        }
        for d, rate in (([0.01, 0.005], 0.4), ([0.04, 0.02], 0.7))
    ]
    figures = []
    monkeypatch.setattr(plots, "_save_and_close", lambda fig, path: figures.append(fig) or path)
    plots.sweep_figure(summary, "planner.model_diffusivity_m2ps", tmp_path / "sweep.png")
    ax_s = figures[0].axes[0]
    (line,) = ax_s.get_lines()
    assert line.get_xdata().tolist() == [0.0, 1.0] and line.get_ydata().tolist() == [40.0, 70.0]
    assert [t.get_text() for t in ax_s.get_xticklabels()] == ["[0.01, 0.005]", "[0.04, 0.02]"]
