"""Rerun inspection (vt-rerun) against the PyPI rerun-sdk of the same version (0.36.3).

A small phantom runs in process with `--rerun run.rrd` (the run's recording logged into the
stream), `valvetrack view` turns the same recording into `view.rrd`, and the graph run with
`--rerun` (the inspect node logging live over DDS) writes `graph.rrd`. Each file passes
`rerun rrd verify`, and a dataframe query through rerun-sdk's in-process server (bound to
127.0.0.1) finds what the recording holds: the entities, one closure mesh per FE frame on the
`sim_time` timeline, vertex colours on every strain mesh with one row per tracked vertex, the
slices with the volumes' dimensions, the overlays with the leaflet labels, the convergence
curves of the steps' outcomes.
"""
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from conftest import run
from test_recording import QUICK

RERUN = str(Path(sys.executable).parent / "rerun")
# Rerun's usage analytics stay off (the viewer and the server read this; tests never phone home).
os.environ.setdefault("CI", "1")
MEASURES = ["areal", "effective", "magnitude"]
PLANES = {"axial": (0, 1), "coronal": (0, 2), "sagittal": (1, 2)}  # (column axis, row axis)


@pytest.fixture(scope="session")
def rerun_run(binary, tmp_path_factory):
    root = tmp_path_factory.mktemp("rerun")
    run("phantom", "--size", "small", "--seed", 3, "--out", root / "case")
    (root / "quick.json").write_text(json.dumps(QUICK))
    run("run", root / "case" / "case.yaml", "--out", root / "out", "--params", root / "quick.json",
        "--in-process", "--rerun", root / "run.rrd")
    run("view", root / "out" / "recording", "--out", root / "view.rrd")
    return root


