"""Recorded gaze files of real trackers: an EyeLink ASC file, Pupil Player's exports and a Tobii
Pro Lab export, each written here from a synthetic trace in the tracker's own format (blinks,
lost samples and low confidence included), read back by load_trace and replayed by
ReplaySource, and used by `rrm eval --gaze FILE`; the tracker's own events and an ASC file's
recording blocks through load_recording. The parsers' line-level cases are in rrm-core
(gaze/recorded/)."""

from pathlib import Path

import numpy as np
import pytest
import rrm
import rrm.gaze
from gaze_helpers import wait_until

G = rrm.gaze
SCREEN = (1920, 1080)


def source_trace(seconds: float = 2.0):
    """Seeded fixations, saccades and blinks at 1000 Hz on a 1920 x 1080 screen."""
    return G.synthetic_trace(seconds, 1000.0, width=SCREEN[0], height=SCREEN[1], seed=5,
                             blinks_per_min=40.0)  # fmt: skip


def write_asc(path: Path, tr) -> np.ndarray:
    """Two eyes, the right 2 px right of the left; invalid samples as EyeLink writes them ('.'
    and a zero pupil), each invalid run wrapped in SBLINK/EBLINK; and, inside a valid stretch,
    one sample with the left eye lost (the right eye's position stands). Returns the validity
    the file means."""
    t_ms = tr["t_us"] // 1000
    lines = [
        "** CONVERTED FROM test.edf using edfapi 4.2",
        "** DATE: Tue Dec 22 07:00:00 2026",
        f"MSG\t{t_ms[0]} DISPLAY_COORDS 0 0 {SCREEN[0] - 1} {SCREEN[1] - 1}",
        f"START\t{t_ms[0]} \tLEFT\tRIGHT\tSAMPLES\tEVENTS",
        "PRESCALER\t1",
        "SAMPLES\tGAZE\tLEFT\tRIGHT\tRATE\t1000.00\tTRACKING\tCR\tFILTER\t2",
    ]
    valid = tr["valid"].copy()
    lost_left = int(np.flatnonzero(valid)[10])
    in_blink = False
    for i, (t, x, y, v) in enumerate(zip(t_ms, tr["x"], tr["y"], valid, strict=True)):
        if not v and not in_blink:
            lines.append(f"SBLINK R {t}")
            start, in_blink = t, True
        if v and in_blink:
            lines.append(f"EBLINK R {start} {t - 1} {t - start}")
            in_blink = False
        if not v:
            lines.append(f"{t}\t   .\t   .\t    0.0\t   .\t   .\t    0.0\t.....")
        elif i == lost_left:
            lines.append(f"{t}\t   .\t   .\t    0.0\t{x + 1:8.1f}\t{y:8.1f}\t  900.0\t.....")
        else:
            lines.append(
                f"{t}\t{x - 1:8.1f}\t{y:8.1f}\t  900.0\t{x + 1:8.1f}\t{y:8.1f}\t  900.0\t....."
            )
        if i % 500 == 0:
            lines.append(f"MSG\t{t} TRIAL_VAR index {i}")
    lines.append(f"END\t{t_ms[-1] + 1} \tSAMPLES\tEVENTS\tRES\t 38.0\t 38.0")
    path.write_text("\n".join(lines) + "\n")
    return valid


