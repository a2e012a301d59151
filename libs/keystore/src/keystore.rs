//! Making a keystore and its enclaves, and checking an enclave before it is used.

use std::fs;
use std::os::unix::fs::{DirBuilderExt, PermissionsExt};
use std::path::{Path, PathBuf};

use openssl::pkey::{PKey, Private};
use openssl::x509::X509;

use crate::documents::{first_grant, governance_xml, permissions_xml, Domains};
use crate::error::{crypto, KeystoreError};
use crate::smime;
use crate::time::{now_unix, parse_xsd};
use crate::x509::{
    check_time, check_window, new_ca, new_identity, new_key, read_cert, read_file, read_key, subject_text, Validity,
};

/// The files an enclave directory holds (the names ROS 2's rmw_dds_common looks for, plus permissions.xml).
pub const ENCLAVE_FILES: [&str; 7] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.xml",
    "permissions.p7s",
];

/// The files DDS needs (permissions.xml is the readable copy only).
const REQUIRED: [&str; 6] =
    ["identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem", "governance.p7s", "permissions.p7s"];

const CA_NAME: &str = "valvetrack keystore CA";

/// How `keystore init` makes the CA and the governance.
#[derive(Clone, Debug)]
pub struct InitOptions {
    /// Unix seconds.
    pub not_before: i64,
    pub days: u32,
    pub domains: Domains,
}

impl Default for InitOptions {
    /// Ten years from now, every domain.
    fn default() -> InitOptions {
        InitOptions { not_before: now_unix(), days: 3650, domains: Domains::All }
    }
}

/// How `keystore create-enclave` makes an enclave.
#[derive(Clone, Debug)]
pub struct EnclaveOptions {
    /// Unix seconds; the certificate and the grant start here.
    pub not_before: i64,
    pub days: u32,
    pub domains: Domains,
}

impl Default for EnclaveOptions {
    /// One year from now, every domain.
    fn default() -> EnclaveOptions {
        EnclaveOptions { not_before: now_unix(), days: 365, domains: Domains::All }
    }
}

/// A keystore directory.
#[derive(Clone, Debug)]
pub struct Keystore {
    root: PathBuf,
}

impl Keystore {
    /// Makes a new keystore: the CA (identity and permissions CA are the same certificate, as SROS2 makes them)
    /// and the signed governance. Refuses a directory that already holds a keystore.
    pub fn init(root: &Path, options: &InitOptions) -> Result<Keystore, KeystoreError> {
        let keystore = Keystore { root: root.to_path_buf() };
        for existing in [keystore.public("ca.cert.pem"), keystore.private("ca.key.pem"), keystore.governance_p7s()] {
            if existing.exists() {
                return Err(KeystoreError::AlreadyExists { path: root.into(), found: existing });
            }
        }
        make_dir(&root.join("public"), 0o755)?;
        make_dir(&root.join("private"), 0o700)?;
        make_dir(&root.join("enclaves"), 0o755)?;
        let key = new_key()?;
        let cert = new_ca(&key, CA_NAME, Validity::days_from(options.not_before, options.days))?;
        let cert_pem = cert.to_pem().map_err(crypto("encode the CA certificate"))?;
        let key_pem = key.private_key_to_pem_pkcs8().map_err(crypto("encode the CA key"))?;
        for name in ["ca", "identity_ca", "permissions_ca"] {
            write(&keystore.public(&format!("{name}.cert.pem")), &cert_pem, "the CA certificate", 0o644)?;
            write(&keystore.private(&format!("{name}.key.pem")), &key_pem, "the CA private key", 0o600)?;
        }
        let governance = governance_xml(&options.domains);
        write(&root.join("enclaves/governance.xml"), governance.as_bytes(), "the governance", 0o644)?;
        let signed = smime::sign(governance.as_bytes(), &cert, &key)?;
        write(&keystore.governance_p7s(), &signed, "the signed governance", 0o644)?;
        Ok(keystore)
    }

