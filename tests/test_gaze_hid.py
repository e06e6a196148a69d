"""HID eye trackers (usage page 0x12): report-descriptor and Tracking Data parsing on byte
fixtures, a source fed with reports, hidapi discovery, and a virtual device through /dev/uhid
where this machine has one."""

import os
import struct
import subprocess
import sys
import types

import pytest
import rrm.gaze
from conftest import NO_HARDWARE
from gaze_helpers import wait_until

G = rrm.gaze

# Written from the HID Usage Tables, "Eye and Head Trackers" page (0x12): an Eye Tracker
# application collection whose Tracking Data report (id 0x10) holds a 64-bit Sensor Timestamp
# in microseconds and the Gaze Point as signed 32-bit X and Y in micrometres, then a 16-bit
# vendor field; and a Tracker Status feature report.
DESCRIPTOR = bytes(
    [
        0x05, 0x12,  # Usage Page (Eye and Head Trackers)
        0x09, 0x01,  # Usage (Eye Tracker)
        0xA1, 0x01,  # Collection (Application)
        0x09, 0x10,  #   Usage (Tracking Data)
        0xA1, 0x02,  #   Collection (Logical)
        0x85, 0x10,  #     Report ID (0x10)
        0x09, 0x20,  #     Usage (Sensor Timestamp)
        0x15, 0x00,  #     Logical Minimum (0)
        0x75, 0x40,  #     Report Size (64)
        0x95, 0x01,  #     Report Count (1)
        0x81, 0x02,  #     Input (Data, Variable, Absolute)
        0x09, 0x24,  #     Usage (Gaze Point)
        0xA1, 0x00,  #     Collection (Physical)
        0x17, 0x00, 0x00, 0x00, 0x80,  # Logical Minimum (-2^31)
        0x27, 0xFF, 0xFF, 0xFF, 0x7F,  # Logical Maximum (2^31 - 1)
        0x75, 0x20,  #       Report Size (32)
        0x95, 0x02,  #       Report Count (2)
        0x09, 0x21,  #       Usage (Position X)
        0x09, 0x22,  #       Usage (Position Y)
        0x81, 0x02,  #       Input (Data, Variable, Absolute)
        0xC0,        #     End Collection
        0x06, 0x00, 0xFF,  # Usage Page (Vendor 0xFF00)
        0x09, 0x01,  #     Usage (1)
        0x75, 0x10, 0x95, 0x01,  # Report Size (16), Report Count (1)
        0x15, 0x00, 0x26, 0xFF, 0x7F,  # Logical Minimum (0), Maximum (32767)
        0x81, 0x02,  #     Input
        0xC0,        #   End Collection
        0x05, 0x12,  #   Usage Page (Eye and Head Trackers)
        0x09, 0x13,  #   Usage (Tracker Status)
        0xA1, 0x02,  #   Collection (Logical)
        0x85, 0x13,  #     Report ID (0x13)
        0x0A, 0x00, 0x03,  # Usage (Sampling Frequency)
        0x75, 0x10, 0x95, 0x01,  # Report Size (16), Report Count (1)
        0xB1, 0x02,  #     Feature (Data, Variable)
        0xC0,        #   End Collection
        0xC0,        # End Collection
    ]
)  # fmt: skip


def report(t_us, x_um, y_um, vendor=0):
    return struct.pack("<BQiiH", 0x10, t_us, x_um, y_um, vendor)


def test_parse_tracking_data():
    d = G.parse_hid_report(DESCRIPTOR, report(123_456_789_012, 265_650, -1_500, 7))
    assert d["report_id"] == 0x10
    assert (d["timestamp_us"], d["gaze_x"], d["gaze_y"]) == (123_456_789_012, 265_650, -1_500)
    assert d["valid"]
    # Large timestamps use all 64 bits.
    assert G.parse_hid_report(DESCRIPTOR, report(2**63 + 1, 0, 0))["timestamp_us"] == 2**63 + 1


