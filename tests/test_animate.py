"""Animations of strikes (ocp.figures.animate): frames, timing, geometry, sources and errors."""

import json
import os
import sys

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from ocp import de_leva_arm, paper_arm, simulate
from ocp.figures.animate import (
    HAND_COLOUR,
    POINT_COLOUR,
    TRAIL_COLOUR,
    animate,
    fit_lengths,
    frame_layout,
    frame_times,
    joint_positions,
    load_strike,
)
from ocp.model import Chain, PointMass

SIZE = (320, 180)  # small frames keep every test fast
# A pixel "has" a drawn colour when it is within this RGB distance (0..255 scale) of it:
# the GIF's palette and antialiasing shift solid pixels by a few units, while the
# other colours of a frame (white, greys, navy, blue, red, orange, green) are > 100 apart.
COLOUR_TOL = 60.0


@pytest.fixture(scope="module")
def strike():
    """The paper's free strike over its first 0.3 s (before the straight arm, 0.356 s)."""
    return simulate(paper_arm(), np.linspace(0.0, 0.3, 61), torque=[30.0, 0.0],
                    q0=[np.pi / 4, 0.0], convention="segment")


@pytest.fixture(scope="module")
def gif(strike, tmp_path_factory):
    path = tmp_path_factory.mktemp("gif") / "free.gif"
    out = animate(strike, path, fps=20, duration=0.5, size=SIZE, progress=False)
    return out, path


def frames(path):
    with Image.open(path) as im:
        out = []
        for k in range(im.n_frames):
            im.seek(k)
            out.append((np.asarray(im.convert("RGB")).astype(float), im.info.get("duration")))
        return out


def mask(rgb, colour, box=None):
    """Pixels near ``colour`` (RGB 0..1), optionally only inside box (left, top, right, bottom)."""
    near = np.linalg.norm(rgb - 255.0 * np.asarray(colour), axis=-1) < COLOUR_TOL
    if box is not None:
        keep = np.zeros_like(near)
        left, top, right, bottom = (int(round(v)) for v in box)
        keep[top:bottom, left:right] = True
        near &= keep
    return near


def centroid(m):
    rows, cols = np.nonzero(m)
    return np.array([cols.mean(), rows.mean()])


def layout_of(traj, points=()):
    """The frame layout the animation must use: every joint, hand and point over the strike."""
    pos = joint_positions(traj.q, traj.chain.lengths).reshape(-1, 2)
    return frame_layout(np.concatenate([pos] + [np.asarray(p).reshape(-1, 2) for p in points]), SIZE)


# -- timing ------------------------------------------------------------------------------
def test_gif_has_the_frames_and_delay_asked_for(gif):
    out, path = gif
    assert out == [path]
    fr = frames(path)
    # 0.5 s at 20 frames/s: 10 intervals, 11 frames (first and last sample), 50 ms each.
    # A missing end frame, an extra one, or Pillow merging frames would change the count.
    assert len(fr) == 11
    assert all(d == 50 for _, d in fr)
    assert fr[0][0].shape == (SIZE[1], SIZE[0], 3)


def test_frame_times_span_the_strike_with_the_stated_slow_motion():
    times, slow = frame_times(0.0, 0.3, fps=20, duration=0.5)
    assert times.size == 11 and times[0] == 0.0 and times[-1] == 0.3
    assert np.allclose(np.diff(times), 0.03, rtol=1e-12, atol=0)
    assert slow == pytest.approx(0.5 / 0.3, rel=1e-12)  # 10 frames / 20 fps over 0.3 s
    # default: the largest 1, 2, 2.5, 5 x 10^k keeping the playback within 5 s
    times, slow = frame_times(0.0, 0.2, fps=25)
    assert slow == pytest.approx(25.0) and times.size == 126
    times, slow = frame_times(0.0, 0.356114, fps=25)
    assert slow == 10.0  # 14.04 allowed -> 10
    # steps of 1 / (25 * 10) = 4 ms of strike time; the span is 89.03 steps, so 90 steps with
    # the last one shortened to end exactly at the final sample
    assert times.size == 91 and times[-1] == 0.356114
    assert np.allclose(np.diff(times[:-1]), 0.004, rtol=1e-12, atol=0)
    assert times[-1] - times[-2] == pytest.approx(0.000114, abs=1e-12)
    _, slow = frame_times(0.0, 40.0, fps=25)
    assert slow == pytest.approx(0.1)             # a long run is sped up 10x


