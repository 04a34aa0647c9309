"""PlannerConfig: the paper's numbers as defaults, and clear errors for bad values."""

import math

import pytest

from plumesim.planner import PlannerConfig
from plumesim.planner.estimation import side_threshold
from plumesim.validation import ConfigError


def test_defaults_are_the_papers_numbers():
    cfg = PlannerConfig()
    assert (cfg.area_x_m, cfg.area_y_m) == ((0.0, 500.0), (-250.0, 250.0))
    assert (cfg.speed_mps, cfg.sample_rate_hz, cfg.find_offset_up_deg) == (2.0, 10.0, 80.0)
    assert (cfg.theta_tr_deg, cfg.theta_tl_deg) == (25.0, -25.0)
    assert (cfg.d_f_m, cfg.d_t_m, cfg.d_o_m, cfg.d_d_m) == (10.0, 5.0, 15.0, 20.0)
    assert (cfg.n_fit, cfg.n_d, cfg.window_samples) == (4, 4, 50)
    assert side_threshold(cfg.window_samples, cfg.p_t) == 30
    assert cfg.initial_cl_dir_deg is None and cfg.return_xy == (0.0, 0.0)
    # The open choices respect the paper's constraints.
    assert cfg.d_r_m > cfg.d_t_m * math.cos(math.radians(25))
    assert cfg.d_o_m > cfg.d_t_m * math.sin(math.radians(25))


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("theta_tr_deg", 0.0, "PlannerConfig.theta_tr_deg = 0.0: must be in (0, 90)"),
        ("theta_tl_deg", 10.0, "PlannerConfig.theta_tl_deg = 10.0: must be in (-90, 0)"),
        ("p_t", 2.0, "PlannerConfig.p_t = 2.0: must be in (1, 2)"),
        ("n_fit", 3, "PlannerConfig.n_fit = 3: must be an integer in [4, inf]"),
        ("d_o_m", 2.0, "PlannerConfig.d_o_m = 2.0: must be > D_T * |sin(theta)| = 2.11 m"),
        ("d_r_m", 4.0, "PlannerConfig.d_r_m = 4.0: must be > D_T * |cos(theta)| = 4.53 m"),
        ("find_start_mode", "sideways", "PlannerConfig.find_start_mode = 'sideways': must be one of 'up', 'down'"),
        ("area_x_m", (10.0, 0.0), "PlannerConfig.area_x_m = (10.0, 0.0): must be (low, high) with low < high"),
        ("initial_cl_dir_deg", math.inf, "PlannerConfig.initial_cl_dir_deg = inf: must be finite"),
        ("n_r", 0, "PlannerConfig.n_r = 0: must be an integer in [1, inf]"),
        ("window_s", 0.1, "PlannerConfig.window_s = 0.1: must hold at least 2 samples"),
    ],
)
def test_bad_values_name_the_field_the_value_and_the_rule(field, value, message):
    with pytest.raises(ConfigError) as err:
        PlannerConfig(**{field: value})
    assert str(err.value).startswith(message)


def test_config_is_frozen_and_keyword_only():
    cfg = PlannerConfig()
    with pytest.raises(Exception):
        cfg.d_t_m = 1.0
    with pytest.raises(TypeError):
        PlannerConfig(500.0)
