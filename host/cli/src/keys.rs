//! `myogrip keys` and `myogrip sign`: the clinic's key pair and model signatures
//! (host/keys; the format: `myogrip_shared::model::signature`).
use std::path::{Path, PathBuf};

use anyhow::Context;
use myogrip_world::files;

#[derive(clap::Subcommand, Debug)]
pub enum KeysCommand {
    /// Write a new Ed25519 key pair: STEM.key (private, PKCS#8 PEM, mode 0600) and
    /// STEM.pub (public, SPKI PEM: what the firmware is built with, MYOGRIP_CLINIC_KEY).
    New(NewArgs),
}

#[derive(clap::Args, Debug)]
pub struct NewArgs {
    /// Path of the pair without extension (`--out clinic`: clinic.key, clinic.pub). An
    /// existing key is never overwritten.
    #[arg(long, value_name = "STEM")]
    pub out: PathBuf,
}

#[derive(clap::Args, Debug)]
pub struct SignArgs {
    /// The clinic's private key (PKCS#8 PEM).
    #[arg(long, value_name = "KEY")]
    pub key: PathBuf,
    /// The anti-rollback counter: a device takes only a model whose counter is above the
    /// running one's. Default: the current time in seconds since 1970, which rises with
    /// every signing (one per second).
    #[arg(long)]
    pub counter: Option<u64>,
    /// The model file, signed in place (atomically: a temporary file renamed over it).
    pub model: PathBuf,
}

pub fn run(cmd: &KeysCommand) -> anyhow::Result<()> {
    match cmd {
        KeysCommand::New(args) => {
            let (private, public) = myogrip_keys::write_key_pair(&args.out)?;
            println!(
                "wrote {} (private: keep it, mode 0600) and {} (public: build the firmware with it)",
                private.display(),
                public.display()
            );
            Ok(())
        }
    }
}

pub fn sign(args: &SignArgs) -> anyhow::Result<()> {
    let key = myogrip_keys::read_signing_key(&args.key)?;
    let counter = args.counter.unwrap_or_else(myogrip_keys::counter_now);
    let block = sign_in_place(&args.model, &key, counter)?;
    println!(
        "signed {}: key id {}, counter {}",
        args.model.display(),
        hex(&block.key_id),
        block.counter
    );
    Ok(())
}

/// Signs the model file at `path` in place, written whole or not at all
/// (`files::write_atomic`): a broken model is refused and the file left as it was.
pub fn sign_in_place(
    path: &Path,
    key: &ed25519_dalek::SigningKey,
    counter: u64,
) -> anyhow::Result<myogrip_shared::model::SignatureBlock> {
    let mut file = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let block = myogrip_keys::sign(&mut file, key, counter)
        .with_context(|| format!("signing {}", path.display()))?;
    files::write_atomic(path, &file, files::Existing::Replace)?;
    Ok(block)
}

/// Lower-case hex of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