# -- geometry --------------------------------------------------------------------------
def test_joint_positions_follow_the_package_convention(strike):
    # same shoulder, elbow and hand as the CasADi kinematics (catches a sign or cos/sin swap)
    xy = joint_positions(strike.q, strike.chain.lengths)
    assert np.allclose(xy, strike.kin["joints"], rtol=0, atol=1e-12)


def test_layout_is_equal_aspect_and_holds_every_point(strike):
    lay = layout_of(strike)
    left, top, right, bottom = lay.box
    sx = (right - left) / (lay.xlim[1] - lay.xlim[0])
    sy = (bottom - top) / (lay.ylim[1] - lay.ylim[0])
    assert sx == pytest.approx(sy, rel=1e-12)  # metres scaled the same along x and y
    px = lay.to_pixels(joint_positions(strike.q, strike.chain.lengths))
    assert np.all((px[..., 0] > left) & (px[..., 0] < right))
    assert np.all((px[..., 1] > top) & (px[..., 1] < bottom))
    # y up in metres is up on screen (smaller row)
    assert lay.to_pixels([0.0, 1.0])[1] < lay.to_pixels([0.0, 0.0])[1]


def test_hand_marker_of_last_frame_is_at_the_final_hand_position(gif, strike):
    _, path = gif
    lay = layout_of(strike)
    last = frames(path)[-1][0]
    red = mask(last, HAND_COLOUR, lay.box)
    assert red.sum() >= 10  # the marker is ~6 pt across
    expected = lay.to_pixels(strike.kin["hand"][-1]) - 0.5  # pixel k spans [k, k + 1)
    # 1.5 px: the marker is a symmetric disc; antialiased edge pixels and the palette move
    # its centroid by well under a pixel, while an index or sign error moves it by tens
    assert np.linalg.norm(centroid(red) - expected) < 1.5
    first = frames(path)[0][0]
    start = lay.to_pixels(strike.kin["hand"][0]) - 0.5
    assert np.linalg.norm(centroid(mask(first, HAND_COLOUR, lay.box)) - start) < 1.5


def test_first_and_last_frames_differ(gif):
    fr = frames(gif[1])
    changed = np.linalg.norm(fr[0][0] - fr[-1][0], axis=-1) > COLOUR_TOL
    assert changed.sum() > 500  # the arm, the trail and the speed trace all moved


def test_trail_grows_and_can_be_switched_off(gif, strike, tmp_path):
    lay = layout_of(strike)
    fr = frames(gif[1])
    counts = [mask(rgb, TRAIL_COLOUR, lay.box).sum() for rgb, _ in fr]
    assert counts[0] < 10  # nothing travelled yet (at most the end under the marker)
    assert counts[5] > counts[0] + 20 and counts[-1] > counts[5] + 20
    path = animate(strike, tmp_path / "notrail.gif", fps=10, duration=0.2, size=SIZE, trail=False,
                   progress=False)[0]
    assert mask(frames(path)[-1][0], TRAIL_COLOUR, lay.box).sum() < 5


# -- sources ---------------------------------------------------------------------------
def write_result_dir(root, chain, trajs):
    (root / "trajectories").mkdir(parents=True)
    (root / "interaction").mkdir()
    for name, tr in trajs.items():
        df = tr.to_dataframe()
        df.to_csv(root / "trajectories" / f"{name}.csv", index=False)
        df[["t"]].assign(alpha_ddot_total=0.0).to_csv(root / "interaction" / f"{name}.csv", index=False)
    pd.DataFrame({"scenario": list(trajs), "cm_speed_final": 1.0}).to_csv(root / "scenarios.csv",
                                                                          index=False)
    (root / "summary.json").write_text(json.dumps({"study": "x", "parameters": chain.to_dict()}))


