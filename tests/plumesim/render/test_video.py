"""The video's frame schedule and its arguments (the encoded clip itself: test_render.py)."""

import pytest

from plumesim.render.config import VideoConfig
from plumesim.render.video import MissionVideo, scheduled_frame_count


def test_frames_fall_on_the_simulated_clock():
    cfg = VideoConfig(fps=30.0, speedup=10.0, start_s=100.0)
    # A frame every 1/3 s of simulated time from 100 s.
    assert scheduled_frame_count(cfg, 100.0) == 1
    assert scheduled_frame_count(cfg, 110.0) == 31
    assert scheduled_frame_count(cfg, 110.3) == 31
    assert scheduled_frame_count(cfg, 99.0) == 0
    assert scheduled_frame_count(cfg, 101.0) == 4  # 100, 100 1/3, 100 2/3, 101
    # duration cuts the schedule; a mission ending earlier cuts it first.
    short = VideoConfig(fps=10.0, speedup=1.0, start_s=0.0, duration_s=2.0)
    assert scheduled_frame_count(short, 600.0) == 21
    assert scheduled_frame_count(short, 1.05) == 11
    # Faster than the 0.1 s control step: frames still fall at their own times (steps repeat).
    slow = VideoConfig(fps=30.0, speedup=1.0)
    assert scheduled_frame_count(slow, 1.0) == 31


def test_video_arguments():
    with pytest.raises(ValueError, match=r"path = 'clip.avi': must end in .mp4"):
        MissionVideo("clip.avi")
    with pytest.raises(ValueError, match="nothing to write"):
        MissionVideo(None)
    video = MissionVideo("never.mp4")
    with pytest.raises(RuntimeError, match="it never saw a step"):
        video.close()