    /// An existing keystore (its CA certificates must be there).
    pub fn open(root: &Path) -> Result<Keystore, KeystoreError> {
        let keystore = Keystore { root: root.to_path_buf() };
        read_cert(&keystore.public("identity_ca.cert.pem"), "the identity CA certificate")?;
        read_cert(&keystore.public("permissions_ca.cert.pem"), "the permissions CA certificate")?;
        Ok(keystore)
    }

    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Makes (or remakes) the enclave: a new key, an identity certificate `CN=<enclave>` from the identity
    /// CA, the permissions for that subject signed by the permissions CA, and copies of the CA certificates
    /// and the signed governance. Returns the enclave directory.
    pub fn create_enclave(&self, enclave: &str, options: &EnclaveOptions) -> Result<PathBuf, KeystoreError> {
        let dir = enclave_dir(&self.root, enclave)?;
        let identity_ca_path = self.public("identity_ca.cert.pem");
        let permissions_ca_path = self.public("permissions_ca.cert.pem");
        let identity_ca = read_cert(&identity_ca_path, "the identity CA certificate")?;
        let identity_key = read_key(&self.private("identity_ca.key.pem"), "the identity CA private key")?;
        let permissions_ca = read_cert(&permissions_ca_path, "the permissions CA certificate")?;
        let permissions_key = read_key(&self.private("permissions_ca.key.pem"), "the permissions CA private key")?;
        let governance = read_file(&self.governance_p7s(), "the signed governance")?;
        let validity = Validity::days_from(options.not_before, options.days);

        let key = new_key()?;
        let cert = new_identity(&key, enclave, validity, &identity_ca, &identity_key)?;
        let permissions = permissions_xml(enclave, &subject_text(&cert), validity, &options.domains);
        let signed = smime::sign(permissions.as_bytes(), &permissions_ca, &permissions_key)?;

        make_dir(&dir, 0o700)?;
        let pem = |c: &X509| c.to_pem().map_err(crypto("encode a certificate"));
        write(&dir.join("key.pem"), &private_pem(&key)?, "the enclave private key", 0o600)?;
        write(&dir.join("cert.pem"), &pem(&cert)?, "the enclave certificate", 0o644)?;
        write(&dir.join("identity_ca.cert.pem"), &pem(&identity_ca)?, "the identity CA certificate", 0o644)?;
        write(&dir.join("permissions_ca.cert.pem"), &pem(&permissions_ca)?, "the permissions CA certificate", 0o644)?;
        write(&dir.join("governance.p7s"), &governance, "the signed governance", 0o644)?;
        write(&dir.join("permissions.xml"), permissions.as_bytes(), "the permissions", 0o644)?;
        write(&dir.join("permissions.p7s"), &signed, "the signed permissions", 0o644)?;
        Ok(dir)
    }

    fn public(&self, name: &str) -> PathBuf {
        self.root.join("public").join(name)
    }

    fn private(&self, name: &str) -> PathBuf {
        self.root.join("private").join(name)
    }

    fn governance_p7s(&self) -> PathBuf {
        self.root.join("enclaves/governance.p7s")
    }
}

/// `KEYSTORE/enclaves/<enclave without its leading slash>`; the enclave must be an absolute ROS name.
pub fn enclave_dir(keystore: &Path, enclave: &str) -> Result<PathBuf, KeystoreError> {
    let bad = |rule: &'static str| KeystoreError::BadEnclaveName { name: enclave.to_string(), rule };
    let relative = enclave.strip_prefix('/').ok_or_else(|| bad("must start with `/` (a fully qualified name)"))?;
    if relative.is_empty() {
        return Err(bad("must name at least one level below `/`"));
    }
    for part in relative.split('/') {
        let ok_chars = part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if part.is_empty() || !ok_chars || part.starts_with(|c: char| c.is_ascii_digit()) {
            return Err(bad("each level must be letters, digits and `_`, not start with a digit, and not be empty"));
        }
    }
    Ok(keystore.join("enclaves").join(relative))
}

/// The required files missing from an enclave directory (for ROS_SECURITY_STRATEGY=Permissive).
pub fn missing_files(dir: &Path) -> Vec<PathBuf> {
    REQUIRED.iter().map(|name| dir.join(name)).filter(|p| !p.is_file()).collect()
}

/// What a checked enclave holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EnclaveStatus {
    pub dir: PathBuf,
    /// The certificate subject, `CN=<enclave>`.
    pub subject: String,
    /// Unix seconds: the earliest end of the certificate, the CAs and the grant.
    pub valid_until: i64,
}