def test_result_directory_gives_one_file_per_trajectory(tmp_path):
    arm = paper_arm()
    t = np.linspace(0.0, 0.2, 21)
    trajs = {"free": simulate(arm, t, [30.0, 0.0], [np.pi / 4, 0.0], convention="segment"),
             "pushed": simulate(arm, t, [30.0, 10.0], [np.pi / 4, 0.0])}
    res = tmp_path / "result"
    write_result_dir(res, arm, trajs)
    out = animate(res, tmp_path / "anim", fps=10, duration=0.3, size=SIZE, progress=False)
    assert out == [tmp_path / "anim" / "free.gif", tmp_path / "anim" / "pushed.gif"]
    assert sorted(p.name for p in (tmp_path / "anim").iterdir()) == ["free.gif", "pushed.gif"]
    # default: beside the source; select picks by name
    out = animate(res, select="push*", fps=10, duration=0.2, size=SIZE, progress=False)
    assert out == [res / "animations" / "pushed.gif"]
    # a single CSV: default beside it
    csv = res / "trajectories" / "free.csv"
    assert animate(csv, fps=10, duration=0.2, size=SIZE, progress=False) == [csv.with_suffix(".gif")]
    assert not [p for p in res.rglob("*.part")]  # no temporary file left


def test_three_segments_with_a_ball_from_study_metadata(tmp_path):
    base = de_leva_arm(segments=3)
    ball = PointMass(segment=1, distance=0.12, mass=0.145, name="ball")  # mid-forearm: visible
    arm = Chain(base.segments, g=base.g, point_masses=(ball,))
    tr = simulate(arm, np.linspace(0.0, 0.15, 31), [20.0, 5.0, 1.0], [np.pi / 2, 0.5, 0.2])
    res = tmp_path / "hs"
    (res / "trajectories").mkdir(parents=True)
    tr.to_dataframe().to_csv(res / "trajectories" / "male_3seg_ball_free_whip.csv", index=False)
    other = paper_arm().to_dict()  # a different arm under a name that is not this file's prefix
    (res / "summary.json").write_text(json.dumps(
        {"arms": {"male_3seg": {"chain": other}, "male_3seg_ball": {"chain": arm.to_dict()}}}))
    s = load_strike(res / "trajectories" / "male_3seg_ball_free_whip.csv")
    assert s.n == 3 and np.array_equal(s.lengths, arm.lengths)
    assert s.points == (("ball", 1, 0.12),)
    path = animate(res, tmp_path / "out", fps=10, duration=0.2, size=SIZE, progress=False)[0]
    ball_xy = joint_positions(tr.q, arm.lengths)[:, 1] + 0.12 * np.stack(
        [-np.cos(tr.q[:, 1]), np.sin(tr.q[:, 1])], axis=-1)
    lay = layout_of(tr, points=[ball_xy])
    green = mask(frames(path)[-1][0], POINT_COLOUR, lay.box)
    assert green.sum() >= 10
    assert np.linalg.norm(centroid(green) - (lay.to_pixels(ball_xy[-1]) - 0.5)) < 1.5


def test_chain_from_ocp_run_summary(tmp_path):
    """`ocp run` records each strike's problem under summary.json's "results": the arm is read
    from there (a 3-segment arm with a ball, which a fit from hand_speed could not recover),
    not from another strike's entry."""
    base = de_leva_arm(segments=3)
    ball = PointMass(segment=2, distance=0.05, mass=0.145, name="ball")
    arm = Chain(base.segments, g=base.g, point_masses=(ball,))
    tr = simulate(arm, np.linspace(0.0, 0.1, 21), [20.0, 5.0, 1.0], [np.pi / 2, 0.5, 0.2])
    res = tmp_path / "run"
    (res / "trajectories").mkdir(parents=True)
    tr.to_dataframe().to_csv(res / "trajectories" / "throw.csv", index=False)
    (res / "summary.json").write_text(json.dumps({"results": {
        "other": {"problem": {"chain": paper_arm().to_dict()}},
        "throw": {"problem": {"chain": arm.to_dict()}}}}))
    s = load_strike(res / "trajectories" / "throw.csv")
    assert s.n == 3 and np.array_equal(s.lengths, arm.lengths)
    assert s.points == (("ball", 2, 0.05),)


def test_lengths_fitted_from_hand_speed_without_metadata(tmp_path, strike):
    csv = tmp_path / "alone.csv"
    strike.to_dataframe().to_csv(csv, index=False)
    s = load_strike(csv)
    # 1e-9: the CSV holds full-precision floats, so the least-squares fit is exact to
    # round-off; the fit's own acceptance threshold is 1e-6 of the peak speed
    assert np.allclose(s.lengths, [1.0, 1.0], rtol=1e-9, atol=0)
    assert s.chain_source == "fitted from hand_speed"
    three = simulate(de_leva_arm(segments=3), np.linspace(0, 0.15, 31), [20.0, 5.0, 1.0],
                     [np.pi / 2, 0.5, 0.2])
    L = fit_lengths(three.q, three.qd, three.hand_speed)
    assert np.allclose(L, de_leva_arm(segments=3).lengths, rtol=1e-9, atol=0)


