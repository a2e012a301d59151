//! DDS Security for a node's participant, configured the way ROS 2 (SROS2) configures it:
//! `ROS_SECURITY_ENABLE=true`, `ROS_SECURITY_KEYSTORE=DIR`, `ROS_SECURITY_ENCLAVE=/ns/node` (valvetrack's
//! default: the node's fully qualified name) and `ROS_SECURITY_STRATEGY=Enforce|Permissive` (default
//! Permissive, as in rcl). The enclave's files are checked by vt-keystore before RustDDS reads them — RustDDS
//! checks no certificate dates and its errors do not name the file — then handed to RustDDS's built-in
//! authentication, access control and cryptography plugins.
//!
//! Enforce: any problem (a missing, unreadable, expired or not yet valid file, a signature that does not
//! verify) is an error naming the file. Permissive: missing files give an unsecured participant and a
//! warning; files that are there but wrong are still an error (a broken keystore is never silently ignored).

use std::path::{Path, PathBuf};

use rustdds::DomainParticipantSecurityConfigFiles;
use vt_keystore::{check_enclave, enclave_dir, missing_files, time::now_unix, KeystoreError};

use crate::error::RosError;

/// What happens when the enclave's files are missing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SecurityStrategy {
    /// Refuse to start.
    Enforce,
    /// Start unsecured, with a warning.
    Permissive,
}

impl SecurityStrategy {
    /// `Enforce` / `Permissive` (any case).
    pub fn parse(text: &str) -> Option<SecurityStrategy> {
        match text.trim().to_ascii_lowercase().as_str() {
            "enforce" => Some(SecurityStrategy::Enforce),
            "permissive" => Some(SecurityStrategy::Permissive),
            _ => None,
        }
    }

    /// The ROS_SECURITY_STRATEGY spelling.
    pub fn as_env(self) -> &'static str {
        match self {
            SecurityStrategy::Enforce => "Enforce",
            SecurityStrategy::Permissive => "Permissive",
        }
    }
}

/// A secured participant's keystore, enclave and strategy.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SecurityOptions {
    /// `None`: ROS_SECURITY_ENABLE=true without ROS_SECURITY_KEYSTORE (Permissive runs unsecured).
    pub keystore: Option<PathBuf>,
    /// `None`: the node's fully qualified name.
    pub enclave: Option<String>,
    pub strategy: SecurityStrategy,
}

impl SecurityOptions {
    /// Enforced security with this keystore, the node's own enclave.
    pub fn enforce(keystore: &Path) -> SecurityOptions {
        SecurityOptions { keystore: Some(keystore.into()), enclave: None, strategy: SecurityStrategy::Enforce }
    }

    /// From the SROS2 variables of this process; `None` unless ROS_SECURITY_ENABLE is `true`.
    pub fn from_env() -> Result<Option<SecurityOptions>, RosError> {
        SecurityOptions::from_vars(|name| std::env::var(name).ok())
    }

    /// From SROS2 variables read through `var` (tests pass a map).
    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Option<SecurityOptions>, RosError> {
        let set = |name: &str| var(name).map(|v| v.trim().to_string()).filter(|v| !v.is_empty());
        match set("ROS_SECURITY_ENABLE").as_deref() {
            None | Some("false") => return Ok(None),
            Some("true") => {}
            Some(other) => {
                return Err(RosError::SecurityEnv {
                    variable: "ROS_SECURITY_ENABLE",
                    value: other.to_string(),
                    expected: "`true` or `false`",
                })
            }
        }
        let strategy = match set("ROS_SECURITY_STRATEGY") {
            None => SecurityStrategy::Permissive,
            Some(text) => SecurityStrategy::parse(&text).ok_or(RosError::SecurityEnv {
                variable: "ROS_SECURITY_STRATEGY",
                value: text,
                expected: "`Enforce` or `Permissive`",
            })?,
        };
        Ok(Some(SecurityOptions {
            keystore: set("ROS_SECURITY_KEYSTORE").map(PathBuf::from),
            enclave: set("ROS_SECURITY_ENCLAVE"),
            strategy,
        }))
    }
}

/// What the participant is built with: the files for RustDDS (`None`: unsecured) and what to log.
pub(crate) struct Prepared {
    pub files: Option<DomainParticipantSecurityConfigFiles>,
    pub outcome: Outcome,
}

/// What security made of the participant.
pub(crate) enum Outcome {
    Secured {
        enclave: String,
        valid_until: i64,
    },
    /// Permissive and the files are missing: this is the warning to log.
    Unsecured {
        warning: String,
    },
}

