//! `valvetrack keystore`: make a lab's DDS Security keys and permissions (SROS2 keystore layout).

use std::path::PathBuf;

use anyhow::Context;
use vt_keystore::{check_enclave, time, Domains, EnclaveOptions, InitOptions, Keystore, MAX_DOMAIN_ID};

/// Make DDS Security keystores and enclaves (the SROS2 layout ROS 2 uses).
///
/// A lab makes one keystore (`init`), then one enclave per node (`create-enclave`): valvetrack's
/// nodes use the enclave of their fully qualified name, e.g. /vt/ingest. Copy the keystore (or
/// just public/, enclaves/governance.* and the machine's enclaves) to every machine, keep private/
/// on the machine that makes enclaves, and run graphs with `valvetrack launch/run --secure DIR`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: KeystoreCommand,
}

#[derive(clap::Subcommand)]
enum KeystoreCommand {
    /// Make a new keystore: the CA (identity and permissions CA, EC P-256) and the signed governance.
    Init {
        /// The keystore directory (must not hold a keystore yet).
        dir: PathBuf,
        /// How long the CA is valid, days.
        #[arg(long, default_value_t = 3650)]
        days: u32,
    },
    /// Make enclaves: a key, an identity certificate CN=<enclave> and signed permissions, each.
    CreateEnclave {
        /// The keystore directory (made by `keystore init`).
        dir: PathBuf,
        /// Enclave names: fully qualified node names such as /vt/ingest (one or more).
        #[arg(required = true)]
        enclaves: Vec<String>,
        /// How long the certificate and permissions are valid, days.
        #[arg(long, default_value_t = 365)]
        days: u32,
        /// The DDS domains the permissions allow, comma separated (default: all, 0–232).
        #[arg(long, value_delimiter = ',')]
        domain_ids: Vec<u16>,
    },
    /// Check enclaves as a secured node would before it starts (files, dates, signatures).
    Check {
        dir: PathBuf,
        #[arg(required = true)]
        enclaves: Vec<String>,
    },
}

pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        KeystoreCommand::Init { dir, days } => {
            check_days(days)?;
            Keystore::init(&dir, &InitOptions { days, ..InitOptions::default() })?;
            println!("keystore {}: CA valid for {days} days, governance signed", dir.display());
        }
        KeystoreCommand::CreateEnclave { dir, enclaves, days, domain_ids } => {
            check_days(days)?;
            if let Some(bad) = domain_ids.iter().find(|&&id| id > MAX_DOMAIN_ID) {
                anyhow::bail!("--domain-ids: {bad} is above {MAX_DOMAIN_ID}, the highest ROS 2 domain id");
            }
            let domains = if domain_ids.is_empty() { Domains::All } else { Domains::Ids(domain_ids) };
            let keystore = Keystore::open(&dir)?;
            let options = EnclaveOptions { days, domains, ..EnclaveOptions::default() };
            for enclave in &enclaves {
                let path = keystore.create_enclave(enclave, &options).with_context(|| format!("enclave {enclave}"))?;
                let until = time::format_xsd(options.not_before + i64::from(days) * 86_400);
                println!("enclave {enclave}: {} (valid until {until}Z)", path.display());
            }
        }
        KeystoreCommand::Check { dir, enclaves } => {
            for enclave in &enclaves {
                let status = check_enclave(&dir, enclave, time::now_unix())?;
                println!(
                    "enclave {enclave}: ok, {} valid until {}Z",
                    status.subject,
                    time::format_xsd(status.valid_until)
                );
            }
        }
    }
    Ok(())
}

fn check_days(days: u32) -> anyhow::Result<()> {
    if !(1..=36_500).contains(&days) {
        anyhow::bail!("--days {days}: expected 1 to 36500");
    }
    Ok(())
}
