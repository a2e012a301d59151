use std::collections::BTreeSet;

use super::*;
use crate::schema::{action_parts, definition_text, parse, ros2msg_schema, short_name, PROCESS_CASE_ACTION};

/// Compares a Rust type's fields and constants with a parsed definition; returns its name.
fn agree<T: RosMessage>(definition: &schema::Definition) -> String {
    let rust: Vec<(String, String)> = T::fields().into_iter().map(|(n, t)| (n.to_string(), t)).collect();
    assert_eq!(rust, definition.fields, "{}: Rust fields differ from the .msg file", T::TYPE_NAME);
    let constants: Vec<(String, String, String)> =
        T::constants().into_iter().map(|(n, t, v)| (n.to_string(), t, v)).collect();
    assert_eq!(constants, definition.constants, "{}: constants differ", T::TYPE_NAME);
    short_name(T::TYPE_NAME)
}

fn agrees_with_file<T: RosMessage>() -> String {
    let name = short_name(T::TYPE_NAME);
    let text = definition_text(&name).unwrap_or_else(|| panic!("no .msg text for {name}"));
    let package = name.split('/').next().unwrap();
    agree::<T>(&parse(text, package).unwrap())
}

#[test]
fn every_rust_type_agrees_with_its_msg_file_and_every_file_has_a_type() {
    let checked: BTreeSet<String> = [
        agrees_with_file::<Time>(),
        agrees_with_file::<Header>(),
        agrees_with_file::<Point>(),
        agrees_with_file::<Vector3>(),
        agrees_with_file::<Provenance>(),
        agrees_with_file::<CaseHeader>(),
        agrees_with_file::<VolumeGeometry>(),
        agrees_with_file::<Volume>(),
        agrees_with_file::<DataArray>(),
        agrees_with_file::<TriangleMesh>(),
        agrees_with_file::<ValveAxis>(),
        agrees_with_file::<StepOutcome>(),
        agrees_with_file::<ConvergenceSeries>(),
        agrees_with_file::<MedialModel>(),
        agrees_with_file::<AffineTransform>(),
        agrees_with_file::<DisplacementField>(),
        agrees_with_file::<Registration>(),
        agrees_with_file::<DirectRegistration>(),
        agrees_with_file::<FeFrame>(),
        agrees_with_file::<FeSummary>(),
        agrees_with_file::<FeClosure>(),
        agrees_with_file::<TrackingResult>(),
        agrees_with_file::<StrainField>(),
        agrees_with_file::<Statistic>(),
        agrees_with_file::<LeafletStatistics>(),
        agrees_with_file::<StrainResult>(),
        agrees_with_file::<CaseInfo>(),
        agrees_with_file::<CaseReport>(),
        agrees_with_file::<Progress>(),
        agrees_with_file::<CaseRequest>(),
        agrees_with_file::<WorkerStatus>(),
        agrees_with_file::<Chunk>(),
        agrees_with_file::<ChunkAck>(),
    ]
    .into_iter()
    .collect();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../msgs/msg");
    let files: BTreeSet<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| format!("valvetrack_msgs/{}", e.unwrap().path().file_stem().unwrap().to_string_lossy()))
        .collect();
    let ours: BTreeSet<String> = checked.iter().filter(|n| n.starts_with("valvetrack_msgs/")).cloned().collect();
    assert_eq!(ours, files, "every msgs/msg file needs a Rust type and the reverse");
    // The compiled-in texts are the files on disk.
    for name in &files {
        let stem = name.trim_start_matches("valvetrack_msgs/");
        let on_disk = std::fs::read_to_string(dir.join(format!("{stem}.msg"))).unwrap();
        assert_eq!(definition_text(name).unwrap(), on_disk, "{name}");
    }
}

#[test]
fn the_action_types_agree_with_the_action_file() {
    let [goal, result, feedback] = action_parts(PROCESS_CASE_ACTION).unwrap();
    agree::<ProcessCaseGoal>(&parse(goal, PACKAGE).unwrap());
    agree::<ProcessCaseResult>(&parse(result, PACKAGE).unwrap());
    agree::<ProcessCaseFeedback>(&parse(feedback, PACKAGE).unwrap());
    assert_eq!(ProcessCaseGoal::TYPE_NAME, "valvetrack_msgs/action/ProcessCase_Goal");
}

