"""Animations of episodes from the env's own ``rgb_array`` render (top and side views).

An episode is re-run on a single ``gym.make("SUR-Obstacles-v0",
render_mode="rgb_array")`` with the same seed (the single env reproduces a vector sub-env
bit for bit), rendering every k-th step so that at most ``max_frames`` frames are drawn
(one frame costs about 0.25 s of matplotlib drawing; the episode is played once undrawn
first to learn k). Written as an animated GIF with Pillow, or as an H.264 MP4
(``fmt="mp4"``) through imageio-ffmpeg, whose wheel carries its own ffmpeg (the extra
``[video]``; no system ffmpeg needed). Playback is real time.

Gymnasium's own ``gymnasium.wrappers.RecordVideo`` works on these envs too
(``render_mode="rgb_array"``), but needs moviepy (``pip install moviepy``, not a
dependency here: it pins an older Pillow); :func:`write_mp4` writes the frames of
``gymnasium.wrappers.RenderCollection`` without it (docs/evaluation.md).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import sur_gym  # noqa: F401
from eval.atomic import atomic_open
from eval.metrics import Trajectory, episode_metrics
from eval.rollout import ENV_ID

DEFAULT_MAX_FRAMES = 100
VIDEO_FORMATS = ("gif", "mp4")


class VideoError(RuntimeError):
    """A video that cannot be written (MP4 without imageio-ffmpeg)."""


def _imageio_ffmpeg():
    try:
        import imageio_ffmpeg
    except ImportError:
        raise VideoError("MP4 needs imageio-ffmpeg (its wheel carries ffmpeg): pip install "
                         "-e '.[video]', or use --video-format gif") from None
    return imageio_ffmpeg


def _play(policy, env, seed: int, every: int | None) -> tuple[list[np.ndarray], Trajectory]:
    """One episode on ``env``; frames of the start, every ``every``-th step and the end
    (none if ``every`` is None)."""
    obs, info = env.reset(seed=int(seed))
    scene = env.unwrapped.scenario
    traj = Trajectory.start(scene, info)
    policy.reset(obs[None], [info], [scene])
    frames = [env.render()] if every else []
    k, done = 0, False
    while not done:
        action = np.asarray(policy.act(obs[None]), dtype=np.float64)[0]
        obs, _, terminated, truncated, info = env.step(action)
        traj.record(action, info)
        k += 1
        done = terminated or truncated
        if every and (done or k % every == 0):
            frames.append(env.render())
    return frames, traj


def render_episode(policy, scenario: Any, seed: int, max_frames: int = DEFAULT_MAX_FRAMES
                   ) -> tuple[list[np.ndarray], float, dict]:
    """Frames of one episode, the time between frames (s) and the episode's metrics. The
    episode is played once without drawing to learn its length (deterministic), then
    again drawing every k-th step."""
    env = gym.make(ENV_ID, scenario=scenario, render_mode="rgb_array")
    try:
        _, dry = _play(policy, env, seed, None)
        steps = len(dry.command)
        every = max(1, math.ceil(steps / max(1, max_frames - 1)))
        frames, traj = _play(policy, env, seed, every)
        dt = float(env.unwrapped.world.dt_s)
    finally:
        env.close()
    return frames, every * dt, episode_metrics(traj)


def write_gif(frames: list[np.ndarray], frame_s: float, path: Path) -> Path:
    from PIL import Image

    images = [Image.fromarray(f) for f in frames]
    with atomic_open(path, "wb") as f:
        images[0].save(f, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(20, round(frame_s * 1000)), loop=0, optimize=False)
    return path


def write_mp4(frames: list[np.ndarray], frame_s: float, path: str | Path) -> Path:
    """H.264 MP4 (yuv420p, plays everywhere) of RGB ``frames`` [h, w, 3] uint8 shown
    ``frame_s`` apart, written atomically (a temporary file, then renamed)."""
    ffmpeg = _imageio_ffmpeg()
    path = Path(path)
    h, w = frames[0].shape[:2]
    tmp = path.with_name(f".{path.name}.tmp.mp4")
    # macro_block_size 2: yuv420p needs even sizes; others are scaled up by a pixel
    writer = ffmpeg.write_frames(str(tmp), (w, h), fps=1.0 / frame_s, codec="libx264",
                                 pix_fmt_in="rgb24", pix_fmt_out="yuv420p",
                                 macro_block_size=2, ffmpeg_log_level="error")
    try:
        writer.send(None)  # starts ffmpeg
        for frame in frames:
            writer.send(np.ascontiguousarray(frame[..., :3], dtype=np.uint8))
        writer.close()
        tmp.replace(path)
    finally:
        writer.close()
        tmp.unlink(missing_ok=True)
    return path


def record_episode(policy, scenario: Any, seed: int, path: str | Path,
                   max_frames: int = DEFAULT_MAX_FRAMES, fmt: str = "gif") -> dict:
    """Render one episode to ``path``; returns its metrics."""
    if fmt not in VIDEO_FORMATS:
        raise ValueError(f"video format must be one of {VIDEO_FORMATS}, got {fmt!r}")
    if fmt == "mp4":
        _imageio_ffmpeg()  # before the episode is drawn
    frames, frame_s, metrics = render_episode(policy, scenario, seed, max_frames)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    (write_mp4 if fmt == "mp4" else write_gif)(frames, frame_s, path)
    return metrics