def test_the_windows_sample_layout():
    """The layout of the Windows eye-tracker HID sample (8 x 8-bit timestamp after 3 padding
    bytes, then gaze and both eyes), as shipped by the core for docs and tests."""
    desc, rep = rrm._core.gaze_hid_example(987_654, 100, -200)
    d = G.parse_hid_report(desc, rep)
    assert (d["timestamp_us"], d["gaze_x"], d["gaze_y"]) == (987_654, 100, -200)
    assert rep[0] == 0x10 and struct.unpack_from("<Qii", rep, 4) == (987_654, 100, -200)


@pytest.mark.parametrize(
    "desc, rep, match",
    [
        (DESCRIPTOR, report(1, 2, 3)[:10], "truncated"),
        (DESCRIPTOR, b"\x13\x00\x00", "not the Tracking Data report"),
        (DESCRIPTOR, b"", "empty"),
        (bytes([0x05, 0x01, 0x09, 0x02, 0xA1, 0x01, 0xC0]), b"\x00", "no Tracking Data"),
        (DESCRIPTOR[:-1], report(1, 2, 3), "collection still open"),
        (b"", report(1, 2, 3), "1 to 4096 bytes"),
        (bytes([0x27, 0xFF]), b"\x00", "ends inside"),
    ],
)
def test_bad_descriptors_and_reports(desc, rep, match):
    with pytest.raises(ValueError, match=match):
        G.parse_hid_report(desc, rep)


def test_push_source_with_a_descriptor_maps_micrometres_to_pixels():
    # A 531.3 x 298.9 mm screen in micrometres, rendered at 1920 x 1080.
    m = G.Mapping(tracker_size=(531_300, 298_900), render_size=(1920, 1080))
    src = G.PushSource(descriptor=DESCRIPTOR, mapping=m)
    assert src.push_report(report(1_000_000, 265_650, 149_450))
    s = src.latest()
    assert (s.raw_x, s.raw_y) == pytest.approx((960.0, 540.0))
    assert not src.push_report(b"\x13\x10\x00")  # a status report: ignored
    assert not src.push_report(report(1_000_000, 1, 1))  # same timestamp: duplicate
    assert not src.push_report(report(2_000_000, 1, 1)[:5])
    st = src.stats()
    assert st["ignored"] == 1 and st["dropped"]["duplicate"] == 1
    assert st["dropped"]["truncated"] == 1
    assert src.latest().raw_x == pytest.approx(960.0)
    with pytest.raises(ValueError, match="Tracking Data"):
        G.PushSource(descriptor=bytes([0x05, 0x01, 0x09, 0x02, 0xA1, 0x01, 0xC0]))


def test_hid_devices_lists_only_eye_trackers():
    devs = G.hid_devices()
    assert isinstance(devs, list)
    if not devs:
        pytest.skip(f"{NO_HARDWARE}no HID eye tracker attached (hid_devices() is empty)")
    assert all(d["usage_page"] == 0x12 for d in devs)


def test_hid_devices_keeps_only_the_eye_tracker_usage_page(monkeypatch):
    # The filter on an enumeration given here, so it is checked without a device attached.
    listed = [
        {"path": b"/dev/hidraw0", "usage_page": 0x12, "usage": 0x01},
        {"path": b"/dev/hidraw1", "usage_page": 0x01, "usage": 0x06},  # a keyboard
        {"path": b"/dev/hidraw2"},  # a backend that reports no usage page
    ]
    monkeypatch.setattr(G, "_hidapi", lambda: types.SimpleNamespace(enumerate=lambda: listed))
    assert G.hid_devices() == listed[:1]


