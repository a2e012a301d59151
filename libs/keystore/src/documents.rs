//! The governance and permissions documents (DDS Security 1.1 §9.4.1.2–3, the XML SROS2 writes).
//!
//! Governance (one per keystore, signed by the permissions CA): only authenticated participants join
//! (`allow_unauthenticated_participants` false, join access control on); discovery and liveliness are
//! encrypted; every topic has discovery, liveliness, read and write access control, and its submessages
//! (metadata) and payloads (data) encrypted; the RTPS messages as a whole are signed (a MAC per message:
//! nothing unauthenticated — not even a heartbeat or an ACKNACK — is accepted, without a third encryption).
//! This is SROS2's default governance.
//!
//! Permissions (one per enclave, signed by the permissions CA): the enclave's subject may publish and
//! subscribe the ROS 2 topic families valvetrack's nodes use — `rt/*` (valvetrack topics, their chunk and ack
//! topics, rosout, parameter events, action feedback and status), `rq/*` and `rr/*` (parameter services and the
//! ProcessCase action's goal, cancel and result services) and `ros_discovery_info` — on the given domains,
//! within the given validity; everything else is denied.

use crate::time::format_xsd;
use crate::x509::Validity;

/// The highest ROS 2 domain id.
pub const MAX_DOMAIN_ID: u16 = 232;

/// Which DDS domains a document covers.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Domains {
    /// 0–232.
    All,
    /// These ids (each ≤ 232).
    Ids(Vec<u16>),
}

impl Domains {
    fn xml(&self, indent: &str) -> String {
        match self {
            Domains::All => format!("{indent}<id_range><min>0</min><max>{MAX_DOMAIN_ID}</max></id_range>\n"),
            Domains::Ids(ids) => ids.iter().map(|id| format!("{indent}<id>{id}</id>\n")).collect(),
        }
    }
}

/// The topic expressions an enclave may publish and subscribe (DDS Security fnmatch patterns).
pub const ALLOWED_TOPICS: [&str; 4] = ["rt/*", "rq/*", "rr/*", "ros_discovery_info"];

const HEAD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" "#;

/// The governance document.
pub fn governance_xml(domains: &Domains) -> String {
    format!(
        r#"{HEAD}xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
{domains}      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"#,
        domains = domains.xml("        ")
    )
}

/// The permissions document of one enclave (`subject` is the identity certificate's, `CN=<enclave>`).
pub fn permissions_xml(enclave: &str, subject: &str, validity: Validity, domains: &Domains) -> String {
    let topics: String = ALLOWED_TOPICS.iter().map(|t| format!("              <topic>{t}</topic>\n")).collect();
    let block = |what: &str| {
        format!("          <{what}>\n            <topics>\n{topics}            </topics>\n          </{what}>\n")
    };
    format!(
        r#"{HEAD}xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{enclave}">
      <subject_name>{subject}</subject_name>
      <validity>
        <not_before>{not_before}</not_before>
        <not_after>{not_after}</not_after>
      </validity>
      <allow_rule>
        <domains>
{domains}        </domains>
{publish}{subscribe}      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"#,
        enclave = escape(enclave),
        subject = escape(subject),
        not_before = format_xsd(validity.not_before),
        not_after = format_xsd(validity.not_after),
        domains = domains.xml("          "),
        publish = block("publish"),
        subscribe = block("subscribe"),
    )
}

/// The first grant of a (verified) permissions document: subject and validity text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Grant {
    pub subject: String,
    pub not_before: String,
    pub not_after: String,
}

/// Reads the first grant's subject and validity. The document has been verified (signed by the permissions
/// CA), so this reads simple text elements only; `None` when one is absent.
pub fn first_grant(xml: &str) -> Option<Grant> {
    let grant = element(xml, "grant")?;
    Some(Grant {
        subject: unescape(element(grant, "subject_name")?.trim()),
        not_before: element(grant, "not_before")?.trim().to_string(),
        not_after: element(grant, "not_after")?.trim().to_string(),
    })
}

/// The text between `<tag …>` and `</tag>` (first occurrence).
fn element<'a>(xml: &'a str, tag: &str) -> Option<&'a str> {
    let open = format!("<{tag}");
    let mut from = 0;
    let start = loop {
        let at = from + xml[from..].find(&open)?;
        let after = at + open.len();
        match xml[after..].chars().next()? {
            '>' => break after + 1,
            c if c.is_whitespace() => break after + xml[after..].find('>')? + 1,
            _ => from = after,
        }
    };
    let end = start + xml[start..].find(&format!("</{tag}>"))?;
    Some(&xml[start..end])
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn unescape(text: &str) -> String {
    text.replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", "\"").replace("&amp;", "&")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grant_is_read_back() {
        let validity = Validity { not_before: 0, not_after: 86_400 };
        let xml = permissions_xml("/vt/ingest", "CN=/vt/ingest", validity, &Domains::Ids(vec![3, 7]));
        let grant = first_grant(&xml).unwrap();
        assert_eq!(grant.subject, "CN=/vt/ingest");
        assert_eq!(grant.not_before, "1970-01-01T00:00:00");
        assert_eq!(grant.not_after, "1970-01-02T00:00:00");
        assert!(xml.contains("<id>3</id>") && xml.contains("<id>7</id>"));
        assert_eq!(xml.matches("<topic>rt/*</topic>").count(), 2);
    }
}