def test_aligned_motion_cannot_be_fitted():
    t = np.linspace(0.0, 1.0, 50)
    q = np.column_stack([t, t])  # segments always aligned: only L1 + L2 is visible
    qd = np.ones_like(q)
    with pytest.raises(ValueError, match="cannot tell the segment lengths apart"):
        fit_lengths(q, qd, 2.0 * np.ones_like(t))


# -- errors ----------------------------------------------------------------------------
def test_csv_without_the_needed_columns(tmp_path):
    csv = tmp_path / "bad.csv"
    pd.DataFrame({"t": [0.0, 0.1], "x": [1.0, 2.0]}).to_csv(csv, index=False)
    with pytest.raises(ValueError, match=r"missing angles alpha, beta or q1\.\.qn, hand_speed or the "
                                         r"\*_dot columns.*needs a time column 't'"):
        animate(csv, tmp_path / "a.gif", progress=False)
    pd.DataFrame({"alpha": [0.0, 0.1], "beta": [1.0, 2.0], "hand_speed": [0, 1]}).to_csv(csv, index=False)
    with pytest.raises(ValueError, match="missing t;"):
        animate(csv, tmp_path / "a.gif", progress=False)


def test_directory_without_trajectories(tmp_path):
    pd.DataFrame({"t": [0.0], "alpha_ddot_total": [0.0]}).to_csv(tmp_path / "interaction.csv", index=False)
    with pytest.raises(ValueError, match="no trajectory CSV in this directory"):
        animate(tmp_path, progress=False)
    with pytest.raises(FileNotFoundError, match="no such trajectory CSV or result directory"):
        animate(tmp_path / "nothere", progress=False)


