"""The command line and the PNG writer."""

import struct
import zlib

import numpy as np
import pytest
import rrm
from conftest import make
from rrm.cli import main, parser
from rrm.png import write_png


def test_png_round_trip(tmp_path, rng):
    img = rng.integers(0, 256, (7, 5, 4), dtype=np.uint8)
    data = write_png(tmp_path / "a.png", img).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = struct.unpack(">II", data[16:24])
    assert (w, h) == (5, 7)
    idat = data.index(b"IDAT")
    (n,) = struct.unpack(">I", data[idat - 4 : idat])
    raw = np.frombuffer(zlib.decompress(data[idat + 4 : idat + 4 + n]), np.uint8)
    assert np.array_equal(raw.reshape(7, 21)[:, 1:].reshape(7, 5, 4), img)


def test_bench_prints_the_table(capsys):
    assert main(["bench", "--size", "96x64", "--depth", "0,3", "--grid", "2x1"]) == 0
    out = capsys.readouterr().out
    assert "adapter:" in out and "efficiency" in out
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    assert [r[0] for r in rows] == ["0", "3"]
    for r in rows:
        speedup, ideal = float(r[3].rstrip("x")), float(r[4].rstrip("x"))
        assert ideal > 1.0 and speedup > 0


def test_bench_degraded_prints_the_baseline_against_full_refresh(capsys):
    assert (
        main(["bench", "--size", "96x64", "--depth", "0", "--grid", "1x1", "--mode", "degraded"])
        == 0
    )
    out = capsys.readouterr().out
    assert "degraded N=12" in out and "degraded ms" in out
    (row,) = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    # depth, full ms, degraded ms, speedup, ideal, efficiency, cpu ms, paper, upsample ms,
    # efficiency with the upsample charged to the frame.
    assert len(row) == 10
    # The baseline traces one ray per 3x4 cell outside the fovea, as RRM does per group; the
    # paper has no figure for it.
    assert float(row[4].rstrip("x")) > 1.0 and row[7] == "-"
    # The upsample ran and was timed on its own; charging it to every frame can only lower the
    # efficiency (printed to two decimals, hence the equality).
    assert float(row[8]) > 0 and float(row[9]) <= float(row[5])


def test_demo_writes_images_and_resolves(tmp_path, capsys):
    assert (
        main(["demo", "--out", str(tmp_path), "--size", "128x72", "--frames", "24", "--no-bench"])
        == 0
    )
    for name in ["rrm_moving", "full_moving", "rrm_moving_fovea", "rrm_still", "full_still"]:
        assert (tmp_path / f"{name}.png").stat().st_size > 100
    assert "RRM == full render: True" in capsys.readouterr().out


def test_cli_reports_bad_arguments(capsys):
    assert main(["bench", "--size", "0x10", "--grid", "1x1"]) == 2
    assert "width" in capsys.readouterr().err


def test_bench_measures_any_preset_but_full(capsys):
    assert (
        main(["bench", "--size", "64x48", "--depth", "0", "--grid", "1x1", "--mode", "adaptive"])
        == 0
    )
    out = capsys.readouterr().out
    assert "adaptive N=12" in out and "adaptive ms" in out
    with pytest.raises(SystemExit):
        parser().parse_args(["bench", "--mode", "full"])


def test_every_subcommand_parses_its_defaults():
    p = parser()
    a = p.parse_args(["bench"])
    assert (a.size, a.group, a.order, a.fovea_deg, a.depth) == (
        rrm._core.DEFAULT_SIZE,
        rrm._core.SCHEDULE_DEFAULTS["group"],
        rrm._core.SCHEDULE_DEFAULTS["order"],
        rrm._core.SCHEDULE_DEFAULTS["fovea_deg"],
        None,
    )
    for argv in (["demo"], ["bench-mesh"], ["bench-physics"], ["eval"], ["adapters"], ["view"]):
        assert p.parse_args(argv).cmd == argv[0]
    assert p.parse_args(["gaze", "send", "--port", "5"]).gaze_cmd == "send"
    assert p.parse_args(["gaze", "bench"]).gaze_cmd == "bench"


def test_bad_depth_lists_are_the_commands_errors(capsys):
    assert main(["bench", "--depth", "0,x", "--grid", "1x1"]) == 2
    assert "invalid literal" in capsys.readouterr().err


def test_the_fovea_outline_is_drawn_on_the_traced_rectangle():
    from rrm.demo import outline_fovea

    r = make(0, fovea_deg=3.0)
    r.set_gaze(40.0, 30.0)
    img = r.step()
    x0, y0, x1, y1 = r.stats()["fovea"]
    out = outline_fovea(img, r, color=(1, 2, 3, 4))
    mark = (out != img).any(axis=-1) | (out == (1, 2, 3, 4)).all(axis=-1)
    ring = np.zeros(img.shape[:2], bool)
    ring[y0:y1, x0:x1] = True
    ring[y0 + 2 : y1 - 2, x0 + 2 : x1 - 2] = False
    assert np.array_equal(mark, ring), "two pixels thick on the rectangle's own border"
    r.configure(fovea_deg=0.0)
    img = r.step()
    assert np.array_equal(outline_fovea(img, r), img), "no fovea, no outline"