def recorded(root):
    """The recording's messages by topic, decoded by mcap-ros2-support."""
    with open(root / "out" / "recording" / "recording_0.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return {channel.topic: msg for _, channel, _, msg in reader.iter_decoded_messages()}


class Rrd:
    """One .rrd file through rerun-sdk's dataframe API (an in-process server on 127.0.0.1)."""

    def __init__(self, path):
        import rerun as rr

        # A port picked on loopback (rerun-sdk's own pick binds every interface for a moment).
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        self.server = rr.server.Server(host="127.0.0.1", port=port, datasets={"run": [str(path)]})
        self.dataset = self.server.__enter__().client().get_dataset("run")

    def close(self):
        self.server.__exit__(None, None, None)

    def entities(self):
        return set(self.dataset.schema().entity_paths())

    def single(self, column):
        """The one instance of a static one-instance component (an image's format or buffer)."""
        (batch,) = self.column(column)
        (value,) = batch
        return value

    def column(self, column, index=None):
        """The non-null values of one column (`index` None: static data)."""
        table = self.dataset.reader(index=index).select(column).to_arrow_table()
        return [v for v in table.column(column).to_pylist() if v is not None]


@pytest.fixture(scope="session")
def run_rrd(rerun_run):
    rrd = Rrd(rerun_run / "run.rrd")
    yield rrd
    rrd.close()


def test_rrd_verify_accepts_both_files(rerun_run):
    for name in ["run.rrd", "view.rrd"]:
        proc = subprocess.run([RERUN, "rrd", "verify", str(rerun_run / name)], capture_output=True, text=True)
        assert proc.returncode == 0, f"{name}: {proc.stdout}{proc.stderr}"


def test_view_of_the_recording_has_the_run_streams_entities(rerun_run, run_rrd):
    view = Rrd(rerun_run / "view.rrd")
    try:
        assert view.entities() == run_rrd.entities()
    finally:
        view.close()


def test_entities_of_every_part_exist(run_rrd):
    entities = run_rrd.entities()
    expected = {"/world", "/world/medial", "/world/fe/closure", "/world/fe/final", "/statistics/table", "/report", "/log"}
    expected |= {f"/world/strain/{mode}/{m}" for mode in ["exact", "paper"] for m in MEASURES}
    expected |= {f"/scales/{mode}" for mode in ["exact", "paper"]}
    for plane in PLANES:
        expected |= {f"/slices/open/{plane}/{layer}" for layer in ["image", "manual"]}
        expected |= {f"/slices/closed/{plane}/{layer}" for layer in ["image", "manual", "direct", "proposed"]}
    assert expected <= entities, expected - entities


def test_closure_has_one_mesh_per_fe_frame_on_sim_time(rerun_run, run_rrd):
    fe = recorded(rerun_run)["/vt/fe/closure"]
    assert len(fe.frames) >= 2
    positions = run_rrd.column("/world/fe/closure:Mesh3D:vertex_positions", index="sim_time")
    assert len(positions) == len(fe.frames)
    vertices = len(fe.frames[0].mesh.vertices) // 3
    assert all(len(p) == vertices for p in positions)
    # The last logged frame is the recorded last frame (f32 of the f64 positions), and it moved.
    last = np.array(fe.frames[-1].mesh.vertices, dtype=np.float32).reshape(-1, 3)
    np.testing.assert_array_equal(np.array(positions[-1], dtype=np.float32), last)
    assert np.abs(np.array(positions[-1]) - np.array(positions[0])).max() > 0.1
    frames = run_rrd.column("/world/fe/closure:Mesh3D:vertex_positions", index="frame")
    assert len(frames) == len(fe.frames)


def test_strain_meshes_have_a_colour_per_tracked_vertex(rerun_run, run_rrd):
    tracked = recorded(rerun_run)["/vt/tracking/result"].tracked
    vertices = len(tracked.vertices) // 3
    for mode in ["exact", "paper"]:
        for m in MEASURES:
            colours = run_rrd.column(f"/world/strain/{mode}/{m}:Mesh3D:vertex_colors")
            assert len(colours) == 1 and len(colours[0]) == vertices, (mode, m)
            # Not one flat colour: the strain varies over the valve.
            assert len(set(colours[0])) > 10, (mode, m)
            triangles = run_rrd.column(f"/world/strain/{mode}/{m}:Mesh3D:triangle_indices")
            assert len(triangles[0]) == len(tracked.triangles) // 3


def test_slices_have_the_volume_dimensions_and_overlays_hold_the_leaflet_labels(rerun_run, run_rrd):
    msgs = recorded(rerun_run)
    info = msgs["/vt/case/info"]
    leaflets = set(info.leaflet_labels)
    for frame in ["open", "closed"]:
        dims = list(msgs[f"/vt/case/{frame}_frame"].geometry.dims)
        for plane, (col, row) in PLANES.items():
            fmt = run_rrd.single(f"/slices/{frame}/{plane}/image:Image:format")
            assert (fmt["width"], fmt["height"]) == (dims[col], dims[row]), (frame, plane)
            buffer = run_rrd.single(f"/slices/{frame}/{plane}/image:Image:buffer")
            assert len(buffer) == dims[col] * dims[row]
            overlays = ["manual"] if frame == "open" else ["manual", "direct", "proposed"]
            for overlay in overlays:
                seg = run_rrd.single(f"/slices/{frame}/{plane}/{overlay}:SegmentationImage:buffer")
                labels = set(np.frombuffer(bytes(seg), dtype="<u2").tolist())
                assert labels - {0} <= leaflets and labels & leaflets, (frame, plane, overlay, labels)
    # The slices cross at the open segmentation's centroid: the axial open slice holds every leaflet.
    seg = run_rrd.single("/slices/open/axial/manual:SegmentationImage:buffer")
    assert set(np.frombuffer(bytes(seg), dtype="<u2").tolist()) >= leaflets


def test_convergence_curves_of_the_steps_exist(rerun_run, run_rrd):
    msgs = recorded(rerun_run)
    series = [(m.outcome.step, s) for m in msgs.values() if hasattr(m, "outcome") for s in m.outcome.convergence]
    assert series, "the recording holds convergence series"
    curves = {e for e in run_rrd.entities() if e.startswith(("/convergence/", "/solver/"))}
    assert len(curves) == len(series)
    # Costs and residuals are the convergence curves; levels, load factors, counts the solver steps.
    costs = [s for _, s in series if "cost" in s.name or "residual" in s.name]
    assert costs and len({e for e in curves if e.startswith("/convergence/")}) == len(costs)
    assert {e.split("/")[2] for e in curves} == {step for step, _ in series}
    total = sum(len(run_rrd.column(f"{e}:Scalars:scalars", index="iteration")) for e in curves)
    assert total == sum(len(s.values) for _, s in series)


def test_graph_run_with_the_inspect_node_logs_the_same_entities(rerun_run, run_rrd):
    """On the node graph, `--rerun` adds the inspect node, which logs the messages live over DDS
    (the whole test run is inside a private network namespace) and finishes the file on SIGTERM."""
    root = rerun_run
    run("run", root / "case" / "case.yaml", "--out", root / "graph_out", "--params", root / "quick.json",
        "--rerun", root / "graph.rrd")
    proc = subprocess.run([RERUN, "rrd", "verify", str(root / "graph.rrd")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    graph = Rrd(root / "graph.rrd")
    try:
        assert graph.entities() == run_rrd.entities()
        fe = recorded(root)["/vt/fe/closure"]
        assert len(graph.column("/world/fe/closure:Mesh3D:vertex_positions", index="sim_time")) == len(fe.frames)
        tracked = recorded(root)["/vt/tracking/result"].tracked
        (colours,) = graph.column("/world/strain/exact/areal:Mesh3D:vertex_colors")
        assert len(colours) == len(tracked.vertices) // 3
    finally:
        graph.close()


def test_a_strain_result_before_its_tracking_is_still_shown(rerun_run, run_rrd):
    """Two topics have no order between them on DDS: the inspect node may get strain/result before
    tracking/result. A copy of the recording with the strain result logged first (raw MCAP records,
    written by the PyPI mcap writer) views with the same entities."""
    from mcap.writer import Writer

    src = rerun_run / "out" / "recording" / "recording_0.mcap"
    dst = rerun_run / "strain_first.mcap"
    with open(src, "rb") as f:
        reader = make_reader(f)
        records = list(reader.iter_messages())
    times = {channel.topic: message.log_time for _, channel, message in records}
    early = times["/vt/tracking/result"] - 1
    with open(dst, "wb") as out:
        writer = Writer(out)
        writer.start(profile="ros2", library="test_rerun.py")
        schemas, channels = {}, {}
        for schema, channel, message in records:
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id], channel.metadata)
        for schema, channel, message in sorted(
                records, key=lambda r: early if r[1].topic == "/vt/strain/result" else r[2].log_time):
            t = early if channel.topic == "/vt/strain/result" else message.log_time
            writer.add_message(channels[channel.id], t, message.data, t)
        writer.finish()
    run("view", dst, "--out", rerun_run / "strain_first.rrd")
    view = Rrd(rerun_run / "strain_first.rrd")
    try:
        assert view.entities() == run_rrd.entities()
    finally:
        view.close()
