"""The command line and the PNG writer."""

import struct
import zlib

import numpy as np
from rrm.cli import main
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
