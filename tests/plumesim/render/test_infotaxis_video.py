"""A strategy without LCDPs, a centreline or a flow sensor (infotaxis) renders: the scene and the HUD take its log."""

import numpy as np
import pytest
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


def _belief_spheres(scene):
    from plumesim.render.scene import BELIEF_RGBA

    violet = np.float32(BELIEF_RGBA[:3])
    return [g for g in scene.geoms[: scene.ngeom] if np.allclose(g.rgba[:3], violet)]


def test_the_posterior_is_drawn_in_the_world_on_the_map_views_only():
    import mujoco

    from plumesim.mission.registry import SCENARIOS
    from plumesim.render.scene import MAP_Z_M, MAX_BELIEF_POINTS, MissionTrace, SceneDecorator, planner_belief

    # A turned mission: the belief lives in the plume frame, the scene in the world.
    env = tasks.load("straight", seed=0, time_limit=1.0, scenario=SCENARIOS["straight"].turned(90.0))
    policy = PlannerPolicy("infotaxis")
    run_mission(env, policy, task="straight", strategy="infotaxis", seed=0)
    xy, weight = planner_belief(policy)
    belief = policy.planner.belief
    assert len(xy) == len(belief.x) > MAX_BELIEF_POINTS and weight.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(xy[7], policy.planner.frame.to_world((belief.x[7], belief.y[7])))
    assert not np.allclose(xy[:, 0], belief.x)  # turned by 90 deg: the frames differ
    assert planner_belief(PlannerPolicy("dual")) is None

    weight = np.linspace(0.0, 1.0, len(xy))  # the heaviest are the last MAX_BELIEF_POINTS
    decorator = SceneDecorator(
        RenderConfig(), source_xyz=(0.0, 50.0, -10.0), success_radius_m=5.0, sensing_radius_m=None, depth_m=10.0
    )
    counts = {}
    for view in ("topdown", "chase"):
        scene = mujoco.MjvScene(env.physics.model.ptr, maxgeom=2000)
        decorator.decorate(scene, view, MissionTrace(), None, None, (xy, weight))
        counts[view] = spheres = _belief_spheres(scene)
        if view == "topdown":
            drawn = np.array([g.pos[:2] for g in spheres])
            np.testing.assert_allclose(np.sort(drawn[:, 0]), np.sort(xy[-MAX_BELIEF_POINTS:, 0]), atol=1e-4)
            assert all(abs(g.pos[2] - (MAP_Z_M + 0.1)) < 1e-5 for g in spheres)
            assert max(g.rgba[3] for g in spheres) == pytest.approx(1.0)
    assert len(counts["topdown"]) == MAX_BELIEF_POINTS and not counts["chase"]
