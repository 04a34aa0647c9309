"""The planners work in the plume frame: a turned and moved world gives the turned and moved commands.

Each strategy flies a mission of the kinematic point vehicle in a synthetic plume (the guidance and
the vehicle close the loop, so the inputs are a planner's own); its inputs are then fed, turned by
an angle about the origin and moved, to a planner briefed with the turned and moved area and f_dir.
Every output must be the turned and moved output of the first: the same behaviours on the same
cycles, commands and estimates within a micrometre.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from plumesim.geometry import rotate_xy, wrap_angle
from plumesim.gnc.guidance import LineCommand, LineOfSightGuidance, PolygonCommand
from plumesim.mission.kinematic import KinematicVehicle, KinematicVehicleConfig, fly_mission
from plumesim.mission.log import MissionRecorder
from plumesim.planner import STRATEGIES, PlannerInput, config_class, make_planner
from plumesim.planner.frame import PlumeFrame
from plumesim.vehicle.config import SensorConfig

SOURCE = (120.0, 40.0)
FLOW_DIR = math.radians(20.0)
CURRENT = (0.3 * math.cos(FLOW_DIR), 0.3 * math.sin(FLOW_DIR), 0.0)
AREA = dict(area_x_m=(0.0, 600.0), area_y_m=(-200.0, 300.0), area_rotation_deg=10.0, assumed_flow_dir_deg=24.0)
MODEL = {"infotaxis": dict(model_spread=0.08, model_current_mps=0.3)}
"""A strategy that carries a plume model is given the synthetic plume's: its growth across (8 cm a metre), its current."""


class _Recording:
    """A planner whose inputs are kept (the harness reads ``step``, ``declared`` and ``log``)."""

    def __init__(self, planner):
        self.planner = planner
        self.inputs: list[PlannerInput] = []

    def step(self, inp):
        self.inputs.append(inp)
        return self.planner.step(inp)

    def __getattr__(self, name):
        return getattr(self.planner, name)


def _plume_reading(points, gaussian_plume):
    plume = gaussian_plume(source_xy=SOURCE, direction_rad=FLOW_DIR)
    c = plume.sample(points) * 0.05
    return float(c[0]), float(c[1]), bool(c[0] > 2e-3), bool(c[1] > 2e-3)


def _mission_inputs(strategy, gaussian_plume, steps=6000):
    """The inputs of one closed-loop mission of ``strategy`` (at most ``steps`` cycles)."""
    cfg = dataclasses.replace(config_class(strategy)(), **AREA, **MODEL.get(strategy, {}))
    planner = _Recording(make_planner(strategy, cfg))
    start = (300.0, 60.0)
    vehicle = KinematicVehicle(KinematicVehicleConfig(), position_xy=start, heading_rad=2.0, depth_m=10.0)
    recorder = MissionRecorder(task="synthetic", strategy=strategy, seed=0, source_true_xy=SOURCE, success_radius_m=5.0)
    fly_mission(
        planner=planner,
        vehicle=vehicle,
        read_chemicals=lambda t, pts: _plume_reading(pts, gaussian_plume),
        current_at=lambda p: np.array(CURRENT),
        advance_fields=lambda t, dt: None,
        recorder=recorder,
        guidance=LineOfSightGuidance(),
        measure_flow=lambda c: (float(c[0]), float(c[1])),
        sensor_config=SensorConfig(),
        time_limit_s=steps * 0.1,
    )
    return cfg, planner.inputs


def _pairs(text):
    """The (x, y) points a reason names."""
    return [(float(x), float(y)) for x, y in re.findall(r"\((-?\d+\.?\d*), (-?\d+\.?\d*)\)", text)]


def _moved(xy, turn, shift):
    x, y = rotate_xy(xy, turn)
    return (x + shift[0], y + shift[1])


def _moved_input(inp, turn, shift):
    def opt(xy):
        return None if xy is None else _moved(xy, turn, shift)

    def vec(xy):
        return None if xy is None else rotate_xy(xy, turn)

    return dataclasses.replace(
        inp,
        position_xy=_moved(inp.position_xy, turn, shift),
        heading_rad=wrap_angle(inp.heading_rad + turn),
        flow_xy=vec(inp.flow_xy),
        left_xy=opt(inp.left_xy),
        right_xy=opt(inp.right_xy),
    )


def _moved_config(cfg, turn_deg, shift):
    """The area turned about the origin then moved by ``shift``: its rectangle, in its own turned frame, moves by
    ``shift`` turned back."""
    total = cfg.area_rotation_deg + turn_deg
    dx, dy = rotate_xy(shift, -math.radians(total))
    (x0, x1), (y0, y1) = cfg.area_x_m, cfg.area_y_m
    return dataclasses.replace(
        cfg,
        area_x_m=(x0 + dx, x1 + dx),
        area_y_m=(y0 + dy, y1 + dy),
        area_rotation_deg=total,
        assumed_flow_dir_deg=cfg.assumed_flow_dir_deg + turn_deg,
        return_xy=_moved(cfg.return_xy, math.radians(turn_deg), shift),
    )


