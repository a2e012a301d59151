//! Keystores made here are read back with openssl and with the checks the nodes run.

use std::path::Path;

use openssl::pkey::PKey;
use openssl::x509::X509;

use crate::time::now_unix;
use crate::*;

const DAY: i64 = 86_400;

fn keystore(dir: &Path) -> Keystore {
    Keystore::init(dir, &InitOptions::default()).unwrap()
}

fn enclave(ks: &Keystore, name: &str, not_before: i64, days: u32) -> std::path::PathBuf {
    ks.create_enclave(name, &EnclaveOptions { not_before, days, domains: Domains::Ids(vec![0, 42]) }).unwrap()
}

#[test]
fn generated_files_parse_and_verify() {
    let tmp = tempfile::tempdir().unwrap();
    let ks = keystore(tmp.path());
    let start = now_unix() - 60;
    let dir = enclave(&ks, "/vt/ingest", start, 30);
    assert_eq!(dir, tmp.path().join("enclaves/vt/ingest"));

    let read = |p: &Path| std::fs::read(p).unwrap();
    let ca = X509::from_pem(&read(&tmp.path().join("public/ca.cert.pem"))).unwrap();
    for name in ["identity_ca", "permissions_ca"] {
        assert_eq!(read(&tmp.path().join(format!("public/{name}.cert.pem"))), ca.to_pem().unwrap());
        PKey::private_key_from_pem(&read(&tmp.path().join(format!("private/{name}.key.pem")))).unwrap();
    }
    let cert = X509::from_pem(&read(&dir.join("cert.pem"))).unwrap();
    let key = PKey::private_key_from_pem(&read(&dir.join("key.pem"))).unwrap();
    assert!(cert.public_key().unwrap().public_eq(&key));
    assert!(cert.verify(&ca.public_key().unwrap()).unwrap(), "issued by the identity CA");
    assert_eq!(subject_text(&cert), "CN=/vt/ingest");
    let validity = cert_validity(&cert, &dir, "cert").unwrap();
    assert_eq!(validity, Validity { not_before: start, not_after: start + 30 * DAY });

    let ca_path = dir.join("permissions_ca.cert.pem");
    let permissions = verify_document(&dir.join("permissions.p7s"), "p", &ca_path, &ca).unwrap();
    let permissions = String::from_utf8(permissions).unwrap().replace('\r', "");
    assert_eq!(permissions, String::from_utf8(read(&dir.join("permissions.xml"))).unwrap());
    let grant = first_grant(&permissions).unwrap();
    assert_eq!(grant.subject, subject_text(&cert), "the grant is for the certificate's subject");
    assert_eq!(time::parse_xsd(&grant.not_before), Some(start));
    assert_eq!(time::parse_xsd(&grant.not_after), Some(start + 30 * DAY));
    assert!(permissions.contains("<id>42</id>"));
    let governance = verify_document(&dir.join("governance.p7s"), "g", &ca_path, &ca).unwrap();
    let governance = String::from_utf8(governance).unwrap().replace('\r', "");
    assert_eq!(governance, String::from_utf8(read(&tmp.path().join("enclaves/governance.xml"))).unwrap());
    assert!(governance.contains("<allow_unauthenticated_participants>false<"));

    let status = check_enclave(tmp.path(), "/vt/ingest", now_unix()).unwrap();
    assert_eq!(status.subject, "CN=/vt/ingest");
    assert_eq!(status.valid_until, start + 30 * DAY);

    use std::os::unix::fs::PermissionsExt;
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&dir.join("key.pem")), 0o600);
    assert_eq!(mode(&tmp.path().join("private")), 0o700);
}

