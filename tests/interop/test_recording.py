"""Recordings (vt-record) against third-party readers: mcap + mcap-ros2-support and rosbags.

The recording comes from the `record_sample` example of libs/record (RECORD_SAMPLE_BIN
overrides its path; otherwise the fixture builds it with cargo). Message i of the sample
(see the example's doc comment): log time 1e9 + i*1e6 ns, publish time 500 ns earlier;
even i on /chatter (std_msgs/msg/String, data "hello {i}"), odd i on /sample
(valvetrack_msgs/msg/Sample: header stamp {sec: i, nanosec: 1000 i}, frame_id "frame{i}",
data[k] = (31 i + k) % 256 for k < 37 (i % 13), affine[j] = i + j / 4).

After a SIGKILL, the writer's file ends with an interim footer (DataEnd + Footer without
summary + end magic, rewritten after every completed chunk), so it is a complete MCAP file
without summary: the mcap reader reads it linearly and rosbags (which insists on the end
magic) opens it. Only a kill inside the one write of a chunk could leave a torn tail; the
test kills right after a chunk is reported, ~180 ms before the next one is written, and
the linear read (in file order) would then stop at mcap's EndOfFile after the last complete
chunk, which the test catches and reports as a failure of its own.
"""
import os
import selectors
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader
from ruamel.yaml import YAML

ROOT = Path(__file__).resolve().parents[2]
MESSAGES = 120


def load_yaml(text):
    return YAML(typ="safe").load(text)


@pytest.fixture(scope="session")
def record_sample():
    override = os.environ.get("RECORD_SAMPLE_BIN")
    if override:
        path = Path(override)
    else:
        subprocess.run(["cargo", "build", "--quiet", "-p", "vt-record", "--example", "record_sample"],
                       cwd=ROOT, check=True)
        target = Path(os.environ.get("CARGO_TARGET_DIR") or ROOT / "target")
        path = target / "debug" / "examples" / "record_sample"
    if not path.is_file():
        raise AssertionError(f"record_sample not found at {path}")
    return str(path)


@pytest.fixture(scope="session")
def finished(record_sample, tmp_path_factory):
    out = tmp_path_factory.mktemp("rec") / "sample"
    proc = subprocess.run([record_sample, str(out), "--messages", str(MESSAGES)],
                          capture_output=True, text=True, encoding="utf-8", check=True)
    assert proc.stdout.strip().splitlines()[-1].startswith(f"finished messages {MESSAGES} ")
    return out


def index_of(log_time):
    assert (log_time - 1_000_000_000) % 1_000_000 == 0
    return (log_time - 1_000_000_000) // 1_000_000


def check_fields(i, topic, msg):
    """The decoded message `msg` of index i has the sample's values (any reader's objects)."""
    if i % 2 == 0:
        assert topic == "/chatter"
        assert msg.data == f"hello {i}"
        return
    assert topic == "/sample"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (i, 1000 * i)
    assert msg.header.frame_id == f"frame{i}"
    want = (31 * i + np.arange(37 * (i % 13))) % 256
    np.testing.assert_array_equal(np.frombuffer(bytes(msg.data), dtype=np.uint8), want)
    np.testing.assert_array_equal(np.asarray(msg.affine, dtype=np.float64), i + np.arange(16) / 4)