def _assert_moved(a, b, turn, shift):
    assert (a.behaviour, a.sub_behaviour, a.new_command, a.declared) == (b.behaviour, b.sub_behaviour, b.new_command, b.declared)
    if a.source_estimate_xy is not None:
        np.testing.assert_allclose(b.source_estimate_xy, _moved(a.source_estimate_xy, turn, shift), atol=1e-6)
    ca, cb = a.command, b.command
    assert type(ca) is type(cb)
    if isinstance(ca, LineCommand):
        assert abs(wrap_angle(cb.direction_rad - ca.direction_rad - turn)) < 1e-9
        assert (ca.start_xy is None) == (cb.start_xy is None)
        if ca.start_xy is not None:
            np.testing.assert_allclose(cb.start_xy, _moved(ca.start_xy, turn, shift), atol=1e-6)
    else:
        assert isinstance(ca, PolygonCommand) and ca.closed == cb.closed
        np.testing.assert_allclose(cb.vertices_xy, [_moved(v, turn, shift) for v in ca.vertices_xy], atol=1e-6)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_a_turned_and_moved_world_gives_the_turned_and_moved_commands(strategy, gaussian_plume):
    cfg, inputs = _mission_inputs(strategy, gaussian_plume)
    reference = make_planner(strategy, cfg)
    outputs = [reference.step(inp) for inp in inputs]
    behaviours = {out.behaviour for out in outputs}
    assert outputs[-1].declared  # the harness stops at the declaration
    if strategy == "infotaxis":  # one behaviour, on a mission that detected the plume and declared
        assert behaviours == {"infotaxis", "return"} and any(inp.detected for inp in inputs), behaviours
    elif strategy != "blind":  # the mission found, tracked and lost the plume, not only searched
        assert {"find_plume", "track_in", "track_out", "reacquire"} <= behaviours, behaviours
    for turn_deg, shift in ((90.0, (0.0, 0.0)), (180.0, (-300.0, 75.0)), (225.0, (1000.0, -2000.0)), (-37.5, (12.5, 3.0))):
        turn = math.radians(turn_deg)
        planner = make_planner(strategy, _moved_config(cfg, turn_deg, shift))
        for inp, out in zip(inputs, outputs):
            _assert_moved(out, planner.step(_moved_input(inp, turn, shift)), turn, shift)
        log_a, log_b = reference.log.to_dict(), planner.log.to_dict()
        assert [t["target"] for t in log_a["transitions"]] == [t["target"] for t in log_b["transitions"]]
        for key in ("lcdps", "lcdp_s", "lt_points"):
            np.testing.assert_allclose(
                [p["position_xy"] for p in log_b[key]], [_moved(p["position_xy"], turn, shift) for p in log_a[key]], atol=1e-6
            )
        for a, b in zip(log_a["cl_estimates"], log_b["cl_estimates"]):
            assert abs(wrap_angle(math.radians(b["cl_dir_deg"] - a["cl_dir_deg"]) - turn)) < 1e-9
        # The decisions' words name world points: the turned mission's are the first's, turned and moved.
        for a, b in zip(log_a["transitions"], log_b["transitions"]):
            pa, pb = _pairs(a["reason"]), _pairs(b["reason"])
            assert len(pa) == len(pb)
            for p, q in zip(pa, pb):
                np.testing.assert_allclose(q, _moved(p, turn, shift), atol=0.15)


def test_the_frame_turns_points_headings_and_commands_both_ways():
    frame = PlumeFrame(math.radians(30.0))
    p = (10.0, -4.0)
    np.testing.assert_allclose(frame.to_world(frame.to_plume(p)), p, atol=1e-12)
    np.testing.assert_allclose(
        frame.to_plume((math.cos(math.radians(30.0)), math.sin(math.radians(30.0)))), (1.0, 0.0), atol=1e-15
    )
    assert frame.heading_to_plume(math.radians(30.0)) == pytest.approx(0.0, abs=1e-15)
    assert frame.heading_to_world(math.pi) == pytest.approx(wrap_angle(math.pi + math.radians(30.0)))
    line = frame.command_to_world(LineCommand(start_xy=(1.0, 0.0), direction_rad=0.0))
    np.testing.assert_allclose(line.start_xy, rotate_xy((1.0, 0.0), math.radians(30.0)))
    assert line.direction_rad == pytest.approx(math.radians(30.0))
    same = PlumeFrame(0.0)
    inp = PlannerInput(
        time_s=0.0, position_xy=(1.0, 2.0), heading_rad=0.5, c_left=0.0, c_right=0.0, detect_left=False, detect_right=False
    )
    assert same.identity and same.input_to_plume(inp) is inp