#[test]
fn parser_qualifies_types_and_reads_constants() {
    let def = parse("uint8 A=3 # c\nFoo[] xs\nstd_msgs/msg/Header h\nfloat64[9] m\n", "p").unwrap();
    assert_eq!(def.constants, vec![("A".into(), "uint8".into(), "3".into())]);
    assert_eq!(
        def.fields,
        vec![
            ("xs".into(), "p/Foo[]".into()),
            ("h".into(), "std_msgs/Header".into()),
            ("m".into(), "float64[9]".into())
        ]
    );
    let quaternion = parse("float64 x 0\nfloat64 w 1 # c\n", "p").unwrap();
    assert_eq!(quaternion.fields, vec![("x".into(), "float64".into()), ("w".into(), "float64".into())]);
    assert_eq!(quaternion.defaults, vec![("x".into(), "0".into()), ("w".into(), "1".into())]);
    assert!(parse("Foo x 0.5\n", "p").is_err());
    assert!(parse("float64\n", "p").is_err());
}

#[test]
fn header_cdr_is_the_ros2_wire_layout() {
    let header = Header { stamp: Time { sec: 1, nanosec: 2 }, frame_id: "ras".into() };
    let bytes = encode(&header).unwrap();
    // encapsulation | sec | nanosec | string length incl. NUL | "ras\0"
    let expected = [0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 4, 0, 0, 0, b'r', b'a', b's', 0];
    assert_eq!(bytes, expected);
    assert_eq!(decode::<Header>(&bytes).unwrap(), header);
}

#[test]
fn byte_payloads_are_a_length_and_the_raw_bytes_with_alignment() {
    let volume = Volume {
        role: "x".into(),
        geometry: VolumeGeometry { dims: [2, 1, 1], spacing: [1.0; 3], origin: [0.0; 3], direction: [0.0; 9] },
        encoding: Volume::ENCODING_BINARY_U8,
        data: vec![7, 9],
        ..Default::default()
    };
    let bytes = encode(&volume).unwrap();
    assert_eq!(&bytes[bytes.len() - 6..], &[2, 0, 0, 0, 7, 9]);
    assert_eq!(decode::<Volume>(&bytes).unwrap(), volume);
    // f64 arrays are 8-aligned relative to the body start (after the 4-byte header).
    let g = encode(&volume.geometry).unwrap();
    assert_eq!(g.len(), 4 + 12 + 4 + 8 * 15);
}

#[test]
fn decode_rejects_bad_bytes_with_the_type_named() {
    let bytes = encode(&Header::default()).unwrap();
    for bad in [&bytes[..2], &bytes[..9]] {
        let e = decode::<Header>(bad).unwrap_err().to_string();
        assert!(e.contains("std_msgs/msg/Header"), "{e}");
    }
    let mut big_endian = bytes.clone();
    big_endian[1] = 0;
    assert!(decode::<Header>(&big_endian).unwrap_err().to_string().contains("not CDR little-endian"));
    let mut trailing = bytes.clone();
    trailing.extend_from_slice(&[0; 8]);
    assert!(decode::<Header>(&trailing).unwrap_err().to_string().contains("left over"));
    // A forged sequence length far beyond the data fails instead of allocating.
    let mut forged = encode(&Chunk::default()).unwrap();
    let n = forged.len();
    forged[n - 4..].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(decode::<Chunk>(&forged).is_err());
}

#[test]
fn content_hash_ignores_the_header_and_sees_the_data() {
    let mut a = TriangleMesh { vertices: vec![0.0, 1.0, 2.0], ..Default::default() };
    let mut b = a.clone();
    b.header.run_id = "another run".into();
    b.header.provenance.node = "another node".into();
    assert_eq!(content_hash(&a).unwrap(), content_hash(&b).unwrap());
    b.vertices[2] = 2.0 + f64::EPSILON * 2.0;
    assert_ne!(content_hash(&a).unwrap(), content_hash(&b).unwrap());
    seal(&mut a).unwrap();
    assert_eq!(a.header.provenance.content_hash.len(), 64);
    assert_eq!(a.header.provenance.content_hash, content_hash(&a).unwrap());
    // How long a step took is not content.
    let mut m = MedialModel::default();
    let before = content_hash(&m).unwrap();
    m.outcome.duration_s = 12.5;
    assert_eq!(content_hash(&m).unwrap(), before);
    m.outcome.ok = true;
    assert_ne!(content_hash(&m).unwrap(), before);
    // SHA-256 of "abc" (FIPS 180-2 example).
    assert_eq!(sha256_hex(b"abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

#[test]
fn ros2msg_schema_appends_each_dependency_once_depth_first() {
    let schema = ros2msg_schema("valvetrack_msgs/msg/Volume").unwrap();
    assert!(schema.starts_with(definition_text("valvetrack_msgs/Volume").unwrap().trim_end()));
    let sections: Vec<&str> = schema.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
    assert_eq!(
        sections,
        [
            "valvetrack_msgs/CaseHeader",
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "valvetrack_msgs/Provenance",
            "valvetrack_msgs/VolumeGeometry"
        ]
    );
    assert_eq!(schema.lines().filter(|l| *l == "=".repeat(80)).count(), sections.len());
    assert!(ros2msg_schema("valvetrack_msgs/msg/Nothing").is_err());
}

#[test]
fn the_standard_marker_types_agree_with_their_files_and_every_file_has_a_type() {
    let checked: BTreeSet<String> = [
        agrees_with_file::<Duration>(),
        agrees_with_file::<ColorRGBA>(),
        agrees_with_file::<Quaternion>(),
        agrees_with_file::<Pose>(),
        agrees_with_file::<CompressedImage>(),
        agrees_with_file::<UVCoordinate>(),
        agrees_with_file::<MeshFile>(),
        agrees_with_file::<Marker>(),
    ]
    .into_iter()
    .collect();
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("ros_std");
    let mut files = BTreeSet::new();
    for package in std::fs::read_dir(&root).unwrap().map(|e| e.unwrap().path()).filter(|p| p.is_dir()) {
        for file in std::fs::read_dir(package.join("msg")).unwrap().map(|e| e.unwrap().path()) {
            let name = format!(
                "{}/{}",
                package.file_name().unwrap().to_string_lossy(),
                file.file_stem().unwrap().to_string_lossy()
            );
            assert_eq!(definition_text(&name).unwrap(), std::fs::read_to_string(&file).unwrap(), "{name}");
            files.insert(name);
        }
    }
    assert_eq!(checked, files, "every ros_std file needs a Rust type and the reverse");
    let quaternion = parse(definition_text("geometry_msgs/Quaternion").unwrap(), "geometry_msgs").unwrap();
    assert_eq!(quaternion.defaults.last(), Some(&("w".to_string(), "1".to_string())));
    assert_eq!(Marker::TRIANGLE_LIST, 11);
    assert_eq!(Marker::fields()[3], ("type", "int32".to_string()));
}

#[test]
fn marker_schema_and_cdr_layout() {
    let schema = ros2msg_schema(Marker::TYPE_NAME).unwrap();
    let sections: Vec<&str> = schema.lines().filter_map(|l| l.strip_prefix("MSG: ")).collect();
    assert_eq!(
        sections,
        [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/Vector3",
            "std_msgs/ColorRGBA",
            "builtin_interfaces/Duration",
            "sensor_msgs/CompressedImage",
            "visualization_msgs/UVCoordinate",
            "visualization_msgs/MeshFile"
        ]
    );
    // One point and one colour: the sequence lengths and values at their CDR offsets.
    let marker = Marker {
        r#type: Marker::TRIANGLE_LIST,
        points: vec![Point { x: 1.5, y: 0.0, z: 0.0 }],
        colors: vec![ColorRGBA { r: 0.25, g: 0.5, b: 0.75, a: 1.0 }],
        ..Default::default()
    };
    let bytes = encode(&marker).unwrap();
    assert_eq!(decode::<Marker>(&bytes).unwrap(), marker);
    // Body offsets: header sec, nanosec, frame_id "" (length, NUL) to 13, pad → ns at 16 (to 21),
    // pad → id 24, type 28, action 32; pose (7 f64, 8-aligned) 40; scale 96; colour 120;
    // lifetime 136; frame_locked 144, pad → points length 148, point 152; colours length 176, r 180.
    let body = &bytes[4..];
    assert_eq!(u32::from_le_bytes(body[28..32].try_into().unwrap()), 11);
    assert_eq!(u32::from_le_bytes(body[148..152].try_into().unwrap()), 1);
    assert_eq!(f64::from_le_bytes(body[152..160].try_into().unwrap()), 1.5);
    assert_eq!(u32::from_le_bytes(body[176..180].try_into().unwrap()), 1);
    assert_eq!(f32::from_le_bytes(body[180..184].try_into().unwrap()), 0.25);
}
