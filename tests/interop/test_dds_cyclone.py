"""Our nodes speak the ROS 2 wire protocol: Eclipse Cyclone DDS (a second, independent DDS
implementation), with types made from our .msg files (ros_msgs.py), subscribes to our topics
under ROS 2 naming (rt/..., valvetrack_msgs::msg::dds_::X_), reassembles and decodes an
image volume and decodes a leaflet mesh, compares both with what nibabel and VTK read from
the case and the outputs, and publishes a CaseRequest that our coordinator takes and runs.

The test runs inside the private network namespace the test command makes (loopback only).
"""
import hashlib
import os
import signal
import subprocess
import time
from pathlib import Path

import nibabel
import numpy as np
import pytest

from conftest import BIN, run
from test_meshes import read_vtk

cyclonedds = pytest.importorskip("cyclonedds")
from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402
from cyclonedds.util import duration  # noqa: E402

import ros_msgs  # noqa: E402

# Cyclone's C library sets the process locale to "C" (ASCII); every subprocess in these tests
# decodes its output as UTF-8 explicitly for that reason.

REPO = Path(__file__).resolve().parents[2]
QUICK = """{
  "medial": {"edge_mm": 1.5},
  "fe": {"end_s": 0.08},
  "direct": {"affine": {"iterations": [30, 15]}, "deformable": {"iterations": [30, 15]}},
  "binary": {"affine": {"iterations": [30, 15]}, "deformable": {"iterations": [30, 15]}},
  "synthetic": {"affine": {"iterations": [30, 15]}, "deformable": {"iterations": [30, 15]}}
}"""
# Cyclone on loopback with multicast, and a socket buffer that holds our 4 × 1 MiB chunk window.
CYCLONE_CONFIG = (
    '<CycloneDDS><Domain><General><Interfaces><NetworkInterface name="lo" multicast="true"/>'
    '</Interfaces></General><Internal><SocketReceiveBufferSize min="4MB"/></Internal></Domain></CycloneDDS>'
)


def reliable(durability, history):
    return Qos(Policy.Reliability.Reliable(duration(seconds=5)), durability, history)


def test_cyclone_decodes_our_volume_and_mesh_and_its_case_request_is_run(binary, tmp_path):
    case = tmp_path / "case"
    run("phantom", "--size", "small", "--seed", "5", "--out", case)
    params = tmp_path / "quick.json"
    params.write_text(QUICK)
    out = tmp_path / "out"
    domain = 150 + os.getpid() % 50
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), VALVETRACK_NODE_DIR=str(Path(BIN).parent))
    os.environ["CYCLONEDDS_URI"] = CYCLONE_CONFIG

    T = ros_msgs.idl_type
    dp = DomainParticipant(domain)
    chunks = DataReader(
        dp,
        Topic(dp, "rt/vt/worker/case/open_frame/chunks", T("valvetrack_msgs/Chunk")),
        qos=reliable(Policy.Durability.Volatile, Policy.History.KeepAll),
    )
    models = DataReader(
        dp,
        Topic(dp, "rt/vt/worker/medial/model", T("valvetrack_msgs/MedialModel")),
        qos=reliable(Policy.Durability.TransientLocal, Policy.History.KeepLast(1)),
    )
    reports = DataReader(
        dp,
        Topic(dp, "rt/valvetrack/reports", T("valvetrack_msgs/CaseReport")),
        qos=reliable(Policy.Durability.TransientLocal, Policy.History.KeepLast(64)),
    )
    request_qos = reliable(Policy.Durability.TransientLocal, Policy.History.KeepLast(64))
    request_qos += Qos(Policy.DataRepresentation(use_cdrv0_representation=True))
    requests = DataWriter(dp, Topic(dp, "rt/valvetrack/case_requests", T("valvetrack_msgs/CaseRequest")), qos=request_qos)

    graph = subprocess.Popen(
        [BIN, "launch", "launch_configs/cohort.yaml",
         "--set", "coordinator.cases=[]", "--set", "coordinator.exit_when_done=false",
         "--set", f"coordinator.out={out}", "--set", f"coordinator.params={params}"],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, encoding="utf-8",
    )
    try:
        time.sleep(3)  # discovery both ways before the case starts (the chunk topic is volatile)
        Header, Time = T("std_msgs/Header"), T("builtin_interfaces/Time")
        requests.write(T("valvetrack_msgs/CaseRequest")(
            header=Header(stamp=Time(sec=int(time.time()), nanosec=0), frame_id=""),
            request_id="cyclone-1", case_path=str(case / "case.yaml"), out_dir=str(out / "requested"),
            parameters_json="",
        ))
        transfers, volume, model, report = {}, None, None, None
        deadline = time.time() + 300
        while report is None and time.time() < deadline:
            for c in chunks.take(N=64):
                transfers.setdefault((c.writer, c.transfer_id), {})[c.index] = c
            for parts in transfers.values():
                first = next(iter(parts.values()))
                if volume is None and len(parts) == first.count:
                    data = b"".join(bytes(parts[k].data) for k in range(first.count))
                    assert len(data) == first.total_bytes
                    assert hashlib.sha256(data).hexdigest() == first.sha256
                    assert first.type_name == "valvetrack_msgs/msg/Volume"
                    volume = T("valvetrack_msgs/Volume").deserialize(data)
            for m in models.take(N=4):
                model = m
            for r in reports.take(N=16):
                if r.header.run_id == "cyclone-1":
                    report = r
            time.sleep(0.2)
        assert report is not None, "no report for the Cyclone request within 5 min"
    finally:
        graph.send_signal(signal.SIGTERM)
        try:
            log, _ = graph.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            graph.kill()
            log, _ = graph.communicate()
    assert graph.returncode == 128 + signal.SIGTERM, log  # stopped by our SIGTERM, no node failed

    # The case ran to its end on our graph.
    assert report.complete, report.errors
    assert report.header.case_id == volume.header.case_id
    assert (out / "requested" / "report.json").is_file()

    # The volume is the open image, voxel for voxel.
    image = nibabel.load(case / "open.nii.gz")
    assert volume.role == "open_frame"
    assert list(volume.geometry.dims) == list(image.shape)
    assert volume.encoding == 0  # ENCODING_GRAY_F32
    voxels = np.frombuffer(bytes(volume.data), dtype="<f4").reshape(image.shape, order="F")
    np.testing.assert_allclose(voxels, image.get_fdata(), rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(volume.geometry.spacing, image.header.get_zooms()[:3], rtol=1e-6)

    # The mesh is the open mid-surface the case wrote.
    points, triangles_vtk, _, _ = read_vtk(out / "requested" / "open_medial.vtk")
    vertices = np.array(model.mesh.vertices).reshape(-1, 3)
    np.testing.assert_allclose(vertices, points, rtol=0, atol=1e-9)
    triangles = np.array(model.mesh.triangles).reshape(-1, 3)
    np.testing.assert_array_equal(triangles, triangles_vtk)
    assert len(model.mesh.leaflet) == len(triangles)
