//! Keys and certificates: EC P-256 keys (the only curve RustDDS's built-in plugins sign and verify with),
//! self-signed CAs and CA-issued identity certificates, and reading them back with validity checks.

use std::path::Path;

use openssl::asn1::{Asn1Integer, Asn1Time};
use openssl::bn::{BigNum, MsbOption};
use openssl::ec::{EcGroup, EcKey};
use openssl::hash::MessageDigest;
use openssl::nid::Nid;
use openssl::pkey::{PKey, Private};
use openssl::x509::extension::{BasicConstraints, KeyUsage, SubjectKeyIdentifier};
use openssl::x509::{X509Name, X509NameBuilder, X509};

use crate::error::{crypto, KeystoreError};
use crate::time::format_xsd;

/// When a certificate or grant is valid, in Unix seconds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Validity {
    pub not_before: i64,
    pub not_after: i64,
}

impl Validity {
    /// From `not_before` for `days` days.
    pub fn days_from(not_before: i64, days: u32) -> Validity {
        Validity { not_before, not_after: not_before + i64::from(days) * 86_400 }
    }
}

/// A new EC P-256 private key.
pub fn new_key() -> Result<PKey<Private>, KeystoreError> {
    let group = EcGroup::from_curve_name(Nid::X9_62_PRIME256V1).map_err(crypto("make the P-256 group"))?;
    let key = EcKey::generate(&group).map_err(crypto("generate an EC key"))?;
    PKey::from_ec_key(key).map_err(crypto("wrap the EC key"))
}

/// `CN=<common name>` as an X.509 name.
pub fn common_name(cn: &str) -> Result<X509Name, KeystoreError> {
    let mut name = X509NameBuilder::new().map_err(crypto("make a name"))?;
    name.append_entry_by_nid(Nid::COMMONNAME, cn).map_err(crypto("set the common name"))?;
    Ok(name.build())
}

/// A self-signed CA certificate (also allowed to sign S/MIME documents: the permissions CA signs the
/// governance and permissions files with its own key).
pub fn new_ca(key: &PKey<Private>, cn: &str, validity: Validity) -> Result<X509, KeystoreError> {
    let name = common_name(cn)?;
    let mut builder = base_builder(key, &name, &name, validity)?;
    let ca = BasicConstraints::new().critical().ca().build().map_err(crypto("make basicConstraints"))?;
    builder.append_extension(ca).map_err(crypto("add basicConstraints"))?;
    let usage = KeyUsage::new()
        .critical()
        .key_cert_sign()
        .crl_sign()
        .digital_signature()
        .build()
        .map_err(crypto("make keyUsage"))?;
    builder.append_extension(usage).map_err(crypto("add keyUsage"))?;
    let ski = SubjectKeyIdentifier::new().build(&builder.x509v3_context(None, None)).map_err(crypto("make the SKI"))?;
    builder.append_extension(ski).map_err(crypto("add the SKI"))?;
    builder.sign(key, MessageDigest::sha256()).map_err(crypto("self-sign the CA"))?;
    Ok(builder.build())
}

/// An identity certificate for `cn`, issued by the CA.
pub fn new_identity(
    subject_key: &PKey<Private>,
    cn: &str,
    validity: Validity,
    ca_cert: &X509,
    ca_key: &PKey<Private>,
) -> Result<X509, KeystoreError> {
    let name = common_name(cn)?;
    let mut builder = base_builder(subject_key, &name, ca_cert.subject_name(), validity)?;
    let leaf = BasicConstraints::new().critical().build().map_err(crypto("make basicConstraints"))?;
    builder.append_extension(leaf).map_err(crypto("add basicConstraints"))?;
    let usage =
        KeyUsage::new().critical().digital_signature().key_agreement().build().map_err(crypto("make keyUsage"))?;
    builder.append_extension(usage).map_err(crypto("add keyUsage"))?;
    builder.sign(ca_key, MessageDigest::sha256()).map_err(crypto("sign the identity certificate"))?;
    Ok(builder.build())
}

