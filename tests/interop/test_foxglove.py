"""The strain map as a Foxglove / RViz `visualization_msgs/Marker` (strain/marker), read from the
recording of a small run (the `run_recording` fixture of test_recording.py) by third-party readers:
mcap + mcap-ros2-support decode it from the recorded ros2msg schema, and the schema's Marker
definition is field for field rosbags' built-in ROS 2 Jazzy one.

What the marker must be (vt-graph `strain_marker`): a TRIANGLE_LIST in frame `ras`, identity
pose, scale 1, three points per triangle of the tracked closed mesh (its vertices in RAS mm), one
colour per point, each corner in its triangle's colour of the exact areal strain on the report
figure's diverging map (ColorBrewer RdBu, blue (5, 48, 97) at −q to red (103, 0, 31) at +q, q the
98th percentile of |ε| by nearest rank, values beyond q clamped to the ends).
"""
import numpy as np
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from test_recording import run_recording  # noqa: F401 (the fixture)

BLUE_END = np.array([5, 48, 97]) / 255
RED_END = np.array([103, 0, 31]) / 255
WHITE = np.array([247, 247, 247]) / 255


def decoded(rec):
    with open(rec / "recording_0.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        out = {}
        for schema, channel, _, msg in reader.iter_decoded_messages():
            out[channel.topic] = (schema, msg)
        return out


def test_the_strain_marker_decodes_and_shows_the_tracked_mesh_in_strain_colours(run_recording):  # noqa: F811
    msgs = decoded(run_recording / "recording")
    schema, marker = msgs["/vt/strain/marker"]
    assert schema.name == "visualization_msgs/msg/Marker" and schema.encoding == "ros2msg"
    tracked = msgs["/vt/tracking/result"][1].tracked
    strain = msgs["/vt/strain/result"][1]
    assert marker.type == 11 and marker.action == 0  # TRIANGLE_LIST, ADD
    assert marker.header.frame_id == "ras" and marker.ns == strain.header.case_id
    assert (marker.header.stamp.sec, marker.header.stamp.nanosec) == (
        strain.header.header.stamp.sec, strain.header.header.stamp.nanosec)
    p, q = marker.pose.position, marker.pose.orientation
    assert (p.x, p.y, p.z, q.x, q.y, q.z, q.w) == (0, 0, 0, 0, 0, 0, 1)
    assert (marker.scale.x, marker.scale.y, marker.scale.z) == (1, 1, 1)

    triangles = np.asarray(tracked.triangles).reshape(-1, 3)
    vertices = np.asarray(tracked.vertices).reshape(-1, 3)
    assert len(marker.points) == 3 * len(triangles) > 0
    assert len(marker.colors) == len(marker.points)
    points = np.array([[pt.x, pt.y, pt.z] for pt in marker.points])
    np.testing.assert_array_equal(points, vertices[triangles.reshape(-1)])
    colours = np.array([[c.r, c.g, c.b, c.a] for c in marker.colors]).reshape(-1, 3, 4)
    assert np.all(colours[:, :, 3] == 1)
    assert np.all(colours == colours[:, :1, :]), "the three corners of a triangle share its colour"
    rgb = colours[:, 0, :3]

    areal = np.asarray(strain.exact.areal)
    assert len(areal) == len(triangles)
    magnitudes = np.sort(np.abs(areal))
    end = max(magnitudes[int(np.ceil(0.98 * len(magnitudes))) - 1], 1e-6)
    tol = 0.5 / 255 + 1e-6  # 8-bit colours
    lo, hi = int(np.argmin(areal)), int(np.argmax(areal))
    assert areal[lo] < 0 < areal[hi], "a closing valve stretches some triangles and compresses others"
    for k, target in [(lo, BLUE_END), (hi, RED_END)]:
        if abs(areal[k]) >= end:
            np.testing.assert_allclose(rgb[k], target, atol=tol)
    # The largest |ε| is at an end of the map; so is every clamped triangle.
    assert abs(areal[lo]) >= end or abs(areal[hi]) >= end
    np.testing.assert_allclose(rgb[areal <= -end], np.broadcast_to(BLUE_END, rgb[areal <= -end].shape), atol=tol)
    np.testing.assert_allclose(rgb[areal >= end], np.broadcast_to(RED_END, rgb[areal >= end].shape), atol=tol)
    # A diverging map: compressed triangles bluish, stretched ones reddish, white at 0.
    clear = np.abs(areal) > 0.05 * end
    assert np.all(rgb[clear & (areal < 0), 2] >= rgb[clear & (areal < 0), 0] - tol)
    assert np.all(rgb[clear & (areal > 0), 0] >= rgb[clear & (areal > 0), 2] - tol)
    near_zero = np.abs(areal) < 0.01 * end
    if near_zero.any():
        np.testing.assert_allclose(rgb[near_zero], np.broadcast_to(WHITE, rgb[near_zero].shape), atol=0.05)


def test_the_recorded_marker_schema_is_the_ros2_jazzy_definition(run_recording):  # noqa: F811
    """The ros2msg schema recorded for strain/marker, parsed by rosbags, against rosbags' own
    ROS 2 Jazzy type store: the Marker and every type it uses, field for field and constant for
    constant."""
    schema, _ = decoded(run_recording / "recording")["/vt/strain/marker"]
    ours = get_types_from_msg(schema.data.decode(), "visualization_msgs/msg/Marker")
    jazzy = get_typestore(Stores.ROS2_JAZZY).fielddefs
    assert len(ours) == 12, sorted(ours)
    for name, definition in ours.items():
        assert definition == jazzy[name], name