def write_pupil(path: Path, tr, surface: bool) -> np.ndarray:
    """Pupil Player's export: seconds of Pupil time, positions normalised with the origin
    bottom-left; invalid samples at confidence 0.1, every 7th valid one at 0.5 (below the 0.6
    threshold); on a surface, every 11th valid one off it. The file lists the two eyes' merged
    stream, which can interleave: two rows are swapped. Returns the validity the file means."""
    conf = np.where(tr["valid"], 0.95, 0.1)
    good = np.flatnonzero(tr["valid"])
    conf[good[::7]] = 0.5
    on = np.ones(len(conf), bool)
    if surface:
        on[good[3::11]] = False
    t_s = 1000.0 + tr["t_us"] / 1e6
    nx, ny = tr["x"] / SCREEN[0], 1.0 - tr["y"] / SCREEN[1]
    order = np.arange(len(conf))
    order[[100, 101]] = order[[101, 100]]
    if surface:
        rows = ["world_timestamp,world_index,gaze_timestamp,x_norm,y_norm,x_scaled,y_scaled,"
                "on_surf,confidence"]  # fmt: skip
        rows += [f"{t_s[i]:.6f},{i // 33},{t_s[i]:.6f},{nx[i]:.7f},{ny[i]:.7f},0,0,{on[i]},"
                 f"{conf[i]}" for i in order]  # fmt: skip
    else:
        rows = ["gaze_timestamp,world_index,confidence,norm_pos_x,norm_pos_y,base_data,"
                "gaze_point_3d_x"]  # fmt: skip
        rows += [f"{t_s[i]:.6f},{i // 33},{conf[i]},{nx[i]:.7f},{ny[i]:.7f},{t_s[i]:.6f}-0 "
                 f"{t_s[i]:.6f}-1,1.0" for i in order]  # fmt: skip
    path.write_text("\n".join(rows) + "\n")
    return tr["valid"] & (conf >= G.MIN_CONFIDENCE) & on


def write_tobii(path: Path, tr) -> np.ndarray:
    """Tobii Pro Lab's data export: microseconds, display pixels to 0.1 with a decimal comma
    (Pro Lab's locale setting), validity per eye; invalid samples with no gaze point, every 9th
    valid one seen by the right eye alone (still valid); an event row (no sensor) every 500
    samples and a mouse row after it, neither of them gaze. Returns the validity the file means."""
    rows = ["Recording timestamp [μs]\tSensor\tRecording resolution width\t"
            "Recording resolution height\tGaze point X [DACS px]\tGaze point Y [DACS px]\t"
            "Validity left\tValidity right\tEvent"]  # fmt: skip
    good = set(np.flatnonzero(tr["valid"])[::9].tolist())
    w, h = SCREEN
    for i, (t, x, y, v) in enumerate(zip(tr["t_us"], tr["x"], tr["y"], tr["valid"], strict=True)):
        if i % 500 == 0:
            rows.append(f"{t}\t\t{w}\t{h}\t\t\t\t\tImageStimulusStart")
            rows.append(f"{t}\tMouse\t{w}\t{h}\t\t\t\t\t")
        if not v:
            rows.append(f"{t}\tEye Tracker\t{w}\t{h}\t\t\tInvalid\tInvalid\t")
            continue
        left = "Invalid" if i in good else "Valid"
        px, py = f"{x:.1f}".replace(".", ","), f"{y:.1f}".replace(".", ",")
        rows.append(f"{t}\tEye Tracker\t{w}\t{h}\t{px}\t{py}\t{left}\tValid\t")
    path.write_text("\n".join(rows) + "\n", encoding="utf-8")
    return tr["valid"].copy()


FORMATS = {
    "eyelink": ("recording.asc", lambda p, tr: write_asc(p, tr)),
    "pupil": ("gaze_positions.csv", lambda p, tr: write_pupil(p, tr, surface=False)),
    "pupil-surface": (
        "gaze_positions_on_surface_Screen.csv",
        lambda p, tr: write_pupil(p, tr, surface=True),
    ),
    "tobii": ("export.tsv", lambda p, tr: write_tobii(p, tr)),
}


