#!/usr/bin/env python3
"""Writes the small seed files of the fuzz targets (each well under 4 kB), byte by byte from
the format specifications: NIfTI-1 (nifti1.h offsets), VTK legacy/XML, PLY, STL, OBJ, Greedy
.mat, ITK transform text, case.yaml, MCAP (mcap.dev spec), CDR messages, chunk operations.
Run from fuzz/: python3 seeds/make_seeds.py"""
import gzip
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def put(target, name, data):
    d = os.path.join(HERE, target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    assert len(data) <= 4096, (target, name, len(data))
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def nifti(dims, datatype, bitpix, payload, intent=0, sform=True, text=False):
    h = bytearray(352)
    struct.pack_into("<i", h, 0, 348)
    dim = [len(dims)] + list(dims) + [1] * (7 - len(dims))
    struct.pack_into("<8h", h, 40, *dim)
    struct.pack_into("<h", h, 68, intent)
    struct.pack_into("<hh", h, 70, datatype, bitpix)
    struct.pack_into("<8f", h, 76, 1.0, 0.8, 0.9, 1.1, 0.04, 0, 0, 0)
    struct.pack_into("<f", h, 108, 352.0)
    struct.pack_into("<ff", h, 112, 1.0, 0.0)
    h[123] = 10  # mm + s
    if text:
        h[148:148 + 12] = b"DOE^JANE 123"
    struct.pack_into("<hh", h, 252, 1, 1 if sform else 0)
    struct.pack_into("<6f", h, 256, 0.0, 0.0, 0.0, -3.0, 2.0, 5.0)
    struct.pack_into("<12f", h, 280, 0.8, 0, 0, -3.0, 0, 0.9, 0, 2.0, 0, 0, 1.1, 5.0)
    h[344:348] = b"n+1\0"
    return bytes(h) + payload


def seeds_nifti():
    n = 4 * 3 * 2
    f32 = struct.pack(f"<{n}f", *[i * 0.5 - 3 for i in range(n)])
    put("nifti_gray", "f32.nii", nifti((4, 3, 2), 16, 32, f32, text=True))
    put("nifti_gray", "i16_4d.nii", nifti((2, 2, 2, 3), 4, 16, struct.pack("<24h", *range(-12, 12)), sform=False))
    put("nifti_gray", "u8.nii.gz", gzip.compress(nifti((4, 3, 2), 2, 8, bytes(range(n))), mtime=0))
    put("nifti_label", "u8.nii", nifti((4, 3, 2), 2, 8, bytes([0, 1, 2, 3] * 6)))
    put("nifti_label", "f32.nii", nifti((2, 2, 2), 16, 32, struct.pack("<8f", 0, 1, 2, 3, 1, 1, 0, 2)))
    put("nifti_label", "u16.nii.gz", gzip.compress(nifti((2, 2, 2), 512, 16, struct.pack("<8H", *range(8))), mtime=0))
    vec = struct.pack("<36f", *[0.1 * i for i in range(36)])
    put("nifti_vector", "warp.nii", nifti((3, 2, 2, 1, 3), 16, 32, vec, intent=1007))
    put("nifti_vector", "warp.nii.gz", gzip.compress(nifti((3, 2, 2, 1, 3), 16, 32, vec, intent=1006), mtime=0))


def seeds_text():
    put("case_manifest", "two_files.yaml", "case_id: TAV-A\ngroup: adult-trileaflet\nmodality: tee\n"
        "open_image: open.nii.gz\nclosed_image: closed.nii.gz\nopen_segmentation: seg_open.nii.gz\n"
        "closed_segmentation: seg_closed.nii.gz\nleaflet_labels: {L: 1, R: 2, N: 3}\nthickness_mm: 1.2\n"
        "pressure_mmhg: 75\nmedial_surface: medial.vtk\npatient_name: x\n")
    put("case_manifest", "cine.yaml", "case_id: BAV-1\ngroup: adult-bicuspid\nmodality: ct\nimage: cine.nii\n"
        "open_frame: 3\nclosed_frame: 11\nopen_segmentation: s.nii\nleaflet_labels: {LR: 1, N: 3}\n")
    pts = "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
    put("mesh_vtk", "ascii.vtk", "# vtk DataFile Version 4.2\nt\nASCII\nDATASET POLYDATA\nPOINTS 4 double\n" + pts +
        "POLYGONS 3 12\n3 0 1 2\n3 0 1 3\n3 0 2 3\nCELL_DATA 3\nSCALARS leaflet int 1\nLOOKUP_TABLE default\n1\n2\n3\n"
        "POINT_DATA 4\nSCALARS boundary int 1\nLOOKUP_TABLE default\n0\n1\n2\n0\nFIELD FieldData 1\nx 1 4 double\n1 2 3 4\n")
    binary = struct.pack(">12d", 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1) + struct.pack(">8i", 3, 0, 1, 2, 3, 0, 1, 3)
    put("mesh_vtk", "binary.vtk", b"# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\nPOINTS 4 double\n" +
        binary[:96] + b"\nPOLYGONS 2 8\n" + binary[96:] + b"\n")
    put("mesh_vtk", "grid.vtk", "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n" +
        pts + "CELLS 2 8\n3 0 1 2\n3 1 2 3\nCELL_TYPES 2\n5\n5\n")
    put("mesh_vtp", "ascii.vtp", '<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian">'
        '<PolyData><Piece NumberOfPoints="4" NumberOfPolys="2"><Points><DataArray type="Float64" NumberOfComponents="3" '
        'format="ascii">' + pts.replace("\n", " ") + '</DataArray></Points><Polys><DataArray type="Int64" Name="connectivity" '
        'format="ascii">0 1 2 1 2 3</DataArray><DataArray type="Int64" Name="offsets" format="ascii">3 6</DataArray></Polys>'
        '<CellData><DataArray type="Int32" Name="leaflet" format="ascii">1 2</DataArray></CellData></Piece></PolyData></VTKFile>\n')
    import base64
    raw = struct.pack("<12d", 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1)
    b64 = base64.b64encode(struct.pack("<Q", len(raw)) + raw).decode()
    put("mesh_vtp", "binary.vtp", '<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64"><PolyData><Piece NumberOfPoints="4" NumberOfPolys="1"><Points><DataArray type="Float64" '
        f'NumberOfComponents="3" format="binary">{b64}</DataArray></Points><Polys><DataArray type="Int64" '
        'Name="connectivity" format="ascii">0 1 2</DataArray><DataArray type="Int64" Name="offsets" format="ascii">3'
        '</DataArray></Polys></Piece></PolyData></VTKFile>\n')
    put("mesh_ply", "ascii.ply", "ply\nformat ascii 1.0\ncomment x\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n" + pts +
        "3 0 1 2\n4 0 1 2 3\n")
    put("mesh_ply", "binary.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\n"
        b"property double y\nproperty double z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n" +
        struct.pack("<9d", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<B3I", 3, 0, 1, 2))
    put("mesh_stl", "ascii.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
        "endloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1 0\nendloop\nendfacet\n"
        "endsolid t\n")
    tri = struct.pack("<12f", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0) + b"\0\0"
    put("mesh_stl", "binary.stl", b"\0" * 80 + struct.pack("<I", 1) + tri)
    put("mesh_obj", "quad.obj", "# x\no a\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n")
    put("greedy_mat", "affine.mat", "1 0 0 2.5\n0 0.9 0.1 -1\n0 -0.1 0.9 3\n0 0 0 1\n")
    put("itk_transform", "affine.txt", "#Transform 0\nTransform: AffineTransform_double_3_3\n"
        "Parameters: 1 0 0 0 1 0 0 0 1 1.5 -2 3\nFixedParameters: 0.5 0.5 0.5\n")
    put("itk_transform", "matrix_offset.txt", "Transform: MatrixOffsetTransformBase_float_3_3\n"
        "Parameters: 0.9 0.1 0 -0.1 0.9 0 0 0 1 0 0 0\nFixedParameters:\n")


def mstr(s):
    b = s.encode()
    return struct.pack("<I", len(b)) + b


def mmap(d):
    body = b"".join(mstr(k) + mstr(v) for k, v in sorted(d.items()))
    return struct.pack("<I", len(body)) + body


def record(op, body):
    return bytes([op]) + struct.pack("<Q", len(body)) + body


def seeds_mcap():
    magic = b"\x89MCAP0\r\n"
    header = record(0x01, mstr("ros2") + mstr("fuzz-seed"))
    schema = record(0x03, struct.pack("<H", 1) + mstr("valvetrack_msgs/msg/Progress") + mstr("ros2msg") +
                    struct.pack("<I", 12) + b"string stage")
    channel = record(0x04, struct.pack("<HH", 1, 1) + mstr("/vt/case/progress") + mstr("cdr") +
                     mmap({"offered_qos_profiles": ""}))
    info = {"software_version": "0.1.0", "commit": "x", "parameters_json": "{}", "host": "h",
            "start_time_ns": "5", "case_ids": '["a"]', "images_included": "false"}
    metadata = record(0x0C, mstr("valvetrack") + mmap(info))
    message = lambda seq, t: record(0x05, struct.pack("<HIQQ", 1, seq, t, t) + b"\x00\x01\x00\x00\x02\x00\x00\x00a\x00")
    inner = schema + channel + message(1, 20)
    chunk = record(0x06, struct.pack("<QQQI", 20, 20, len(inner), 0) + mstr("") + struct.pack("<Q", len(inner)) + inner)
    data_end = record(0x0F, struct.pack("<I", 0))
    footer = record(0x02, struct.pack("<QQI", 0, 0, 0))
    body = magic + header + schema + channel + metadata + chunk + message(2, 10) + data_end + footer + magic
    put("mcap_recording", "interim.mcap", body)
    put("mcap_recording", "torn.mcap", body[:len(body) - 40])


def seeds_cdr():
    # selector byte, then CDR LE: encapsulation 00 01 00 00.
    enc = b"\x00\x01\x00\x00"
    put("dds_messages", "time.cdr", bytes([32]) + enc + struct.pack("<iI", 5, 7))
    put("dds_messages", "point.cdr", bytes([34]) + enc + struct.pack("<3d", 1, 2, 3))
    chunk = mstr("valvetrack_msgs/msg/Volume") + mstr("w") + b"\0\0\0\0" + struct.pack("<QIIQ", 1, 0, 1, 3)
    chunk += mstr("ab" * 32) + struct.pack("<I", 3) + b"xyz"
    put("dds_messages", "chunk.cdr", bytes([27]) + enc + chunk)
    put("chunk_reassembly", "in_order.bin", bytes([3, 20]) + bytes(range(20)) + bytes([0, 0, 0, 1, 0, 2, 0, 3, 0, 4, 0, 5, 0, 6]))
    put("chunk_reassembly", "shuffled.bin", bytes([4, 17]) + bytes(range(17)) + bytes([0, 3, 3, 0, 0, 1, 7, 9, 0, 2, 16, 0, 0, 0]))


seeds_nifti()
seeds_text()
seeds_mcap()
seeds_cdr()