#[test]
fn tampered_permissions_fail_verification() {
    let tmp = tempfile::tempdir().unwrap();
    let ks = keystore(tmp.path());
    let dir = enclave(&ks, "/vt/strain", now_unix() - 60, 30);
    let p7s = dir.join("permissions.p7s");
    let original = std::fs::read_to_string(&p7s).unwrap();
    // Widen the grant inside the signed document: one more allowed topic.
    let tampered = original.replacen("<topic>rt/*</topic>", "<topic>rt/*</topic><topic>*</topic>", 1);
    assert_ne!(tampered, original);
    std::fs::write(&p7s, tampered).unwrap();
    let err = check_enclave(tmp.path(), "/vt/strain", now_unix()).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, KeystoreError::BadSignature { .. }), "{text}");
    assert!(text.contains("permissions.p7s") && text.contains("does not verify"), "{text}");

    // The readable copy edited instead: refused too (it is not what DDS would use).
    std::fs::write(&p7s, original).unwrap();
    let xml = dir.join("permissions.xml");
    let edited = std::fs::read_to_string(&xml).unwrap().replace("DENY", "ALLOW");
    std::fs::write(&xml, edited).unwrap();
    let text = check_enclave(tmp.path(), "/vt/strain", now_unix()).unwrap_err().to_string();
    assert!(text.contains("permissions.xml") && text.contains("differs"), "{text}");
}

#[test]
fn permissions_signed_by_another_keystore_are_refused() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let (ka, kb) = (keystore(a.path()), keystore(b.path()));
    let now = now_unix();
    let da = enclave(&ka, "/vt/medial", now - 60, 30);
    let db = enclave(&kb, "/vt/medial", now - 60, 30);
    std::fs::copy(db.join("permissions.p7s"), da.join("permissions.p7s")).unwrap();
    std::fs::copy(db.join("permissions.xml"), da.join("permissions.xml")).unwrap();
    let text = check_enclave(a.path(), "/vt/medial", now).unwrap_err().to_string();
    assert!(text.contains("permissions.p7s") && text.contains("does not verify"), "{text}");
    // A foreign certificate (another identity CA) is refused by name.
    let dc = enclave(&ka, "/vt/medial", now - 60, 30);
    std::fs::copy(db.join("cert.pem"), dc.join("cert.pem")).unwrap();
    let text = check_enclave(a.path(), "/vt/medial", now).unwrap_err().to_string();
    assert!(text.contains("cert.pem") && text.contains("not issued by"), "{text}");
}

#[test]
fn expired_and_not_yet_valid_enclaves_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let ks = keystore(tmp.path());
    let now = now_unix();
    enclave(&ks, "/old/node", now - 10 * DAY, 1);
    let err = check_enclave(tmp.path(), "/old/node", now).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, KeystoreError::Expired { .. }), "{text}");
    assert!(text.contains("cert.pem") && text.contains("expired on"), "{text}");
    assert!(text.contains(&format!("{}Z", time::format_xsd(now - 9 * DAY))), "{text}");

    enclave(&ks, "/new/node", now + DAY, 30);
    let text = check_enclave(tmp.path(), "/new/node", now).unwrap_err().to_string();
    assert!(text.contains("cert.pem") && text.contains("not valid before"), "{text}");
    // One day later it is fine.
    check_enclave(tmp.path(), "/new/node", now + DAY + 1).unwrap();
    // And expires at its end.
    let text = check_enclave(tmp.path(), "/new/node", now + 31 * DAY).unwrap_err().to_string();
    assert!(text.contains("expired"), "{text}");
}

#[test]
fn missing_files_and_bad_names_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    let ks = keystore(tmp.path());
    let dir = enclave(&ks, "/vt/fesim", now_unix() - 60, 30);
    assert!(missing_files(&dir).is_empty());
    std::fs::remove_file(dir.join("key.pem")).unwrap();
    assert_eq!(missing_files(&dir), vec![dir.join("key.pem")]);
    let text = check_enclave(tmp.path(), "/vt/fesim", now_unix()).unwrap_err().to_string();
    assert!(text.contains("key.pem") && text.contains("missing"), "{text}");
    let text = check_enclave(tmp.path(), "/vt/nothere", now_unix()).unwrap_err().to_string();
    assert!(text.contains("enclaves/vt/nothere") && text.contains("enclave directory is missing"), "{text}");
    for bad in ["vt/a", "/", "/vt//a", "/vt/../x", "/vt/a-b", "/1a"] {
        assert!(matches!(enclave_dir(tmp.path(), bad), Err(KeystoreError::BadEnclaveName { .. })), "{bad}");
    }
    let text = Keystore::init(tmp.path(), &InitOptions::default()).unwrap_err().to_string();
    assert!(text.contains("already there"), "{text}");
}
