"""A strategy without LCDPs, a centreline or a flow sensor (infotaxis) renders: the scene and the HUD take its log."""

import numpy as np
from PIL import Image

import tasks
from plumesim.mission.missions import run_mission
from plumesim.mission.policy import PlannerPolicy
from plumesim.render.config import RenderConfig, VideoConfig
from plumesim.render.hud import BEHAVIOUR_LABELS
from plumesim.render.video import MissionVideo


def test_an_infotaxis_mission_renders_with_its_behaviour_named(tmp_path):
    env = tasks.load("straight", seed=0, time_limit=3.0)
    policy = PlannerPolicy("infotaxis")
    config = RenderConfig(width_px=320, height_px=192, max_particles_overview=2000, max_particles_local=500)
    video = MissionVideo(tmp_path / "clip.mp4", render_config=config, video_config=VideoConfig(fps=10.0, speedup=5.0, hold_end_s=0.0),
                         frames_dir=tmp_path / "stills", title="infotaxis")  # fmt: skip
    with video:
        summary, recorder = run_mission(env, policy, task="straight", strategy="infotaxis", seed=0, on_step=video)
    result = video.close()
    assert set(recorder.arrays()["behaviour"]) == {"infotaxis"} and not policy.planner.log.lcdp_s
    assert result.rendered == 7 and (tmp_path / "clip.mp4").stat().st_size > 0
    still = np.asarray(Image.open(sorted((tmp_path / "stills").glob("*.png"))[-1]))
    assert still.shape[:2] == (192, 320) and still.std() > 5.0  # a drawn frame, not a blank one
    assert BEHAVIOUR_LABELS["infotaxis"].startswith("Infotaxis")
