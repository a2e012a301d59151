//! The one error type of vt-keystore: every message names the file (or enclave) and what is wrong with it.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum KeystoreError {
    #[error("{path}: {what} is missing")]
    Missing { path: PathBuf, what: &'static str },

    #[error("{path}: cannot read {what}: {source}")]
    Read { path: PathBuf, what: &'static str, source: std::io::Error },

    #[error("{path}: cannot write {what}: {source}")]
    Write { path: PathBuf, what: &'static str, source: std::io::Error },

    #[error("{path}: {what} does not parse: {message}")]
    Parse { path: PathBuf, what: &'static str, message: String },

    #[error("{path}: {what} expired on {not_after} (now {now})")]
    Expired { path: PathBuf, what: &'static str, not_after: String, now: String },

    #[error("{path}: {what} is not valid before {not_before} (now {now}); check this machine's clock")]
    NotYetValid { path: PathBuf, what: &'static str, not_before: String, now: String },

    #[error("{path}: the signature of {what} does not verify against {ca}: {message}")]
    BadSignature { path: PathBuf, what: &'static str, ca: PathBuf, message: String },

    #[error("{path}: {what} is not issued by {ca}")]
    NotIssuedBy { path: PathBuf, what: &'static str, ca: PathBuf },

    #[error("{path}: the private key does not belong to the certificate {cert}")]
    KeyMismatch { path: PathBuf, cert: PathBuf },

    #[error("{path}: the permissions grant subject `{permissions}` is not the certificate's subject `{certificate}`")]
    SubjectMismatch { path: PathBuf, permissions: String, certificate: String },

    #[error("{path}: a keystore is already there (found {found}); choose an empty or new directory")]
    AlreadyExists { path: PathBuf, found: PathBuf },

    #[error("enclave `{name}`: {rule}")]
    BadEnclaveName { name: String, rule: &'static str },

    #[error("invalid {what} {value}: {rule}")]
    BadOption { what: &'static str, value: String, rule: &'static str },

    #[error("openssl: cannot {what}: {message}")]
    Crypto { what: &'static str, message: String },
}

/// Wraps an openssl error stack (key generation, signing: nothing input-dependent).
pub(crate) fn crypto(what: &'static str) -> impl FnOnce(openssl::error::ErrorStack) -> KeystoreError {
    move |e| KeystoreError::Crypto { what, message: e.to_string() }
}
