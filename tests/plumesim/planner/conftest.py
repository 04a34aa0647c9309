"""Helpers for the planner tests: a scripted driver and a synthetic Gaussian plume.

The driver moves a perfect point vehicle along the planner's current command (0.2 m per
0.1 s step, i.e. 2 m/s) and feeds the planner the readings a test scripts, so every
transition can be provoked deliberately. The Gaussian plume is a time-averaged plume for
testing the side test's geometry only; the missions use the real Lagrangian plume.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from plumesim.gnc.guidance import LineCommand, PolygonCommand
from plumesim.planner import PlannerInput
from plumesim.vehicle.config import SensorConfig
from plumesim.vehicle.sensors import sensor_points


class Driver:
    """Steps a planner with scripted readings while following its commands exactly."""

    def __init__(self, planner, start_xy=(500.0, -250.0), dt_s=0.1, speed_mps=2.0, flow_xy=(0.3, 0.0), nose_offset_m=None):
        self.planner = planner
        self.sensor_config = None if nose_offset_m is None else SensorConfig(nose_offset_m=nose_offset_m)
        """With a nose offset the planner is also given the two sensors' positions (left_xy, right_xy)."""
        self.sensors_xy = None
        self.position = np.array(start_xy, dtype=float)
        self.heading = 0.0
        self.time_s = 0.0
        self.dt_s = dt_s
        self.step_m = speed_mps * dt_s
        self.flow_xy = flow_xy
        self.out = None
        self._vertex = 0

    def _advance(self) -> None:
        command = self.out.command
        if isinstance(command, LineCommand):
            self.heading = command.direction_rad
        elif isinstance(command, PolygonCommand):
            if self.out.new_command:
                self._vertex = 0
            target = np.array(command.vertices_xy[self._vertex])
            if np.hypot(*(target - self.position)) < self.step_m:
                self._vertex = (self._vertex + 1) % len(command.vertices_xy)
                target = np.array(command.vertices_xy[self._vertex])
            d = target - self.position
            self.heading = math.atan2(d[1], d[0])
        self.position = self.position + self.step_m * np.array([math.cos(self.heading), math.sin(self.heading)])
        self.time_s += self.dt_s

    def step(self, left=False, right=False, c_left=None, c_right=None, position=None):
        """One cycle with detection flags (readings default to 1 where detected, else 0)."""
        if self.out is not None:
            self._advance()
        if position is not None:
            self.position = np.array(position, dtype=float)
        sensors = {}
        if self.sensor_config is not None:
            pts = sensor_points((*self.position, -10.0), self.heading, self.sensor_config)
            self.sensors_xy = (tuple(pts[0, :2]), tuple(pts[1, :2]))
            sensors = {"left_xy": self.sensors_xy[0], "right_xy": self.sensors_xy[1]}
        self.out = self.planner.step(
            PlannerInput(
                time_s=self.time_s,
                position_xy=tuple(self.position),
                heading_rad=self.heading,
                c_left=(1.0 if left else 0.0) if c_left is None else c_left,
                c_right=(1.0 if right else 0.0) if c_right is None else c_right,
                detect_left=left,
                detect_right=right,
                flow_xy=self.flow_xy,
                **sensors,
            )
        )
        return self.out

    def run(self, n, **kw):
        return [self.step(**kw) for _ in range(n)]

    def run_until(self, predicate, max_steps=100000, **kw):
        for _ in range(max_steps):
            out = self.step(**kw)
            if predicate(out):
                return out
        raise AssertionError(f"condition not reached in {max_steps} steps; behaviour {self.out.behaviour}")

    def travel(self, distance_m, **kw):
        """Steps until about ``distance_m`` has been flown."""
        return self.run(int(math.ceil(distance_m / self.step_m)), **kw)


class GaussianPlume:
    """A time-averaged Gaussian plume from ``source_xy`` along ``direction_rad`` (test geometry only)."""

    def __init__(self, source_xy=(50.0, 0.0), direction_rad=0.0, sigma0_m=0.5, spread=0.08):
        self.source = np.asarray(source_xy, dtype=float)
        self.direction = direction_rad
        self.sigma0 = sigma0_m
        self.spread = spread

    def reset(self, rng):
        pass

    def step(self, t, dt):
        pass

    def sample(self, points):
        pts = np.atleast_2d(np.asarray(points, dtype=float))[:, :2] - self.source
        c, s = math.cos(self.direction), math.sin(self.direction)
        along = pts[:, 0] * c + pts[:, 1] * s
        cross = -pts[:, 0] * s + pts[:, 1] * c
        sigma = self.sigma0 + self.spread * np.maximum(along, 0.0)
        value = np.exp(-0.5 * (cross / sigma) ** 2) / sigma
        return np.where(along > 0.0, value, 0.0)


@pytest.fixture
def driver_for():
    return Driver


@pytest.fixture
def gaussian_plume():
    return GaussianPlume