/// Checks the enclave's files at `now` (Unix seconds): present and readable, parsed, within their validity,
/// the certificate issued by the identity CA and matching the key, governance and permissions signed by the
/// permissions CA, and the grant for the certificate's subject and valid now. The first problem is the error.
pub fn check_enclave(keystore: &Path, enclave: &str, now: i64) -> Result<EnclaveStatus, KeystoreError> {
    let dir = enclave_dir(keystore, enclave)?;
    if !dir.is_dir() {
        return Err(KeystoreError::Missing { path: dir, what: "the enclave directory" });
    }
    let file = |name: &str| dir.join(name);
    for name in REQUIRED {
        read_file(&file(name), "an enclave file")?;
    }
    let identity_ca_path = file("identity_ca.cert.pem");
    let identity_ca = read_cert(&identity_ca_path, "the identity CA certificate")?;
    check_time(&identity_ca, &identity_ca_path, "the identity CA certificate", now)?;
    let cert_path = file("cert.pem");
    let cert = read_cert(&cert_path, "the enclave certificate")?;
    check_time(&cert, &cert_path, "the enclave certificate", now)?;
    let ca_key = identity_ca.public_key().map_err(crypto("read the identity CA's public key"))?;
    if !cert.verify(&ca_key).unwrap_or(false) {
        return Err(KeystoreError::NotIssuedBy {
            path: cert_path,
            what: "the enclave certificate",
            ca: identity_ca_path,
        });
    }
    let key_path = file("key.pem");
    let key = read_key(&key_path, "the enclave private key")?;
    let cert_key = cert.public_key().map_err(crypto("read the certificate's public key"))?;
    if !cert_key.public_eq(&key) {
        return Err(KeystoreError::KeyMismatch { path: key_path, cert: cert_path });
    }
    let permissions_ca_path = file("permissions_ca.cert.pem");
    let permissions_ca = read_cert(&permissions_ca_path, "the permissions CA certificate")?;
    check_time(&permissions_ca, &permissions_ca_path, "the permissions CA certificate", now)?;
    smime::verify(&file("governance.p7s"), "the governance", &permissions_ca_path, &permissions_ca)?;
    let permissions_path = file("permissions.p7s");
    let xml = smime::verify(&permissions_path, "the permissions", &permissions_ca_path, &permissions_ca)?;
    check_readable_copy(&file("permissions.xml"), &xml)?;
    let grant_validity = check_grant(&permissions_path, &xml, &subject_text(&cert), now)?;
    let ends =
        [crate::x509::cert_validity(&cert, &cert_path, "the enclave certificate")?.not_after, grant_validity.not_after];
    let ca_ends = [
        crate::x509::cert_validity(&identity_ca, &identity_ca_path, "the identity CA certificate")?.not_after,
        crate::x509::cert_validity(&permissions_ca, &permissions_ca_path, "the permissions CA certificate")?.not_after,
    ];
    let valid_until = ends.into_iter().chain(ca_ends).min().unwrap_or(now);
    Ok(EnclaveStatus { dir, subject: subject_text(&cert), valid_until })
}

/// permissions.xml, when there, must be the document permissions.p7s signs (an edit of the readable copy is
/// not in force: say so rather than let it look as if it were).
fn check_readable_copy(path: &Path, signed: &[u8]) -> Result<(), KeystoreError> {
    let copy = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(source) => return Err(KeystoreError::Read { path: path.into(), what: "the permissions", source }),
    };
    let strip = |b: &[u8]| b.iter().copied().filter(|&c| c != b'\r').collect::<Vec<u8>>();
    if strip(&copy) != strip(signed) {
        return Err(KeystoreError::Parse {
            path: path.into(),
            what: "the permissions",
            message: "differs from the document permissions.p7s signs (edits take effect only when signed: run \
                      `valvetrack keystore create-enclave` again)"
                .to_string(),
        });
    }
    Ok(())
}

/// The grant's subject equals the certificate's and its validity contains `now`.
fn check_grant(path: &Path, xml: &[u8], subject: &str, now: i64) -> Result<Validity, KeystoreError> {
    let what = "the permissions";
    let parse = |message: String| KeystoreError::Parse { path: path.into(), what, message };
    let text = std::str::from_utf8(xml).map_err(|e| parse(format!("not UTF-8: {e}")))?;
    let grant = first_grant(text).ok_or_else(|| parse("no grant with subject_name and validity".into()))?;
    let squash = |s: &str| s.split(',').map(str::trim).collect::<Vec<_>>().join(",");
    if squash(&grant.subject) != squash(subject) {
        return Err(KeystoreError::SubjectMismatch {
            path: path.into(),
            permissions: grant.subject,
            certificate: subject.to_string(),
        });
    }
    let time = |t: &str| parse_xsd(t).ok_or_else(|| parse(format!("validity time `{t}` is not YYYY-MM-DDTHH:MM:SS")));
    let validity = Validity { not_before: time(&grant.not_before)?, not_after: time(&grant.not_after)? };
    check_window(validity, path, "the permissions grant", now)?;
    Ok(validity)
}

fn private_pem(key: &PKey<Private>) -> Result<Vec<u8>, KeystoreError> {
    key.private_key_to_pem_pkcs8().map_err(crypto("encode the private key"))
}

fn make_dir(dir: &Path, mode: u32) -> Result<(), KeystoreError> {
    let write_error = |source| KeystoreError::Write { path: dir.into(), what: "the directory", source };
    fs::DirBuilder::new().recursive(true).mode(mode).create(dir).map_err(write_error)?;
    fs::set_permissions(dir, fs::Permissions::from_mode(mode)).map_err(write_error)
}

/// Atomically (vt-atomic-file), then the mode; private keys live in 0700 directories, so the moment between
/// the rename and the chmod exposes nothing to other users.
fn write(path: &Path, bytes: &[u8], what: &'static str, mode: u32) -> Result<(), KeystoreError> {
    let write_error = |source| KeystoreError::Write { path: path.into(), what, source };
    vt_atomic_file::write_bytes(path, bytes).map_err(write_error)?;
    fs::set_permissions(path, fs::Permissions::from_mode(mode)).map_err(write_error)
}
