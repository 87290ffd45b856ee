"""Episode animations (shepherd_core.animation): frame count, file size, agents drawn where the data puts them."""

import json

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from PIL import Image

from shepherd_core import animation
from shepherd_core.animation import AnimationOptions, EpisodeFrames, FrameRenderer, frame_steps, write_animation
from shepherd_core.plotting import COLORS

RGB = {
    name: np.array([round(255 * c) for c in to_rgb(color)])
    for name, color in (
        ("herder", COLORS["herders"]),
        ("target", COLORS["targets"]),
        ("inactive", animation.INACTIVE),
        ("background", animation.BACKGROUND),
    )
}


def nearest_color(pixel) -> str:
    """Which of the scene's agent/background colours ``pixel`` (3,) is closest to."""
    return min(RGB, key=lambda k: float(np.sum((RGB[k] - np.asarray(pixel, dtype=float)) ** 2)))


def synthetic_episode(steps=40, dt=0.01):
    """Herder 0 moves along y = 15 from x = -15 to 15, herder 1 sits at (0, -15) and turns inactive
    half-way, two targets sit at (-15, -8) and (15, 8); one obstacle far away at (0, 22)."""
    t = np.arange(steps) * dt
    x = np.linspace(-15.0, 15.0, steps)
    herders = np.stack([np.stack((x, np.full(steps, 15.0)), -1), np.tile([0.0, -15.0], (steps, 1))], axis=1)
    targets = np.tile(np.array([[-15.0, -8.0], [15.0, 8.0]]), (steps, 1, 1))
    active = np.ones((steps, 2), dtype=bool)
    active[steps // 2 :, 1] = False
    chosen = np.tile([0, 1], (steps, 1))
    return EpisodeFrames(
        t,
        herders,
        targets,
        np.linspace(0, 0.5, steps),
        np.array([[0.0, 22.0]]),
        np.array([0.0]),
        active,
        chosen,
        "synthetic",
    )


def gif_frames(path):
    with Image.open(path) as im:
        frames = []
        for i in range(im.n_frames):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB")))
    return frames


def test_frame_steps_spread_evenly_with_first_and_last():
    assert frame_steps(5, 150).tolist() == [0, 1, 2, 3, 4]
    s = frame_steps(3001, 150)
    assert len(s) == 150 and s[0] == 0 and s[-1] == 3000 and np.all(np.diff(s) > 0)
    assert np.diff(s).max() - np.diff(s).min() <= 1


def test_gif_shows_the_agents_where_the_data_puts_them(tmp_path, params):
    ep = synthetic_episode()
    opts = AnimationOptions(fps=8, max_frames=12, trail=0.05, size=320)
    written, _ = write_animation(ep, params, tmp_path / "ep", opts, formats=("gif",))
    assert written == [tmp_path / "ep.gif"]
    frames = gif_frames(written[0])
    steps = frame_steps(len(ep.t), opts.max_frames)
    assert len(frames) == len(steps) == 12 and frames[0].shape == (320, 320, 3)
    projector = FrameRenderer(ep, params, opts)
    try:
        for frame, k in zip(frames, steps):
            (hr, hc), (ir, ic) = projector.pixel(ep.herders[k])
            assert nearest_color(frame[hr, hc]) == "herder"
            assert nearest_color(frame[ir, ic]) == ("herder" if ep.active[k, 1] else "inactive")
            for r, c in projector.pixel(ep.targets[k]):
                assert nearest_color(frame[r, c]) == "target"
        # the moving herder has left its start: only background (or a faint trail) is drawn there now
        (r0, c0), _ = projector.pixel(ep.herders[0])
        assert nearest_color(frames[-1][r0, c0]) == "background"
        assert nearest_color(frames[0][r0, c0]) == "herder"
    finally:
        projector.close()


def test_mp4_has_one_frame_per_gif_frame(tmp_path, params):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")  # pinned in requirements.txt; a bare core venv may lack it
    opts = AnimationOptions(fps=10, max_frames=20, size=160)
    written, notes = write_animation(synthetic_episode(steps=60), params, tmp_path / "ep", opts)
    assert [p.suffix for p in written] == [".gif", ".mp4"] and notes == []
    nframes, secs = imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "ep.mp4"))
    assert nframes == 20 and secs == pytest.approx(2.0, abs=0.15)
    assert len(gif_frames(tmp_path / "ep.gif")) == 20