def test_mcap_ros2_support_decodes_every_message(finished):
    mcap_path = finished / "sample_0.mcap"
    with open(mcap_path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == "ros2"
        seen = []
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            i = index_of(message.log_time)
            assert message.publish_time == message.log_time - 500
            assert message.data[:4] == b"\x00\x01\x00\x00"
            check_fields(i, channel.topic, decoded)
            seen.append(i)
        assert seen == list(range(MESSAGES))
        summary = reader.get_summary()
        assert summary.statistics.message_count == MESSAGES
        assert len(summary.chunk_indexes) >= 3
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        assert {s.name for s in summary.schemas.values()} == {"std_msgs/msg/String", "valvetrack_msgs/msg/Sample"}
        sample_schema = next(s for s in summary.schemas.values() if s.name.endswith("Sample"))
        assert b"\n" + b"=" * 80 + b"\nMSG: std_msgs/Header\n" in sample_schema.data
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    info = metadata["valvetrack"]
    assert info["commit"] == "0123456789abcdef"
    assert info["case_ids"] == '["case-a","case-b"]'
    assert info["start_time_ns"] == "1700000000000000000"
    assert info["extra.purpose"] == "interop test"
    assert metadata["rosbag2"]["ROS_DISTRO"] == "jazzy"
    inner = load_yaml(metadata["rosbag2"]["serialized_metadata"])
    assert inner["message_count"] == MESSAGES and inner["version"] == 9


def test_rosbags_lists_topics_counts_and_deserialises(finished):
    with Reader(finished) as reader:
        assert reader.message_count == MESSAGES
        topics = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
        assert topics == {"/chatter": ("std_msgs/msg/String", MESSAGES // 2),
                          "/sample": ("valvetrack_msgs/msg/Sample", MESSAGES // 2)}
        assert reader.duration == (MESSAGES - 1) * 1_000_000 + 1
    seen = []
    with AnyReader([finished]) as reader:
        for connection, timestamp, raw in reader.messages():
            i = index_of(timestamp)
            check_fields(i, connection.topic, reader.deserialize(raw, connection.msgtype))
            seen.append(i)
    assert seen == list(range(MESSAGES))


def read_chunk_lines(proc, want_chunks, timeout_s=60):
    """Reads `chunk K messages M` lines until K >= want_chunks; returns the last (K, M)."""
    sel = selectors.DefaultSelector()
    sel.register(proc.stdout, selectors.EVENT_READ)
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        if not sel.select(timeout=max(0.0, deadline - time.monotonic())):
            break
        line = proc.stdout.readline()
        if not line:
            break
        words = line.split()
        assert words[0] == "chunk" and words[2] == "messages", line
        last = (int(words[1]), int(words[3]))
        if last[0] >= want_chunks:
            return last
    raise AssertionError(f"no chunk {want_chunks} within {timeout_s} s (last: {last})")


def test_sigkill_leaves_every_completed_chunk_readable(record_sample, tmp_path):
    out = tmp_path / "killed"
    proc = subprocess.Popen([record_sample, str(out), "--slow"], stdout=subprocess.PIPE, text=True, encoding="utf-8")
    try:
        chunks, committed = read_chunk_lines(proc, 3)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    assert committed > 0

    mcap_path = out / "killed_0.mcap"
    data = mcap_path.read_bytes()
    assert data.endswith(b"\x89MCAP0\r\n"), "the interim footer closes the file"

    # Linear (non-seeking) reading, as the mcap docs recommend for unfinished files.
    seen = []
    torn = False
    with open(mcap_path, "rb") as f:
        reader = NonSeekingReader(f, decoder_factories=[DecoderFactory()])
        try:
            # File order, streamed: log_time_order=True would sort (and so lose) everything
            # before an EndOfFile.
            for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
                i = index_of(message.log_time)
                check_fields(i, channel.topic, decoded)
                seen.append(i)
        except EndOfFile:
            torn = True
    assert not torn
    assert len(seen) >= committed
    assert seen == list(range(len(seen)))

    # rosbags opens the directory through the metadata.yaml of the last chunk.
    bag = load_yaml((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert committed <= bag["message_count"] <= len(seen)
    with Reader(out) as reader:
        assert reader.message_count == bag["message_count"]
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert sum(counts.values()) == bag["message_count"]
    with AnyReader([out]) as reader:
        indices = [index_of(t) for _, t, _ in reader.messages()]
    assert indices == seen


# ---- A real run: `valvetrack run --in-process` records every message of a small phantom.

QUICK = {
    "medial": {"edge_mm": 1.5},
    "fe": {"end_s": 0.08},
    "direct": {"affine": {"iterations": [30, 15]}, "deformable": {"iterations": [30, 15]}},
    "binary": {"affine": {"iterations": [30, 15]}, "deformable": {"iterations": [30, 15]}},
    "synthetic": {"affine": {"iterations": [30, 15]}, "deformable": {"iterations": [30, 15]}},
}

RUN_TOPICS = {
    "/vt/case/info": "valvetrack_msgs/msg/CaseInfo",
    "/vt/case/open_frame": "valvetrack_msgs/msg/Volume",
    "/vt/case/closed_frame": "valvetrack_msgs/msg/Volume",
    "/vt/case/open_segmentation": "valvetrack_msgs/msg/Volume",
    "/vt/case/closed_segmentation": "valvetrack_msgs/msg/Volume",
    "/vt/direct/registration": "valvetrack_msgs/msg/DirectRegistration",
    "/vt/medial/model": "valvetrack_msgs/msg/MedialModel",
    "/vt/fe/closure": "valvetrack_msgs/msg/FeClosure",
    "/vt/tracking/result": "valvetrack_msgs/msg/TrackingResult",
    "/vt/strain/result": "valvetrack_msgs/msg/StrainResult",
    "/vt/strain/marker": "visualization_msgs/msg/Marker",
    "/vt/case/report": "valvetrack_msgs/msg/CaseReport",
}

VOXEL_BYTES = {0: 4, 1: 2, 2: 1}  # Volume.ENCODING_GRAY_F32, _LABEL_U16, _BINARY_U8


@pytest.fixture(scope="session")
def run_recording(binary, tmp_path_factory):
    import json

    from conftest import run

    root = tmp_path_factory.mktemp("run")
    run("phantom", "--size", "small", "--seed", 3, "--out", root / "case")
    (root / "quick.json").write_text(json.dumps(QUICK))
    run("run", root / "case" / "case.yaml", "--out", root / "out", "--params", root / "quick.json",
        "--in-process")
    return root / "out"


def check_volume(volume):
    dims = list(volume.geometry.dims)
    assert len(dims) == 3 and min(dims) > 0
    assert len(volume.data) == int(np.prod(dims)) * VOXEL_BYTES[volume.encoding]


def check_mesh(mesh):
    """Returns the vertex count of a TriangleMesh after checking its arrays agree."""
    assert len(mesh.vertices) % 3 == 0 and len(mesh.triangles) % 3 == 0
    vertices = len(mesh.vertices) // 3
    triangles = np.asarray(mesh.triangles)
    assert vertices > 0 and triangles.max() < vertices
    assert len(mesh.leaflet) == len(triangles) // 3 and len(mesh.boundary) == vertices
    return vertices


def test_mcap_ros2_support_decodes_every_message_of_a_run(run_recording):
    import json

    rec = run_recording / "recording"
    report = json.loads((run_recording / "report.json").read_text())
    with open(rec / "recording_0.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = {channel.topic: (schema.name, msg) for schema, channel, _, msg in reader.iter_decoded_messages()}
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        assert reader.get_summary().statistics.message_count == len(RUN_TOPICS)
    assert {topic: name for topic, (name, _) in decoded.items()} == RUN_TOPICS
    msgs = {topic: msg for topic, (_, msg) in decoded.items()}
    for topic, msg in msgs.items():
        if topic == "/vt/strain/marker":  # a std_msgs/Header (test_foxglove.py checks it)
            continue
        assert msg.header.case_id == report["case_id"] and msg.header.header.frame_id == "ras"
        assert len(msg.header.provenance.content_hash) == 64
    info = msgs["/vt/case/info"]
    assert info.parameters_json == metadata["valvetrack"]["parameters_json"]
    assert json.loads(info.parameters_json)["medial"]["edge_mm"] == 1.5
    assert json.loads(metadata["valvetrack"]["case_ids"]) == [report["case_id"]]
    for topic in ["open_frame", "closed_frame", "open_segmentation", "closed_segmentation"]:
        check_volume(msgs[f"/vt/case/{topic}"])
    direct = msgs["/vt/direct/registration"]
    check_volume(direct.segmentation)
    warp = direct.registration.warp
    assert len(warp.data) == 3 * int(np.prod(list(warp.geometry.dims)))
    vertices = check_mesh(msgs["/vt/medial/model"].mesh)
    triangles = len(msgs["/vt/medial/model"].mesh.triangles) // 3
    fe = msgs["/vt/fe/closure"]
    assert fe.outcome.ok and fe.has_summary and len(fe.frames) >= 2
    assert all(check_mesh(frame.mesh) == vertices for frame in fe.frames)
    assert fe.summary.triangles == triangles
    tracking = msgs["/vt/tracking/result"]
    assert check_mesh(tracking.tracked) == vertices
    check_volume(tracking.proposed)
    strain = msgs["/vt/strain/result"]
    assert len(strain.exact.areal) == len(strain.paper.effective) == triangles
    all_exact = next(s for s in strain.statistics if s.leaflet == "all" and s.mode == "exact")
    assert all_exact.areal.mean == report["strain"]["exact"]["all"]["areal"]["mean"]
    case_report = msgs["/vt/case/report"]
    assert json.loads(case_report.report_json)["case_id"] == report["case_id"]
    assert case_report.msd_proposed_mm == report["segmentation"]["proposed"]["msd_mm"]


def test_rosbags_lists_the_topics_and_counts_of_a_run(run_recording):
    rec = run_recording / "recording"
    with Reader(rec) as reader:
        assert {c.topic: (c.msgtype, c.msgcount) for c in reader.connections} == {
            topic: (name, 1) for topic, name in RUN_TOPICS.items()}
        assert reader.message_count == len(RUN_TOPICS)
    with AnyReader([rec]) as reader:
        decoded = {c.topic: reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages()}
    assert set(decoded) == set(RUN_TOPICS)
    info = decoded["/vt/case/info"]
    assert list(info.leaflet_names) == ["L", "N", "R"] and len(info.leaflet_labels) == 3
    open_frame = decoded["/vt/case/open_frame"]
    assert len(open_frame.data) == int(np.prod(open_frame.geometry.dims)) * 4
    medial = decoded["/vt/medial/model"].mesh
    assert len(decoded["/vt/strain/result"].exact.areal) == len(medial.triangles) // 3
