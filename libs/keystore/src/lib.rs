//! vt-keystore: DDS Security keystores in the layout ROS 2's SROS2 uses, made with openssl.
//!
//! ```text
//! KEYSTORE/public/{ca,identity_ca,permissions_ca}.cert.pem      the CA certificate (one CA, as SROS2 makes it)
//! KEYSTORE/private/{ca,identity_ca,permissions_ca}.key.pem      its private key (directory 0700, files 0600)
//! KEYSTORE/enclaves/governance.{xml,p7s}                        the domain governance, signed by the permissions CA
//! KEYSTORE/enclaves/<enclave>/cert.pem, key.pem                 the enclave's identity (CN=<enclave>) and key
//!                            identity_ca.cert.pem, permissions_ca.cert.pem, governance.p7s
//!                            permissions.{xml,p7s}              what the enclave may publish and subscribe
//! ```
//!
//! An enclave is a ROS name (`/vt/ingest`); valvetrack gives each node the enclave of its fully qualified
//! name. [`check_enclave`] is what a secured node and the launcher run before DDS sees the files: every file
//! present, parsed, within its validity, issued or signed by the right CA, and the permissions' subject equal
//! to the certificate's (RustDDS itself checks no certificate dates).

mod documents;
mod error;
mod keystore;
mod smime;
pub mod time;
mod x509;

#[cfg(test)]
mod tests;

pub use documents::{first_grant, governance_xml, permissions_xml, Domains, Grant, ALLOWED_TOPICS, MAX_DOMAIN_ID};
pub use error::KeystoreError;
pub use keystore::{
    check_enclave, enclave_dir, missing_files, EnclaveOptions, EnclaveStatus, InitOptions, Keystore, ENCLAVE_FILES,
};
pub use smime::{sign as sign_document, verify as verify_document};
pub use x509::{cert_validity, read_cert, subject_text, Validity};