@pytest.mark.parametrize("fmt", list(FORMATS))
def test_each_format_reads_back_the_trace_it_was_written_from(tmp_path, fmt):
    tr = source_trace()
    name, write = FORMATS[fmt]
    path = tmp_path / name
    expect_valid = write(path, tr)
    got, info = G.load_recording(path)  # detected
    assert info["format"] == fmt
    named = G.load_trace(path, format=fmt)
    for k in ("t_us", "x", "y", "valid"):
        assert np.array_equal(named[k], got[k], equal_nan=k in ("x", "y")), k
    assert np.array_equal(got["valid"], expect_valid)
    assert 0 < (~expect_valid).sum() < len(expect_valid) // 2, "the file tests invalid samples"
    v = got["valid"]
    if fmt == "eyelink":
        # Whole milliseconds from the tracker's clock; pixels printed to 0.1 (0.05 rounding)
        # and the eyes' 2 px apart averaged back (one eye alone where the other is lost: 1 px).
        assert np.array_equal(got["t_us"], tr["t_us"] // 1000 * 1000)
        assert not info["normalised"] and info["screen_px"] == SCREEN
        err = np.abs(got["x"][v] - tr["x"][v])
        assert err.max() <= 1.0 + 0.05 and np.median(err) <= 0.05
        assert np.abs(got["y"][v] - tr["y"][v]).max() <= 0.05 + 1e-9
    elif fmt == "tobii":
        # Microseconds as they are; display pixels printed to 0.1 (0.05 rounding).
        assert np.array_equal(got["t_us"], tr["t_us"])
        assert not info["normalised"] and info["screen_px"] == SCREEN
        # Each of the 4 event rows and its mouse row are no samples, and are counted.
        assert info["skipped"]["count"] == 2 * 4 and info["events"] is None
        np.testing.assert_allclose(got["x"][v], tr["x"][v], atol=0.05 + 1e-9)
        np.testing.assert_allclose(got["y"][v], tr["y"][v], atol=0.05 + 1e-9)
    else:
        # Microseconds printed to 6 decimals of a second; positions to 7 decimals of the
        # screen (1920 px: 2e-4 px), sorted back into time order.
        assert np.array_equal(got["t_us"], 1_000_000_000 + tr["t_us"])
        assert info["normalised"] and info["screen_px"] is None
        np.testing.assert_allclose(got["x"][v] * SCREEN[0], tr["x"][v], atol=2e-4)
        np.testing.assert_allclose(got["y"][v] * SCREEN[1], tr["y"][v], atol=2e-4)


@pytest.mark.parametrize("fmt", list(FORMATS))
def test_replay_plays_each_format_through_the_feed(tmp_path, fmt):
    tr = source_trace(1.0)
    name, write = FORMATS[fmt]
    path = tmp_path / name
    expect_valid = write(path, tr)
    m = G.Mapping(tracker_size=SCREEN, render_size=(960, 540))
    src = G.ReplaySource(path, speed=20.0, mapping=m)
    assert (src.format, src.samples) == (fmt, len(tr["t_us"]))
    wait_until(lambda: src.done, "the replay's end", 60)
    st = src.stats()
    assert st["accepted"] == src.samples and st["invalid"] == int((~expect_valid).sum())
    # The newest valid sample, mapped to the half-size render (normalised ones by the tracker
    # screen's size): half its screen pixels, to the files' rounding (0.05 px, eye offset 1 px).
    i = np.flatnonzero(expect_valid)[-1]
    last = src.latest()
    assert abs(last.raw_x - tr["x"][i] / 2) <= 0.55 and abs(last.raw_y - tr["y"][i] / 2) <= 0.03
    src.close()


def test_bad_formats_and_files_are_named(tmp_path):
    with pytest.raises(ValueError, match="unknown gaze file format 'edf'; choose from csv, eye"):
        G.load_trace(tmp_path / "x.csv", format="edf")
    p = tmp_path / "rec.csv"
    p.write_text("t_ms,x,y\n0,1,2\n")
    with pytest.raises(ValueError, match="needs a column 'gaze_timestamp'"):
        G.load_trace(p, format="pupil")
    with pytest.raises(ValueError, match="min_confidence"):
        G.ReplaySource(p, min_confidence=1.5)
    asc = tmp_path / "r.asc"
    asc.write_text("MSG 1 hello\nEFIX L 1 2 3\n")
    with pytest.raises(ValueError, match=r"r\.asc: no gaze samples in this eyelink file"):
        G.ReplaySource(asc)
    assert set(G.TRACE_FORMATS) == {"csv", *FORMATS}


def test_an_asc_files_blinks_come_back_as_its_events(tmp_path):
    tr = source_trace()
    path = tmp_path / "recording.asc"
    valid = write_asc(path, tr)
    got, info = G.load_recording(path)
    ev = info["events"]
    assert set(ev) == {"kind", "eye", "start_us", "end_us", "block"}
    assert ev["start_us"].dtype == np.int64 and ev["end_us"].dtype == np.int64
    # The writer's invalid runs, each an SBLINK/EBLINK pair (a run still open at the end has
    # no EBLINK: no event, its samples invalid all the same).
    t = got["t_us"]
    edges = np.flatnonzero(np.diff(np.r_[1, valid.astype(np.int8), 1]))
    runs = [(t[a], t[b - 1]) for a, b in zip(edges[::2], edges[1::2], strict=True)]
    if not valid[-1]:
        runs = runs[:-1]
    assert len(runs) >= 2, "the trace has blinks"
    assert list(zip(ev["start_us"], ev["end_us"], strict=True)) == runs
    assert list(ev["kind"]) == ["blink"] * len(runs) and list(ev["eye"]) == ["right"] * len(runs)
    assert not ev["block"].any() and info["blocks"] == 1 and info["skipped"]["count"] == 0


ASC_TWO_BLOCKS = """** CONVERTED FROM two.edf using edfapi 4.2
MSG\t900 DISPLAY_COORDS = 0 0 1279 1023
MSG\t900 !CAL Corner correction:
  4.9577e-05, -1.1113e-05
 -2.9447e-05, -4.0225e-05
START\t1000 \tLEFT\tSAMPLES\tEVENTS
PRESCALER\t1
SAMPLES\tGAZE\tLEFT\tVEL\tRES\tRATE\t1000.00\tTRACKING\tCR\tFILTER\t2
SFIX L   1000
1000\t 100.0\t 200.0\t 900.0\t  1.5\t -2.0\t 38.1\t 38.2\t...
1001\t 101.0\t 201.0\t 900.0\t  1.5\t -2.0\t 38.1\t 38.2\t...
MSG\t1002 -8 TRIAL_VAR rt 250
1002\t 102.0\t 202.0\t 900.0\t  1.5\t -2.0\t 38.1\t 38.2\t.C.
EFIX L   1000\t1002\t3\t 101.0\t 201.0\t 900
END\t1003 \tSAMPLES\tEVENTS\tRES\t 38.1\t 38.2
START\t5000 \tLEFT\tRIGHT\tSAMPLES\tEVENTS
SAMPLES\tGAZE\tLEFT\tRIGHT\tRATE\t500.00\tTRACKING\tCR\tFILTER\t2
5000\t 300.0\t 400.0\t 900.0\t 310.0\t 400.0\t 900.0\t.....
SSACC R  5002
5002\t   .\t   .\t    0.0\t 330.0\t 420.0\t 900.0\tC.R..
5004\t 340.0\t 440.0\t 900.0\t 350.0\t 440.0\t 900.0\t.....
ESACC R  5002\t5004\t4\t 330.0\t 420.0\t 350.0\t 440.0\t 1.20\t  95
END\t5006 \tSAMPLES\tEVENTS\tRES\t 38.1\t 38.2
"""


def test_asc_blocks_one_by_index_or_all_with_their_events(tmp_path):
    path = tmp_path / "two.asc"
    path.write_text(ASC_TWO_BLOCKS)
    got, info = G.load_recording(path)
    assert info["blocks"] == 2 and info["screen_px"] == (1280, 1024)
    # Three and three sample lines, and between the blocks one invalid sample at the first
    # one's END; the calibration report's rows before the first block are no samples.
    assert list(got["t_us"]) == [1_000_000, 1_001_000, 1_002_000, 1_003_000, 5_000_000,
                                 5_002_000, 5_004_000]  # fmt: skip
    assert list(got["valid"]) == [True, True, True, False, True, True, True]
    assert got["x"][5] == 330.0 and got["x"][4] == 305.0
    ev = info["events"]
    assert list(ev["kind"]) == ["fixation", "saccade"] and list(ev["eye"]) == ["left", "right"]
    assert list(ev["start_us"]) == [1_000_000, 5_002_000]
    assert list(ev["end_us"]) == [1_002_000, 5_004_000] and list(ev["block"]) == [0, 1]
    second, info2 = G.load_recording(path, block=1)
    assert list(second["t_us"]) == list(got["t_us"][4:])
    assert list(info2["events"]["kind"]) == ["saccade"]
    assert np.array_equal(G.load_trace(path, block=0)["x"], [100.0, 101.0, 102.0])
    with pytest.raises(ValueError, match="block 2 asked for, but the file has 2 recording"):
        G.load_recording(path, block=2)
    with pytest.raises(ValueError, match="block must be"):
        G.load_recording(path, block=-1)
    with pytest.raises(ValueError, match="can be chosen in an eyelink file, not a csv one"):
        csv = tmp_path / "t.csv"
        csv.write_text("t_ms,x,y\n0,1,2\n")
        G.load_recording(csv, block=0)


def test_asc_href_data_and_malformed_lines_are_refused_naming_the_line(tmp_path):
    path = tmp_path / "href.asc"
    path.write_text(ASC_TWO_BLOCKS.replace("SAMPLES\tGAZE\tLEFT\tVEL", "SAMPLES\tHREF\tLEFT\tVEL"))
    with pytest.raises(ValueError, match=r"href\.asc: line 8: the samples are HREF data"):
        G.load_recording(path)
    path.write_text(ASC_TWO_BLOCKS.replace("1001\t 101.0\t 201.0\t 900.0\t  1.5\t -2.0", "1001"))
    with pytest.raises(
        ValueError, match=r"line 11: a monocular VEL RES sample .* needs 8 .* got 4"
    ):
        G.load_recording(path)


def test_pupil_players_fixations_and_blinks_beside_its_gaze_export(tmp_path):
    tr = source_trace(1.0)
    path = tmp_path / "gaze_positions.csv"
    expect_valid = write_pupil(path, tr, surface=False)
    t0 = 1000.0 + tr["t_us"][0] / 1e6
    (tmp_path / "fixations.csv").write_text(
        "id,start_timestamp,duration,start_frame_index,end_frame_index,norm_pos_x,norm_pos_y,"
        f"dispersion,confidence,method\n0,{t0 + 0.1:.6f},150.0,3,7,0.5,0.5,0.9,0.95,3d gaze\n"
    )
    (tmp_path / "blinks.csv").write_text(
        "id,start_timestamp,duration,end_timestamp,start_frame_index,index,end_frame_index,"
        f"confidence,filter_response,base_data\n1,{t0 + 0.5:.6f},0.02,{t0 + 0.52:.6f},15,16,17,"
        "0.7,0.6,x\n"
    )
    got, info = G.load_recording(path)
    ev = info["events"]
    us = int(round(t0 * 1e6))
    assert list(ev["kind"]) == ["fixation", "blink"] and list(ev["eye"]) == ["both", "both"]
    assert list(ev["start_us"]) == [us + 100_000, us + 500_000]
    assert list(ev["end_us"]) == [us + 250_000, us + 520_000]
    # The blink's 21 samples (1000 Hz, both ends included) are invalid besides the file's own.
    t = got["t_us"]
    blink = (t >= us + 500_000) & (t <= us + 520_000)
    assert blink.sum() == 21
    assert np.array_equal(got["valid"], expect_valid & ~blink)


def test_formats_without_events_say_so(tmp_path):
    tr = source_trace(0.5)
    for fmt in ("pupil", "tobii"):
        name, write = FORMATS[fmt]
        write(tmp_path / name, tr)
        _, info = G.load_recording(tmp_path / name)
        assert info["events"] is None and info["blocks"] == 1, fmt


def test_eval_takes_a_gaze_file_on_the_render(tmp_path):
    # rrm eval --gaze FILE: the ASC's screen pixels scaled to the render, Pupil's fractions of
    # it; both give the frames the same gaze as the trace they were written from.
    from rrm.eval.metrics import Display
    from rrm.eval.sequences import gaze_per_frame, sample_trace

    tr = source_trace()
    display = Display(width_px=480, height_px=270)
    want = sample_trace({**tr, "x": tr["x"] / 4, "y": tr["y"] / 4}, 90)
    for fmt in ("eyelink", "pupil"):
        name, write = FORMATS[fmt]
        write(tmp_path / name, tr)
        got = gaze_per_frame(str(tmp_path / name), 90, display)
        # Frames held at the newest valid sample: where the files' validity agrees with the
        # trace's (not at low-confidence samples), to the ASC's 1 px eye offset / 4.
        close = np.abs(got - want).max(axis=1) <= 0.3
        assert close.mean() > 0.8, (fmt, close.mean())
    with pytest.raises(ValueError, match="no file"):
        gaze_per_frame(str(tmp_path / "missing.asc"), 10, display)