def test_missing_hidapi_is_a_clear_error():
    code = (
        "import sys; sys.modules['hid'] = None; sys.modules['hidraw'] = None\n"
        "import rrm.gaze\n"
        "try:\n    rrm.gaze.hid_devices()\nexcept ImportError as e:\n    print(e)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "pip install hidapi" in p.stdout, p.stdout + p.stderr


# ---- a virtual eye tracker through /dev/uhid ----------------------------------------------

UHID_DESTROY, UHID_CREATE2, UHID_INPUT2 = 1, 11, 12
UHID_EVENT_SIZE = 4 + 128 + 64 + 64 + 2 + 2 + 4 * 4 + 4096  # struct uhid_event with create2_req
VENDOR, PRODUCT = 0x1209, 0x0E7E


def uhid_usable() -> str | None:
    if not os.path.exists("/dev/uhid"):
        return f"{NO_HARDWARE}no /dev/uhid here (the uhid module is not loaded or exposed)"
    if not os.access("/dev/uhid", os.R_OK | os.W_OK):
        return f"{NO_HARDWARE}/dev/uhid exists but is not readable and writable by this user"
    return None


def uhid_event(kind: int, body: bytes) -> bytes:
    return (struct.pack("<I", kind) + body).ljust(UHID_EVENT_SIZE, b"\0")


@pytest.mark.skipif(uhid_usable() is not None, reason=str(uhid_usable()))
def test_virtual_device_through_uhid():
    fd = os.open("/dev/uhid", os.O_RDWR)
    try:
        create = struct.pack(
            "<128s64s64sHHIIII",
            b"rrm virtual eye tracker",
            b"rrm",
            b"",
            len(DESCRIPTOR),
            0x03,
            VENDOR,
            PRODUCT,
            1,
            0,
        )
        os.write(fd, uhid_event(UHID_CREATE2, create + DESCRIPTOR))
        dev = wait_until(
            lambda: next((d for d in G.hid_devices() if d["vendor_id"] == VENDOR), None),
            "the virtual device in hid_devices()",
        )
        m = G.Mapping(tracker_size=(531_300, 298_900), render_size=(1920, 1080))
        with G.HidSource(dev["path"], mapping=m) as src:
            t = 1_000_000

            def sent_and_seen():
                nonlocal t
                t += 1000
                rep = report(t, 265_650, 149_450)
                os.write(fd, uhid_event(UHID_INPUT2, struct.pack("<H", len(rep)) + rep))
                return src.latest()

            s = wait_until(sent_and_seen, "a report through hidraw and hidapi")
            assert (s.raw_x, s.raw_y) == pytest.approx((960.0, 540.0))
            assert src.stats()["accepted"] >= 1
    finally:
        os.write(fd, uhid_event(UHID_DESTROY, b""))
        os.close(fd)


# ---- HidSource's reader thread over a stand-in hidapi device ------------------------------


class _FakeHidDevice:
    """hidapi's device interface over a list of reports: the reader thread, the Rust parsing and
    the feed are the real ones; only the USB side is replaced (the /dev/uhid test covers it)."""

    def __init__(self, reports):
        self.reports = list(reports)
        self.closed = False

    def open_path(self, path):
        if path != b"/dev/fake-tracker":
            raise OSError("no such device")

    def get_report_descriptor(self):
        desc, _ = rrm._core.gaze_hid_example(0, 0, 0)
        return list(desc)

    def read(self, size, timeout_ms):
        return list(self.reports.pop(0)) if self.reports else []

    def close(self):
        self.closed = True


def test_hid_source_is_a_push_source_the_renderer_can_follow(monkeypatch, device):
    now_us = rrm.gaze.clock_ns() // 1000
    # Gaze at (265.65 mm, 149.4 mm): the centre of the default 24-inch screen, in micrometres.
    w_um, h_um = (round(v * 1e6) for v in rrm.gaze.DEFAULT_SCREEN_M)
    reports = [
        rrm._core.gaze_hid_example(now_us + 1000 * k, w_um // 2, h_um // 2)[1] for k in range(5)
    ]
    dev = _FakeHidDevice(reports)
    monkeypatch.setattr(G, "_hidapi", lambda: types.SimpleNamespace(device=lambda: dev))
    with pytest.raises(ValueError, match="cannot open HID device"):
        G.HidSource("/dev/other")
    r = rrm.Renderer(rrm.scenes.whitted(0), 64, 36, device=device)
    with G.HidSource("/dev/fake-tracker", render_size=(64, 36), stale_ms=10_000.0) as src:
        assert isinstance(src, rrm.gaze.PushSource)
        wait_until(lambda: src.stats()["accepted"] == 5, "the five reports through the reader")
        r.attach_gaze(src)
        r.step(readback=False)
        assert r.gaze == pytest.approx((32.0, 18.0), abs=0.5)
        assert src.stats()["read_errors"] == 0 and src.running
    assert dev.closed and not src.running