fn base_builder(
    key: &PKey<Private>,
    subject: &openssl::x509::X509NameRef,
    issuer: &openssl::x509::X509NameRef,
    validity: Validity,
) -> Result<openssl::x509::X509Builder, KeystoreError> {
    let mut builder = X509::builder().map_err(crypto("make a certificate"))?;
    builder.set_version(2).map_err(crypto("set the version"))?;
    let serial = random_serial()?;
    builder.set_serial_number(&serial).map_err(crypto("set the serial"))?;
    builder.set_subject_name(subject).map_err(crypto("set the subject"))?;
    builder.set_issuer_name(issuer).map_err(crypto("set the issuer"))?;
    builder.set_pubkey(key).map_err(crypto("set the public key"))?;
    let not_before = Asn1Time::from_unix(validity.not_before).map_err(crypto("encode not-before"))?;
    let not_after = Asn1Time::from_unix(validity.not_after).map_err(crypto("encode not-after"))?;
    builder.set_not_before(&not_before).map_err(crypto("set not-before"))?;
    builder.set_not_after(&not_after).map_err(crypto("set not-after"))?;
    Ok(builder)
}

/// A positive 127-bit random serial (RFC 5280: unique per CA, at most 20 octets).
fn random_serial() -> Result<Asn1Integer, KeystoreError> {
    let mut serial = BigNum::new().map_err(crypto("make a serial"))?;
    serial.rand(127, MsbOption::MAYBE_ZERO, false).map_err(crypto("draw a serial"))?;
    serial.to_asn1_integer().map_err(crypto("encode the serial"))
}

/// Reads a PEM certificate; `what` names it in errors.
pub fn read_cert(path: &Path, what: &'static str) -> Result<X509, KeystoreError> {
    let bytes = read_file(path, what)?;
    X509::from_pem(&bytes).map_err(|e| KeystoreError::Parse { path: path.into(), what, message: e.to_string() })
}

/// Reads an unencrypted PEM private key.
pub fn read_key(path: &Path, what: &'static str) -> Result<PKey<Private>, KeystoreError> {
    let bytes = read_file(path, what)?;
    PKey::private_key_from_pem(&bytes).map_err(|e| KeystoreError::Parse {
        path: path.into(),
        what,
        message: e.to_string(),
    })
}

/// The file's bytes; a missing file is [`KeystoreError::Missing`], other failures [`KeystoreError::Read`].
pub fn read_file(path: &Path, what: &'static str) -> Result<Vec<u8>, KeystoreError> {
    std::fs::read(path).map_err(|source| match source.kind() {
        std::io::ErrorKind::NotFound => KeystoreError::Missing { path: path.into(), what },
        _ => KeystoreError::Read { path: path.into(), what, source },
    })
}

/// Fails unless `now` (Unix seconds) is within the certificate's validity.
pub fn check_time(cert: &X509, path: &Path, what: &'static str, now: i64) -> Result<(), KeystoreError> {
    let validity = cert_validity(cert, path, what)?;
    check_window(validity, path, what, now)
}

/// Fails unless `now` is inside `validity`.
pub fn check_window(validity: Validity, path: &Path, what: &'static str, now: i64) -> Result<(), KeystoreError> {
    if now < validity.not_before {
        return Err(KeystoreError::NotYetValid {
            path: path.into(),
            what,
            not_before: format_xsd(validity.not_before) + "Z",
            now: format_xsd(now) + "Z",
        });
    }
    if now >= validity.not_after {
        return Err(KeystoreError::Expired {
            path: path.into(),
            what,
            not_after: format_xsd(validity.not_after) + "Z",
            now: format_xsd(now) + "Z",
        });
    }
    Ok(())
}

/// The certificate's validity in Unix seconds.
pub fn cert_validity(cert: &X509, path: &Path, what: &'static str) -> Result<Validity, KeystoreError> {
    let epoch = Asn1Time::from_unix(0).map_err(crypto("encode the epoch"))?;
    let seconds = |t: &openssl::asn1::Asn1TimeRef| {
        epoch.diff(t).map(|d| i64::from(d.days) * 86_400 + i64::from(d.secs)).map_err(|e| KeystoreError::Parse {
            path: path.into(),
            what,
            message: format!("validity: {e}"),
        })
    };
    Ok(Validity { not_before: seconds(cert.not_before())?, not_after: seconds(cert.not_after())? })
}

/// The subject as RFC 4514 text (`CN=/vt/ingest`), most significant attribute last as RFC 4514 writes it.
pub fn subject_text(cert: &X509) -> String {
    let parts: Vec<String> = cert
        .subject_name()
        .entries()
        .map(|entry| {
            let key = entry.object().nid().short_name().unwrap_or("?").to_string();
            let value = entry.data().to_string().unwrap_or_default();
            format!("{key}={value}")
        })
        .collect();
    parts.into_iter().rev().collect::<Vec<_>>().join(",")
}