def test_mp4_skipped_with_a_note_without_ffmpeg(tmp_path, params, monkeypatch):
    monkeypatch.setattr(animation, "ffmpeg_exe", lambda: None)
    written, notes = write_animation(synthetic_episode(steps=5), params, tmp_path / "ep", AnimationOptions(size=160))
    assert written == [tmp_path / "ep.gif"] and len(notes) == 1 and notes[0].startswith("MP4 skipped")
    assert not (tmp_path / "ep.mp4").exists()


def test_bad_options_and_shapes_are_rejected():
    with pytest.raises(ValueError, match="multiple of 16"):
        AnimationOptions(size=300)
    with pytest.raises(ValueError, match="fps"):
        AnimationOptions(fps=0)
    ep = synthetic_episode()
    with pytest.raises(ValueError, match="active has shape"):
        EpisodeFrames(ep.t, ep.herders, ep.targets, ep.chi, ep.centers, ep.yaw, active=np.ones((3, 2), dtype=bool))
    with pytest.raises(ValueError, match="disagree"):
        EpisodeFrames(ep.t[:-1], ep.herders, ep.targets, ep.chi, ep.centers, ep.yaw)


def test_plot_episode_animate_bad_option_is_one_line(tmp_path, capsys):
    from shepherd_core.evaluation.episode_figure import main as plot

    assert plot(["--controller", "vortex", "--animate", "--size", "100", "--out", str(tmp_path / "f.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("plot_episode: error:") and "size" in err
    assert not (tmp_path / "f.png").exists()


@pytest.mark.slow
def test_plot_episode_animates_a_30s_episode_in_a_few_mb(tmp_path, capsys):
    """10H-100T, 3000 steps (30 s; vortex herders: independent of the committed model) with the
    default options: 150 frames, a GIF of a few MB."""
    from shepherd_core.evaluation.episode_figure import main as plot

    out = tmp_path / "ep.png"
    args = [
        "--herders",
        "10",
        "--targets",
        "100",
        "--obstacles",
        "3",
        "--seed",
        "3",
        "--max-steps",
        "3000",
        "--controller",
        "vortex",
        "--animate",
        "--out",
        str(out),
    ]
    assert plot(args) == 0
    meta = json.loads(out.with_suffix(".json").read_text())
    assert meta["episode"]["steps"] >= 1500  # a long episode, so the frames are subsampled
    gif = tmp_path / "ep.gif"
    assert 100_000 < gif.stat().st_size < 5_000_000
    assert len(gif_frames(gif)) == AnimationOptions().max_frames
    assert f"wrote {gif}" in capsys.readouterr().out


def write_bag(path, params, seed=5, size=(2, 6, 1), max_steps=80, hold_s=0.0, herding=None):
    """A bag as the recorder writes it, without DDS: 2 vortex herders, 6 targets, 1 obstacle, herder 1
    marked inactive from step 30 on; the states, the episode's obstacles and its done status.
    ``size`` (N, M, C), ``hold_s`` (a hold phase, in the run info too) and ``herding`` (idle rule)
    make other episodes; returns the trajectory hook and the episode's summary."""
    from rclpy.serialization import serialize_message

    from shepherd_bag import bag, schemas
    from shepherd_core.controllers.vortex import VortexController
    from shepherd_core.metrics import chi
    from shepherd_core.rollout import trajectory, run_batch
    from shepherd_core.sim import BatchSim
    from shepherd_sim import conversions, topics

    from shepherd_core.hold import hold_steps_of

    sim = BatchSim.sample(params, *size, [seed], max_steps=max_steps, hold_steps=hold_steps_of(hold_s, params.dt))
    traj = trajectory(0)
    [summary] = run_batch(sim, VortexController(params), None, None, traj, herding)
    ns = lambda k: 10**9 + k * int(round(params.dt * 1e9))  # noqa: E731
    with bag.BagWriter(path) as w:
        state = w.add_topic(topics.STATE, "shepherd_msgs/msg/SwarmState", [schemas.qos_profile(depth=1000)])
        obstacles = w.add_topic(
            topics.OBSTACLES,
            "shepherd_msgs/msg/ObstacleSet",
            [schemas.qos_profile(depth=1, durability="transient_local")],
        )
        status = w.add_topic(topics.STATUS, "shepherd_msgs/msg/EpisodeStatus", [schemas.qos_profile(depth=1000)])
        w.write(
            obstacles,
            ns(0),
            serialize_message(
                conversions.obstacle_set_msg(ns(0), sim.obstacles.centers[0], sim.obstacles.yaw[0], params)
            ),
        )
        for k, (h, t) in enumerate(traj.values):
            arrays = conversions.SwarmArrays(
                ns(k),
                0,
                k,
                k * params.dt,
                np.arange(size[0]),
                np.arange(size[0]) != 1 if k >= 30 else np.ones(size[0], dtype=bool),
                h,
                t,
                float(chi(t[None], params.goal_radius)[0]),
            )
            msg = conversions.swarm_state_msg(arrays)
            w.write(state, ns(k), serialize_message(msg))
        last = len(traj.values) - 1
        w.write(
            status,
            ns(last),
            serialize_message(conversions.episode_status_msg(ns(last), 0, seed, last, params.dt, sim.metrics, 0, True)),
        )
        w.add_metadata(
            "shepherd_run",
            {
                "seed": str(seed),
                "run_info_json": json.dumps({"seed": seed, "params": params.as_dict(), "hold_s": hold_s}),
            },
        )
    return traj, summary


@pytest.mark.ros
def test_analyze_animate_draws_the_recorded_episode(tmp_path, params, capsys):
    from shepherd_bag import analyze
    from shepherd_bag.animate import recording_frames

    write_bag(tmp_path / "bag", params)
    out = tmp_path / "out"
    rc = analyze.main(
        [
            str(tmp_path / "bag"),
            "--out",
            str(out),
            "--no-plots",
            "--animate",
            "--max-frames",
            "10",
            "--size",
            "320",
            "--trail",
            "0",
        ]
    )
    printed = capsys.readouterr().out
    assert rc == 0, printed
    assert f"wrote {out / 'episode_0.gif'}" in printed and (out / "episode_0.mp4").stat().st_size > 0
    frames = gif_frames(out / "episode_0.gif")
    rec = analyze.load_episodes(tmp_path / "bag")[0]
    assert rec.active.shape == (81, 2) and rec.active[29, 1] and not rec.active[30, 1]
    ep = recording_frames(rec, params, None, "")
    steps = frame_steps(len(rec.t), 10)
    assert len(frames) == len(steps) == 10
    projector = FrameRenderer(ep, params, AnimationOptions(max_frames=10, size=320, trail=0))
    try:
        for frame, k in zip(frames, steps):
            (r0, c0), (r1, c1) = projector.pixel(rec.herders[k])
            assert nearest_color(frame[r0, c0]) == "herder"
            assert nearest_color(frame[r1, c1]) == ("herder" if k < 30 else "inactive")
    finally:
        projector.close()


@pytest.mark.ros
def test_analyze_recomputes_the_hold_metrics_and_draws_chi_past_t_g(tmp_path, params, capsys):
    """A 3H-6T episode (seed 3, contain) recorded with a 2 s hold: analyze recomputes the hold
    metrics from the states alone, equal to the world's (its metrics.jsonl record), and Fig. 4 and
    the animation show the hold."""
    from shepherd_bag import analyze
    from shepherd_bag.animate import recording_frames
    from shepherd_core.params import load_herding

    _, summary = write_bag(tmp_path / "bag", params, 3, (3, 6, 1), None, 2.0, load_herding(idle_behavior="contain"))
    assert summary.success and summary.hold["hold_steps"] == 200
    metrics = tmp_path / "metrics.jsonl"
    metrics.write_text(json.dumps({"episode": 0, **summary.as_dict()}) + "\n")
    out = tmp_path / "out"
    rc = analyze.main([str(tmp_path / "bag"), "--metrics", str(metrics), "--out", str(out)])
    printed = capsys.readouterr().out
    assert rc == 0, printed
    [ep] = json.loads((out / "analysis.json").read_text())["episodes"]
    assert {k: ep["summary"][k] for k in summary.hold} == summary.hold
    assert {"hold_min_chi", "hold_fraction_ge_0_99", "escaped"} <= set(ep["world_metrics"])
    assert (out / "episode_0_radial.png").stat().st_size > 0
    rec = analyze.load_episodes(tmp_path / "bag")[0]
    frames = recording_frames(rec, params, None, "")
    assert frames.t_g == pytest.approx(rec.t[0] + summary.gathering_time)