def test_unknown_format_and_bad_options(strike, tmp_path):
    with pytest.raises(ValueError, match=r"fmt: unknown format 'avi'; allowed: 'gif'"):
        animate(strike, tmp_path, fmt="avi", progress=False)
    with pytest.raises(ValueError, match=r"out: unknown format '\.png'"):
        animate(strike, tmp_path / "a.png", progress=False)
    with pytest.raises(ValueError, match=r"does not match fmt='gif'"):
        animate(strike, tmp_path / "a.mp4", fmt="gif", progress=False)
    with pytest.raises(ValueError, match=r"fps: must be finite with 0 < fps <= 50"):
        animate(strike, tmp_path / "a.gif", fps=60, progress=False)
    with pytest.raises(ValueError, match=r"duration: must be finite with duration > 0"):
        animate(strike, tmp_path / "a.gif", duration=-1, progress=False)
    with pytest.raises(ValueError, match="out: required when source is a Trajectory"):
        animate(strike, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_metadata_of_another_arm_is_refused(tmp_path, strike):
    csv = tmp_path / "free.csv"
    strike.to_dataframe().to_csv(csv, index=False)
    longer = Chain.from_arrays([1.0, 1.001], [0.5, 0.5], [0.02, 0.02])  # 1 mm off
    (tmp_path / "summary.json").write_text(json.dumps({"parameters": longer.to_dict()}))
    with pytest.raises(ValueError, match="does not reproduce the CSV's hand_speed column"):
        load_strike(csv)
    assert np.array_equal(load_strike(csv, chain=paper_arm()).lengths, [1.0, 1.0])


# -- MP4 through ffmpeg ----------------------------------------------------------------
def fake_ffmpeg(folder, fail=False):
    """An 'ffmpeg' that stores its arguments and copies the raw frames to the output file."""
    folder.mkdir()
    script = folder / "ffmpeg"
    body = ("import sys, json\n"
            "args = sys.argv[1:]\n"
            f"open({str(folder / 'args.json')!r}, 'w').write(json.dumps(args))\n"
            "data = sys.stdin.buffer.read()\n")
    body += ("sys.stderr.write('Unknown encoder libx264\\n'); sys.exit(1)\n" if fail else
             "open(args[-1], 'wb').write(data)\n")
    script.write_text(f"#!{sys.executable}\n{body}")
    script.chmod(0o755)
    return folder


def test_mp4_without_ffmpeg_says_so(strike, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    with pytest.raises(RuntimeError, match="ffmpeg is not installed.*fmt='gif'"):
        animate(strike, tmp_path / "a.mp4", progress=False)
    assert not (tmp_path / "a.mp4").exists()
    out = animate(strike, tmp_path / "a.gif", fmt="auto", fps=10, duration=0.2, size=SIZE)
    assert out == [tmp_path / "a.gif"]  # MP4 skipped, GIF written
    assert "ffmpeg not found on the PATH: MP4 skipped, GIF only" in capsys.readouterr().err


def test_mp4_pipes_every_frame_to_ffmpeg(strike, tmp_path, monkeypatch):
    bin_dir = fake_ffmpeg(tmp_path / "bin")
    monkeypatch.setenv("PATH", str(bin_dir) + os.pathsep + os.environ["PATH"])
    out = animate(strike, tmp_path / "a.mp4", fps=30, duration=0.2, size=SIZE, progress=False)
    assert out == [tmp_path / "a.mp4"]
    args = json.loads((bin_dir / "args.json").read_text())
    assert args[args.index("-s") + 1] == f"{SIZE[0]}x{SIZE[1]}" and args[args.index("-r") + 1] == "30"
    # 0.2 s at 30 fps (MP4 keeps the rate exactly): 7 frames of 320 x 180 RGB bytes
    assert (tmp_path / "a.mp4").stat().st_size == 7 * SIZE[0] * SIZE[1] * 3
    both = animate(strike, tmp_path / "b.gif", fmt="auto", fps=10, duration=0.2, size=SIZE,
                   progress=False)
    assert both == [tmp_path / "b.gif", tmp_path / "b.mp4"]


def test_failing_ffmpeg_leaves_no_file(strike, tmp_path, monkeypatch):
    bin_dir = fake_ffmpeg(tmp_path / "bin", fail=True)
    monkeypatch.setenv("PATH", str(bin_dir))
    with pytest.raises(RuntimeError, match="ffmpeg failed writing .*Unknown encoder libx264"):
        animate(strike, tmp_path / "out" / "a.mp4", fps=10, duration=0.2, size=SIZE, progress=False)
    assert list((tmp_path / "out").iterdir()) == []


def test_a_run_directory_animates_the_resimulations_only_and_lists_once(tmp_path, capsys):
    """`ocp run` writes each strike twice, collocation/<name>.csv and its CVODES
    re-simulation trajectories/<name>.csv: only the latter is animated (one file per strike,
    named after it); the collocation one only when selected by path. The command line lists
    each file once: on standard error as it is written, or only on standard output with
    --quiet."""
    from ocp.run.cli import main

    arm = paper_arm()
    t = np.linspace(0.0, 0.2, 21)
    res = tmp_path / "run"
    write_result_dir(res, arm, {"strike": simulate(arm, t, [30.0, 5.0], [np.pi / 4, 0.0])})
    (res / "collocation").mkdir()
    (res / "trajectories" / "strike.csv").replace(res / "collocation" / "strike.csv")
    write_result_dir(tmp_path / "tmp", arm, {"strike": simulate(arm, t, [30.0, 5.0], [np.pi / 4, 0.0])})
    (tmp_path / "tmp" / "trajectories" / "strike.csv").replace(res / "trajectories" / "strike.csv")
    out = animate(res, tmp_path / "a", fps=10, duration=0.2, size=SIZE, progress=False)
    assert out == [tmp_path / "a" / "strike.gif"]
    out = animate(res, tmp_path / "b", fps=10, duration=0.2, size=SIZE, progress=False,
                  select="collocation/*")
    assert out == [tmp_path / "b" / "strike.gif"]
    args = ["animate", str(res), "--out", str(tmp_path / "c"), "--fps", "10", "--duration", "0.2"]
    assert main(args) == 0
    cap = capsys.readouterr()
    listed = (cap.out + cap.err).count("strike.gif")
    assert listed == 1 and "collocation" not in cap.out + cap.err, cap
    assert main(args + ["--quiet"]) == 0
    cap = capsys.readouterr()
    assert cap.out.split() == [str(tmp_path / "c" / "strike.gif")]
