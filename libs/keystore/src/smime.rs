//! S/MIME signing and verification of the governance and permissions documents (DDS Security §9.4.1.2:
//! multipart/signed, SignedData with the signer's certificate included, text mode), the form `openssl smime
//! -sign -text` and SROS2 write and RustDDS reads.

use std::path::Path;

use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::pkey::{PKey, Private};
use openssl::stack::Stack;
use openssl::x509::store::X509StoreBuilder;
use openssl::x509::X509;

use crate::error::{crypto, KeystoreError};

/// The S/MIME text of `document` signed by the CA.
pub fn sign(document: &[u8], ca_cert: &X509, ca_key: &PKey<Private>) -> Result<Vec<u8>, KeystoreError> {
    let flags = Pkcs7Flags::DETACHED | Pkcs7Flags::TEXT;
    let extra = Stack::new().map_err(crypto("make a certificate stack"))?;
    let signed = Pkcs7::sign(ca_cert, ca_key, &extra, document, flags).map_err(crypto("sign the document"))?;
    signed.to_smime(document, flags).map_err(crypto("write S/MIME"))
}

/// Verifies a signed document against the CA and returns the signed XML (without the text/plain header).
/// The signer must be the CA itself: that is how SROS2 and `keystore create-enclave` sign.
pub fn verify(path: &Path, what: &'static str, ca_path: &Path, ca_cert: &X509) -> Result<Vec<u8>, KeystoreError> {
    let bytes = crate::x509::read_file(path, what)?;
    let bad = |message: String| KeystoreError::BadSignature { path: path.into(), what, ca: ca_path.into(), message };
    let (pkcs7, content) = Pkcs7::from_smime(&bytes).map_err(|e| KeystoreError::Parse {
        path: path.into(),
        what,
        message: format!("not S/MIME: {e}"),
    })?;
    let content = content.ok_or_else(|| bad("no signed content (expected a detached multipart/signed)".into()))?;
    let mut store = X509StoreBuilder::new().map_err(crypto("make a certificate store"))?;
    store.add_cert(ca_cert.clone()).map_err(crypto("add the CA to the store"))?;
    let store = store.build();
    let certs = Stack::new().map_err(crypto("make a certificate stack"))?;
    let mut xml = Vec::new();
    pkcs7.verify(&certs, &store, Some(&content), Some(&mut xml), Pkcs7Flags::TEXT).map_err(|e| bad(e.to_string()))?;
    let signers = pkcs7.signers(&certs, Pkcs7Flags::empty()).map_err(|e| bad(format!("no signer: {e}")))?;
    let ca_der = ca_cert.to_der().map_err(crypto("encode the CA"))?;
    let by_ca = signers.iter().all(|s| s.to_der().is_ok_and(|der| der == ca_der));
    if signers.is_empty() || !by_ca {
        return Err(bad("signed by another certificate".into()));
    }
    Ok(xml)
}