fn unsecured(warning: String) -> Prepared {
    Prepared { files: None, outcome: Outcome::Unsecured { warning } }
}

/// Checks the enclave of node `node` (its fully qualified name) and returns what to build.
pub(crate) fn prepare(options: &SecurityOptions, node: &str) -> Result<Prepared, RosError> {
    let enclave = options.enclave.clone().unwrap_or_else(|| node.to_string());
    let fail = |source: KeystoreError| RosError::Security { node: node.to_string(), enclave: enclave.clone(), source };
    let permissive = options.strategy == SecurityStrategy::Permissive;
    let Some(keystore) = &options.keystore else {
        if permissive {
            return Ok(unsecured(
                "ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE is not set: running UNSECURED \
                 (ROS_SECURITY_STRATEGY=Permissive)"
                    .to_string(),
            ));
        }
        return Err(RosError::SecurityEnv {
            variable: "ROS_SECURITY_KEYSTORE",
            value: String::new(),
            expected: "the keystore directory (ROS_SECURITY_STRATEGY=Enforce)",
        });
    };
    let dir = enclave_dir(keystore, &enclave).map_err(fail)?;
    let missing = missing_files(&dir);
    if permissive && !missing.is_empty() {
        let list: Vec<String> = missing.iter().map(|p| p.display().to_string()).collect();
        return Ok(unsecured(format!(
            "enclave {enclave}: missing {}: running UNSECURED (ROS_SECURITY_STRATEGY=Permissive)",
            list.join(", ")
        )));
    }
    let status = check_enclave(keystore, &enclave, now_unix()).map_err(fail)?;
    let files = DomainParticipantSecurityConfigFiles::with_ros_default_names(&status.dir, String::new());
    Ok(Prepared { files: Some(files), outcome: Outcome::Secured { enclave, valid_until: status.valid_until } })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn vars(pairs: &[(&str, &str)]) -> Result<Option<SecurityOptions>, RosError> {
        let map: HashMap<String, String> = pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        SecurityOptions::from_vars(|name| map.get(name).cloned())
    }

    #[test]
    fn sros2_variables_are_read() {
        assert_eq!(vars(&[]).unwrap(), None);
        assert_eq!(vars(&[("ROS_SECURITY_ENABLE", "false"), ("ROS_SECURITY_KEYSTORE", "/k")]).unwrap(), None);
        let options = vars(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", "/k"),
            ("ROS_SECURITY_ENCLAVE", "/vt/ingest"),
            ("ROS_SECURITY_STRATEGY", "Enforce"),
        ])
        .unwrap()
        .unwrap();
        assert_eq!(options.keystore.as_deref(), Some(Path::new("/k")));
        assert_eq!(options.enclave.as_deref(), Some("/vt/ingest"));
        assert_eq!(options.strategy, SecurityStrategy::Enforce);
        let options = vars(&[("ROS_SECURITY_ENABLE", "true")]).unwrap().unwrap();
        assert_eq!((options.strategy, options.keystore), (SecurityStrategy::Permissive, None));
        let err = vars(&[("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_STRATEGY", "strict")]).unwrap_err();
        assert!(err.to_string().contains("ROS_SECURITY_STRATEGY") && err.to_string().contains("strict"), "{err}");
        assert!(vars(&[("ROS_SECURITY_ENABLE", "yes")]).is_err());
    }

    #[test]
    fn missing_files_are_an_error_when_enforced_and_a_warning_when_permissive() {
        let tmp = std::env::temp_dir().join(format!("vt-ros-security-{}", std::process::id()));
        let mut options = SecurityOptions::enforce(&tmp);
        let err = prepare(&options, "/vt/ingest").err().unwrap().to_string();
        assert!(err.contains("/vt/ingest") && err.contains("enclaves/vt/ingest") && err.contains("missing"), "{err}");
        options.strategy = SecurityStrategy::Permissive;
        let prepared = prepare(&options, "/vt/ingest").ok().unwrap();
        assert!(prepared.files.is_none());
        match prepared.outcome {
            Outcome::Unsecured { warning } => assert!(warning.contains("UNSECURED") && warning.contains("key.pem")),
            Outcome::Secured { .. } => panic!("no files, yet secured"),
        }
        options.keystore = None;
        assert!(matches!(prepare(&options, "/vt/ingest").map(|p| p.outcome), Ok(Outcome::Unsecured { .. })));
        options.strategy = SecurityStrategy::Enforce;
        let err = prepare(&options, "/vt/ingest").err().unwrap().to_string();
        assert!(err.contains("ROS_SECURITY_KEYSTORE"), "{err}");
    }
}
