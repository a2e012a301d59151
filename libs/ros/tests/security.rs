//! DDS Security on real RustDDS participants: tampered, foreign, expired, not-yet-valid and missing enclaves
//! are refused with the file named — by our check and, for the tampered permissions, by RustDDS itself;
//! Permissive without files runs unsecured.

mod common;

use std::path::Path;

use common::{args, options};
use vt_keystore::{time::now_unix, Domains, EnclaveOptions, InitOptions, Keystore};
use vt_launch::NodeKind;
use vt_ros::{NodeRuntime, RuntimeOptions, SecurityOptions};

fn lab(dir: &Path, enclaves: &[&str]) -> Keystore {
    let keystore = Keystore::init(dir, &InitOptions::default()).unwrap();
    for enclave in enclaves {
        keystore.create_enclave(enclave, &EnclaveOptions::default()).unwrap();
    }
    keystore
}

fn secured(domain: u16, keystore: &Path) -> RuntimeOptions {
    let mut options = options(domain);
    options.security = Some(SecurityOptions::enforce(keystore));
    options
}

async fn node(kind: NodeKind, name: &str, ns: &str, options: RuntimeOptions) -> NodeRuntime {
    NodeRuntime::start_with(kind.name(), args(kind, name, ns), options).await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tampered_foreign_and_expired_enclaves_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let ks = tmp.path();
    let keystore = lab(ks, &["/bad/tampered", "/bad/foreign"]);
    let start_secured = |name: &'static str| {
        let options = secured(215, ks);
        async move { NodeRuntime::start_with("medial", args(NodeKind::Medial, name, "/bad"), options).await }
    };

    // Tampered permissions: one more allowed topic in the signed document.
    let dir = ks.join("enclaves/bad/tampered");
    let p7s = dir.join("permissions.p7s");
    let signed = std::fs::read_to_string(&p7s).unwrap();
    std::fs::write(&p7s, signed.replacen("<topic>rt/*</topic>", "<topic>rt/*</topic><topic>*</topic>", 1)).unwrap();
    let err = start_secured("tampered").await.err().unwrap().to_string();
    assert!(
        err.contains("/bad/tampered") && err.contains("permissions.p7s") && err.contains("does not verify"),
        "{err}"
    );
    // RustDDS refuses the same files on its own.
    let files = rustdds::DomainParticipantSecurityConfigFiles::with_ros_default_names(&dir, String::new());
    let built = rustdds::DomainParticipantBuilder::new(215).builtin_security(files).build();
    let rustdds_err = format!("{:?}", built.err().expect("RustDDS accepted tampered permissions"));
    eprintln!("RustDDS on the tampered permissions: {rustdds_err}");

    // A certificate from another lab's CA.
    let other = tempfile::tempdir().unwrap();
    lab(other.path(), &["/bad/foreign"]);
    std::fs::copy(other.path().join("enclaves/bad/foreign/cert.pem"), ks.join("enclaves/bad/foreign/cert.pem"))
        .unwrap();
    let err = start_secured("foreign").await.err().unwrap().to_string();
    assert!(err.contains("cert.pem") && err.contains("not issued by"), "{err}");

    // Expired nine days ago; and one not valid before tomorrow.
    let now = now_unix();
    let old = EnclaveOptions { not_before: now - 10 * 86_400, days: 1, domains: Domains::All };
    keystore.create_enclave("/bad/expired", &old).unwrap();
    let err = start_secured("expired").await.err().unwrap().to_string();
    assert!(err.contains("/bad/expired") && err.contains("cert.pem") && err.contains("expired on"), "{err}");
    let early = EnclaveOptions { not_before: now + 86_400, days: 30, domains: Domains::All };
    keystore.create_enclave("/bad/early", &early).unwrap();
    let err = start_secured("early").await.err().unwrap().to_string();
    assert!(err.contains("not valid before"), "{err}");

    // Missing: an error when enforced; unsecured with a warning when permissive.
    let err = start_secured("absent").await.err().unwrap().to_string();
    assert!(err.contains("enclaves/bad/absent") && err.contains("missing"), "{err}");
    let mut permissive = secured(215, ks);
    permissive.security.as_mut().unwrap().strategy = vt_ros::SecurityStrategy::Permissive;
    let runtime = node(NodeKind::Medial, "absent", "/bad", permissive).await;
    assert_eq!(runtime.enclave(), None);
}
