"""The physics of the plume-tracing tasks: the REMUS 100's MuJoCo model hosting the environmental fields.

:class:`Physics` advances the current and the plume on the physics clock, applies the
hydrodynamics before every substep with the current at the vehicle, samples the two chemical
sensors and the flow sensor, and gives the named accessors every reader of the vehicle's state
uses. ``tasks.plume_tracing`` builds it on the scene and re-exports it.
"""

from __future__ import annotations

import mujoco as mj
import numpy as np
from dm_control import mujoco

from plumesim.fields.protocol import FieldSet, check_current_sample
from plumesim.mission.scenarios import MAX_CURRENT_MPS
from plumesim.planner import FlowSensor
from plumesim.vehicle import remus100 as remus
from plumesim.vehicle.hydrodynamics import make_hydrodynamics
from plumesim.vehicle.sensors import ChemicalSensorPair

__all__ = ["Physics", "ACTUATORS", "N_ACTUATORS"]

N_ACTUATORS = 3
ACTUATORS = ("propeller", "rudder", "stern_planes")


class Physics(mujoco.Physics):
    """The REMUS 100 in its environmental fields.

    The small named accessors below are the only code that reads the vehicle's state
    (through :class:`plumesim.vehicle.remus100.Remus100Accessors`, which resolves the named indices once).
    Until :meth:`host` gives it fields, the vehicle is in still, clean water.
    """

    _fields: FieldSet | None = None
    _sensors: ChemicalSensorPair | None = None
    _flow_sensor: FlowSensor | None = None
    _max_current_mps: float = MAX_CURRENT_MPS

    def _reload_from_data(self, data):
        self._current = np.zeros(3)
        self._current_measured = np.zeros(3)
        self._reading = np.zeros(4)  # left, right, left detected, right detected
        super()._reload_from_data(data)
        self._mj_model, self._mj_data = self.model.ptr, self.data.ptr  # MuJoCo's own structs, for the accessors
        self._vehicle = remus.Remus100Accessors(self._mj_model)
        # The model says which hydrodynamics it was built for: MuJoCo's fluid model needs a medium.
        self._hydro = make_hydrodynamics(self.model.ptr, "mujoco" if self.model.opt.density > 0 else "prestero")

    # ----------------------------------------------------------------- the plug-ins
    def host(
        self, fields: FieldSet, sensors: ChemicalSensorPair, flow_sensor: FlowSensor, max_current_mps: float = MAX_CURRENT_MPS
    ) -> None:
        """Plug the fields, the chemical sensor pair and the flow sensor into this physics; a current
        sample faster than ``max_current_mps`` is refused."""
        self._fields = fields
        self._sensors = sensors
        self._flow_sensor = flow_sensor
        self._max_current_mps = float(max_current_mps)

    @property
    def fields(self) -> FieldSet | None:
        return self._fields

    @property
    def plume(self):
        """The plume field (None before :meth:`host`)."""
        return None if self._fields is None else self._fields.plume

    def step(self, nstep: int = 1) -> None:
        """One control step: ``nstep`` physics substeps, each after the hydrodynamics, then the fields and sensors.

        The current is sampled at the vehicle once per control step (the vehicle moves 0.2 m in
        it; the current varies over its 10 m grid cells).
        """
        m, d = self._mj_model, self._mj_data
        t0 = float(d.time)
        self._update_current()
        warnings_before = self._warnings.tolist()  # MuJoCo's warning counters (dm_control's view of them)
        self._hydro.substeps(m, d, self._current, nstep)  # the hydrodynamics, then mj_step, nstep times
        mj.mj_forward(m, d)  # site and body poses of the new state (cameras, renderers)
        if self._warnings.tolist() != warnings_before:
            self._check_new_warnings(warnings_before)
        if self._fields is not None:
            self._fields.step(t=t0, dt=float(d.time) - t0)
        self._sense()

    def _check_new_warnings(self, before: list[int]) -> None:
        """dm_control's ``check_invalid_state`` over a change of the warning counters from ``before``: a
        ``PhysicsError`` naming the warnings that grew (logged instead inside ``suppress_physics_errors``).

        :meth:`step` compares the counters itself, as plain ints, and only when they changed replays
        the change inside dm_control's check (their old values back, then the new ones), so the test,
        the message and the error are dm_control's own.
        """
        after = self._warnings.copy()
        self._warnings[:] = before
        with self.check_invalid_state():
            self._warnings[:] = after

    def after_reset(self):
        super().after_reset()
        self._update_current()
        self._sense()

    def _update_current(self) -> None:
        if self._fields is None:
            self._current[:] = 0.0
        else:
            fields = self._fields
            sample = fields.current(self.vehicle_position())
            self._current[:] = check_current_sample("flow", fields.flow, sample, 1, self._max_current_mps)[0]

    def _sense(self) -> None:
        """Sample the chemical sensors at the MJCF sites and measure the current (flow sensor)."""
        if self._sensors is not None:
            r = self._sensors.update(float(self._mj_data.time), self.chem_positions())
            reading = self._reading  # element by element: no array from a tuple
            reading[0], reading[1], reading[2], reading[3] = r.left, r.right, float(r.left_detected), float(r.right_detected)
        if self._flow_sensor is not None:
            measured, current = self._current_measured, self._current
            measured[0], measured[1] = self._flow_sensor.measure(current[:2])
            measured[2] = current[2]

    # --------------------------------------------------------------- the accessors
    def vehicle_position(self) -> np.ndarray:
        """World position of the vehicle's centre of buoyancy (m)."""
        return self._vehicle.position(self._mj_data)

    def vehicle_xy(self) -> tuple[float, float]:
        """The horizontal part of :meth:`vehicle_position` as plain floats (m)."""
        return self._vehicle.position_xy(self._mj_data)

    def heading(self) -> float:
        """Heading (rad), counter-clockwise from +x."""
        return self._vehicle.heading(self._mj_data)

    def attitude(self) -> np.ndarray:
        """(roll, pitch) in rad: roll positive starboard down, pitch positive nose up."""
        d = self._mj_data
        return np.array([self._vehicle.roll(d), self._vehicle.pitch(d)])

    def depth(self) -> float:
        return self._vehicle.depth(self._mj_data)

    def velocity(self) -> np.ndarray:
        """World velocity over ground (m/s)."""
        return self._vehicle.velocity_world(self._mj_data)

    def angular_velocity(self) -> np.ndarray:
        """Body rates (rad/s) in the body axes: x forward, y port, z up."""
        return self._vehicle.body_velocity(self._mj_data)[1]

    def water_speed(self) -> float:
        """Forward speed through the water (m/s)."""
        return self._vehicle.water_speed(self._mj_data, self._current)

    def kinematics(self) -> remus.VehicleKinematics:
        """Position, heading, roll, pitch, depth, velocity, body rates and water speed at once
        (the accessors above, the same numbers: plumesim.vehicle.remus100.VehicleKinematics)."""
        return self._vehicle.kinematics(self._mj_data, self._current)

    def chem_positions(self) -> np.ndarray:
        """(2, 3) world positions of the sites chem_left (port) and chem_right (starboard)."""
        return self._vehicle.chem_positions(self._mj_data)

    def chemical_reading(self) -> np.ndarray:
        """(c_left, c_right, left detected, right detected) of the last 10 Hz sample."""
        return self._reading.copy()

    def true_current(self) -> np.ndarray:
        """The current at the vehicle (m/s), the truth the flow sensor measures."""
        return self._current.copy()

    def measured_current(self) -> np.ndarray:
        return self._current_measured.copy()

    def place_vehicle(self, position, heading_rad: float, speed_mps: float) -> None:
        """Put the vehicle at ``position`` on ``heading_rad``, moving ``speed_mps`` through the water
        (and with the current there), fins centred."""
        d = self._mj_data
        self._vehicle.set_pose(d, position, heading_rad)
        self._update_current()
        self._vehicle.set_water_speed(d, speed_mps, self._current)

    def set_actuators(self, ctrl) -> None:
        np.copyto(self._mj_data.ctrl[:N_ACTUATORS], ctrl)
