//! The launch file's `security:` switch: read and checked like the other keys; a secured graph is
//! refused before any node starts while RustDDS cannot decrypt secured data (issue 9).

use std::path::Path;
use std::sync::Arc;

use vt_keystore::{EnclaveOptions, InitOptions, Keystore};
use vt_launch::{CaptureSink, Graph, GraphOptions, LaunchError, LaunchFile, SecuritySpec, SecurityStrategy};

fn graph_text(security: &str) -> String {
    format!(
        "name: test\ndomain_id: 17\nnamespace: /vt\nstop_timeout_s: 0.5\n{security}nodes:\n  \
         - {{name: ingest, node: ingest}}\n  - {{name: strain, node: strain}}\n"
    )
}

fn fake_nodes() -> tempfile::TempDir {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    for binary in ["vt-ingest", "vt-strain"] {
        let path = dir.path().join(binary);
        std::fs::write(&path, "#!/bin/sh\nexit 0\n").unwrap();
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    dir
}

fn start(file: &LaunchFile, nodes: &Path, sink: &Arc<CaptureSink>) -> Result<Graph, LaunchError> {
    Graph::start(file, GraphOptions { sink: sink.clone(), node_dir: Some(nodes.to_path_buf()), ..Default::default() })
}

#[test]
fn the_security_key_is_read_and_checked() {
    let file = LaunchFile::from_str(&graph_text("security: {keystore: /labkeys}\n"), "t.yaml").unwrap();
    assert_eq!(file.security, Some(SecuritySpec::enforce(Path::new("/labkeys"))));
    let text = graph_text("security: {keystore: k, strategy: permissive}\n");
    let file = LaunchFile::from_str(&text, "t.yaml").unwrap();
    assert_eq!(file.security.unwrap().strategy, SecurityStrategy::Permissive);
    assert_eq!(LaunchFile::from_str(&graph_text(""), "t.yaml").unwrap().security, None, "unsecured by default");
    for (bad, expected) in [
        ("security: {keystore: k, strict: true}\n", "security: unknown field `strict`"),
        ("security: {keystore: k, strategy: always}\n", "security.strategy: unknown variant `always`"),
        ("security: {strategy: enforce}\n", "missing field `keystore`"),
        ("security: {keystore: \"\"}\n", "security.keystore is empty"),
    ] {
        let err = LaunchFile::from_str(&graph_text(bad), "t.yaml").unwrap_err().to_string();
        assert!(err.starts_with("t.yaml") && err.contains(expected), "{bad}: {err}");
    }
}

#[test]
fn a_secured_graph_is_refused_before_any_node_starts() {
    let keys = tempfile::tempdir().unwrap();
    let keystore = Keystore::init(keys.path(), &InitOptions::default()).unwrap();
    for enclave in ["/vt/ingest", "/vt/strain"] {
        keystore.create_enclave(enclave, &EnclaveOptions::default()).unwrap();
    }
    let nodes = fake_nodes();
    let mut file = LaunchFile::from_str(&graph_text(""), "t.yaml").unwrap();
    file.security = Some(SecuritySpec::enforce(keys.path()));
    let sink = CaptureSink::new();
    let err = start(&file, nodes.path(), &sink).err().unwrap().to_string();
    assert!(err.contains("DDS Security is not available yet") && err.contains("RustDDS 0.15.1"), "{err}");
    assert!(sink.lines().is_empty(), "a node started: {:?}", sink.lines());
}
