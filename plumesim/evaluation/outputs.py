"""One mission's files: its log (``mission.npz``), summary (``summary.json``) and the paper's figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from plumesim.atomic import staged_folder, write_json
from plumesim.evaluation.plots import OPERATIONAL_AREA, mission_figures
from plumesim.mission.log import MissionRecorder

__all__ = ["MISSION_OUTPUTS", "write_mission_outputs"]


def write_mission_outputs(recorder: MissionRecorder, out_dir, *, plume=None, area=OPERATIONAL_AREA) -> list[Path]:
    """The mission's log (``mission.npz``), summary (``summary.json``) and the paper's figures, in ``out_dir``;
    ``area`` is the operational area the figures outline (ranges, or the corners of ``Scenario.area``).

    They appear together or not at all (:func:`plumesim.atomic.staged_folder`): a full disk
    leaves ``out_dir`` as it was and raises the OSError.
    """
    out_dir = Path(out_dir)
    with staged_folder(out_dir) as stage:
        paths = [
            Path(recorder.save_npz(stage / "mission.npz")),
            write_json(stage / "summary.json", _jsonable(recorder.summary())),
        ]
        paths += mission_figures(recorder, stage, plume=plume, area=area)
    return [out_dir / p.name for p in paths]


MISSION_OUTPUTS = ("mission.npz", "summary.json", "trajectory.png", "trajectory_source.png", "cl_dir.png", "heading.png")
"""The files :func:`write_mission_outputs` writes (the scripts check they can be written before flying)."""


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj
