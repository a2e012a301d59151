//! The node command-line contract: parsing, defaults, type checks, and the launcher's command lines read back.

use vt_launch::{LaunchError, NodeArgs, NodeKind, ParamValue};

fn args(line: &[&str]) -> Vec<String> {
    line.iter().map(|s| s.to_string()).collect()
}

#[test]
fn parse_reads_name_namespace_remappings_and_typed_parameters() {
    let line = args(&[
        "--ros-args",
        "-r",
        "__node:=coord",
        "-r",
        "__ns:=/vt/a",
        "-r",
        "case_request:=/other/request",
        "-p",
        "cases:=[a/case.yaml, \"b c/case.yaml\"]",
        "-p",
        "max_cases_per_worker:=3",
        "-p",
        "worker_timeout_s:=2.5",
        "-p",
        "exit_when_done:=false",
        "-p",
        "out:=/tmp/out",
        "-p",
        "chunk_bytes:=65536",
    ]);
    let parsed = NodeArgs::parse(NodeKind::Coordinator, line).unwrap();
    assert_eq!(parsed.name(), "coord");
    assert_eq!(parsed.namespace(), "/vt/a");
    assert_eq!(parsed.fully_qualified_name(), "/vt/a/coord");
    assert_eq!(parsed.remappings(), &[("case_request".to_string(), "/other/request".to_string())]);
    assert_eq!(parsed.get_list("cases"), &["a/case.yaml".to_string(), "b c/case.yaml".to_string()]);
    assert_eq!(parsed.get_int("max_cases_per_worker"), 3);
    assert_eq!(parsed.get_f64("worker_timeout_s"), 2.5);
    assert!(!parsed.get_bool("exit_when_done"));
    assert_eq!(parsed.get_str("out"), "/tmp/out");
    assert_eq!(parsed.get_int("chunk_bytes"), 65536);
    // Not given: the catalogue's defaults.
    assert_eq!(parsed.get_f64("case_timeout_s"), 3600.0);
    assert_eq!(parsed.get_int("chunk_window"), 4);
    assert_eq!(parsed.get_f64("transfer_timeout_s"), 60.0);
    assert_eq!(parsed.get_str("log_level"), "info");
    assert!(parsed.get_bool("accept_requests"));
}

#[test]
fn no_arguments_gives_the_kind_name_the_root_namespace_and_every_default() {
    let parsed = NodeArgs::parse(NodeKind::Ingest, Vec::new()).unwrap();
    assert_eq!((parsed.name(), parsed.namespace()), ("ingest", "/"));
    assert_eq!(parsed.fully_qualified_name(), "/ingest");
    assert_eq!(parsed.get_str("worker_name"), "");
    assert_eq!(parsed.get_int("max_cases"), 1);
    assert_eq!(parsed.get_f64("heartbeat_period_s"), 0.5);
    assert_eq!(parsed.get_int("chunk_bytes"), 1_048_576);
    // 4 transport + 3 ingest parameters.
    assert_eq!(parsed.params().count(), 7);
    assert_eq!(NodeArgs::parse(NodeKind::Medial, Vec::new()).unwrap().params().count(), 4);
    assert_eq!(NodeArgs::parse(NodeKind::Coordinator, Vec::new()).unwrap().params().count(), 15);
    // 4 transport + path, topics, no_images, drain_timeout_s, close_after_s.
    assert_eq!(NodeArgs::parse(NodeKind::Record, Vec::new()).unwrap().params().count(), 9);
}

#[test]
fn an_int_is_accepted_for_a_double_and_quotes_are_stripped_from_strings() {
    let parsed = NodeArgs::parse(
        NodeKind::Ingest,
        args(&["--ros-args", "-p", "heartbeat_period_s:=2", "-p", "worker_name:='w 1'"]),
    )
    .unwrap();
    assert_eq!(parsed.get_f64("heartbeat_period_s"), 2.0);
    assert_eq!(parsed.get_str("worker_name"), "w 1");
}

#[test]
fn round_trip_through_the_command_line_is_exact() {
    let mut original = NodeArgs::new(NodeKind::Record);
    original.set_name("test", "rec_1").unwrap();
    original.set_namespace("test", "/vt/w2").unwrap();
    original.apply_remapping("test", "~/status", "/vt/status").unwrap();
    original.set("test", "rec_1", "path", ParamValue::Str("'quoted' at both ends'".into())).unwrap();
    let awkward = vec!["plain", "with space", "true", "1", "", "a,b", "quote\"back\\slash", "[x]", "ü", "tab\there"];
    original
        .set("test", "rec_1", "topics", ParamValue::StrList(awkward.iter().map(|s| s.to_string()).collect()))
        .unwrap();
    original.set("test", "rec_1", "no_images", ParamValue::Bool(true)).unwrap();
    original.set("test", "rec_1", "transfer_timeout_s", ParamValue::Double(0.1 + 0.2)).unwrap();
    original.set("test", "rec_1", "chunk_bytes", ParamValue::Int(-7)).unwrap();
    let line = original.to_command_line();
    let back = NodeArgs::parse(NodeKind::Record, line.clone()).unwrap();
    assert_eq!(back, original, "{line:?}");
    assert_eq!(back.get_f64("transfer_timeout_s").to_bits(), (0.1f64 + 0.2).to_bits());
    // Defaults are left out: name, namespace, one remapping and the five changed parameters.
    assert_eq!(line.len(), 1 + 2 * 3 + 2 * 5, "{line:?}");
    assert_eq!(&line[..5], &args(&["--ros-args", "-r", "__node:=rec_1", "-r", "__ns:=/vt/w2"])[..]);
    assert!(line.contains(&"no_images:=true".to_string()));
    assert!(line.contains(&"chunk_bytes:=-7".to_string()));
    assert!(line.contains(&"transfer_timeout_s:=0.30000000000000004".to_string()));

    let defaults = NodeArgs::new(NodeKind::Fesim);
    assert_eq!(defaults.to_command_line(), args(&["--ros-args", "-r", "__node:=fesim", "-r", "__ns:=/"]));
    assert_eq!(NodeArgs::parse(NodeKind::Fesim, defaults.to_command_line()).unwrap(), defaults);
}

#[test]
fn an_unknown_parameter_names_the_kind_the_parameter_and_the_known_ones() {
    let err = NodeArgs::parse(NodeKind::Strain, args(&["--ros-args", "-p", "max_cases:=2"])).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, LaunchError::UnknownParameter { .. }), "{err:?}");
    assert!(text.contains("vt-strain-node") && text.contains("(strain)") && text.contains("`max_cases`"), "{text}");
    assert!(text.contains("known parameters: chunk_bytes, chunk_window, transfer_timeout_s, log_level"), "{text}");
}

#[test]
fn values_of_the_wrong_type_are_errors_naming_the_parameter_and_the_expected_type() {
    for (param, value, expected) in [
        ("max_cases", "two", "an integer"),
        ("max_cases", "1.5", "an integer"),
        ("heartbeat_period_s", "fast", "a number"),
        ("heartbeat_period_s", "inf", "a number"),
    ] {
        let line = args(&["--ros-args", "-p", &format!("{param}:={value}")]);
        let err = NodeArgs::parse(NodeKind::Ingest, line).unwrap_err();
        let text = err.to_string();
        assert!(matches!(err, LaunchError::WrongType { .. }), "{err:?}");
        assert!(text.contains(&format!("`{param}`")) && text.contains(expected) && text.contains(value), "{text}");
    }
    let err = NodeArgs::parse(NodeKind::Coordinator, args(&["--ros-args", "-p", "exit_when_done:=yes"])).unwrap_err();
    assert!(err.to_string().contains("a bool (true or false)"), "{err}");
    for bad_list in ["a, b", "[1, 2]", "[a, [b]]"] {
        let line = args(&["--ros-args", "-p", &format!("cases:={bad_list}")]);
        let err = NodeArgs::parse(NodeKind::Coordinator, line).unwrap_err();
        assert!(err.to_string().contains("a list of strings"), "{bad_list}: {err}");
    }
}

#[test]
fn malformed_command_lines_are_errors() {
    let cases: [(&[&str], &str); 6] = [
        (&["--ros-args", "-p"], "needs a `name:=value`"),
        (&["--ros-args", "-p", "max_cases=2"], "expected `name:=value`"),
        (&["--ros-args", "--log-level", "debug"], "unknown ROS argument `--log-level`"),
        (&["extra"], "unexpected argument `extra` outside --ros-args"),
        (&["--ros-args", "-r", "__node:=9lives"], "invalid node name `9lives`"),
        (&["--ros-args", "-r", "__ns:=vt/"], "invalid namespace `vt/`"),
    ];
    for (line, message) in cases {
        let err = NodeArgs::parse(NodeKind::Ingest, args(line)).unwrap_err();
        assert!(err.to_string().contains(message), "{line:?}: {err}");
        assert!(err.to_string().starts_with("vt-ingest command line"), "{err}");
    }
    // Arguments after `--` belong to the program, and this program takes none.
    let err = NodeArgs::parse(NodeKind::Ingest, args(&["--ros-args", "--", "x"])).unwrap_err();
    assert!(err.to_string().contains("unexpected argument `x`"), "{err}");
}

#[test]
fn set_rejects_a_value_of_another_type() {
    let mut a = NodeArgs::new(NodeKind::Ingest);
    let err = a.set("here", "ingest", "max_cases", ParamValue::Double(1.0)).unwrap_err();
    assert!(err.to_string().contains("`max_cases` must be an integer"), "{err}");
    assert_eq!(a.get_int("max_cases"), 1);
}

#[test]
#[should_panic(expected = "node kind `medial` has no parameter `max_cases`")]
fn a_getter_for_a_parameter_outside_the_catalogue_is_a_programming_error() {
    NodeArgs::new(NodeKind::Medial).get_int("max_cases");
}
