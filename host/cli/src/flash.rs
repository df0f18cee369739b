//! `myogrip flash --iface IFACE --model FILE`: sends a model file to the controller with
//! `shared`'s transfer sender (go-back-N, docs/protocol.md), shows the progress, waits for
//! the controller's `Complete` and for a heartbeat naming the new model's CRC, and exits
//! non-zero with the controller's reason when it refuses. The transfer itself is
//! `myogrip_can::flash`.
//!
//! The file is checked locally first (`shared::model` decode); `--force` sends it even if it
//! does not decode (to test the controller's own checks). Works on a virtual `vcan0`
//! against `myogrip-controller` and on a real `can0` against a board.
use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Args;
use myogrip_can::flash::{Switched, confirm, describe_abort, send};
use myogrip_can::link;
use myogrip_shared::model::FORMAT_VERSION;
use myogrip_shared::protocol::{self, ACK_TIMEOUT_MS, SendOutcome, SendProgress, image_crc32};

use myogrip_world::model_file;

#[derive(Args, Debug)]
pub struct FlashArgs {
    /// CAN interface (vcan0, can0).
    #[arg(long)]
    pub iface: String,
    /// The model file.
    #[arg(long)]
    pub model: PathBuf,
    /// Wait this long for each acknowledgement before resending (ms).
    #[arg(long, default_value_t = ACK_TIMEOUT_MS.into())]
    pub timeout_ms: u64,
    /// Send the file even if it is not a valid model here.
    #[arg(long)]
    pub force: bool,
    /// After `Complete`, wait this long for a controller heartbeat with the new CRC (ms;
    /// 0: do not wait). A controller that keeps the update pending until the hand has let
    /// go is reported as such, not as an error.
    #[arg(long, default_value_t = 1000)]
    pub confirm_ms: u64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

pub fn run(args: &FlashArgs) -> anyhow::Result<()> {
    let mut image =
        std::fs::read(&args.model).with_context(|| format!("reading {}", args.model.display()))?;
    match model_file::in_current_format(&image) {
        // Devices read the current format only: send the same model re-encoded.
        Ok((version, current)) if version != FORMAT_VERSION => {
            eprintln!(
                "{}: format version {version} re-encoded as version {FORMAT_VERSION} for the \
                 device",
                args.model.display(),
            );
            image = current;
        }
        Ok(_) => {}
        Err(e) if args.force => eprintln!(
            "warning: {} is not a valid model ({e}); sending it anyway (--force)",
            args.model.display()
        ),
        Err(e) => bail!(
            "{} is not a valid model file: {e} (nothing sent; --force sends it anyway)",
            args.model.display()
        ),
    }
    let mut link = link::open(&args.iface)?;
    let bar = (!args.quiet).then(|| {
        let bar = indicatif::ProgressBar::new(image.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} [{bar:30}] {bytes}/{total_bytes} ({pos}/{len} B)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_message(format!(
            "flashing {} on {}",
            args.model.display(),
            args.iface
        ));
        bar
    });
    let outcome = send(
        &mut link,
        &image,
        Duration::from_millis(args.timeout_ms),
        &mut |p: SendProgress| {
            if let Some(bar) = &bar {
                bar.set_position(u64::from(p.acked_bytes));
            }
        },
    )?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let crc = image_crc32(&image);
    let segments = protocol::segment_count(image.len() as u32);
    match outcome {
        SendOutcome::Complete { crc: computed } if computed == crc => {
            let state = if args.confirm_ms > 0 {
                match confirm(&mut link, crc, Duration::from_millis(args.confirm_ms))? {
                    Switched::Running => "running on trial",
                    Switched::Pending => {
                        "stored; it runs once the hand has let go (no contact for a second)"
                    }
                }
            } else {
                "stored"
            };
            println!(
                "flashed {} ({} bytes, {segments} segments, CRC-32C {crc:08x}) on {}: {state}",
                args.model.display(),
                image.len(),
                args.iface
            );
            Ok(())
        }
        SendOutcome::Complete { crc: computed } => bail!(
            "the controller stored an image with CRC-32C {computed:08x}, not the file's \
             {crc:08x}"
        ),
        SendOutcome::Aborted(abort) => bail!(
            "the controller refused the model: {}",
            describe_abort(&abort)
        ),
        SendOutcome::TimedOut => bail!(
            "no answer from a controller on {} (resent {} times, {} ms each)",
            args.iface,
            protocol::MAX_RETRIES,
            args.timeout_ms
        ),
        SendOutcome::Cancelled => bail!("cancelled"),
    }
}
