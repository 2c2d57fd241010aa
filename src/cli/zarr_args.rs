//! Which part of an OME-Zarr image to load (`vrt_core::io::zarr::ZarrOptions`): flattened into
//! every command that reads volumes.

use anyhow::{Context, Result};
use clap::Args;
use vrt_core::io::zarr::{Channel, ZarrOptions};

#[derive(Args, Debug, Clone, Default)]
pub struct ZarrArgs {
    /// OME-Zarr resolution level to load (0 = finest); default: the finest whose voxels fit in
    /// --zarr-budget.
    #[arg(long, value_name = "N")]
    pub zarr_level: Option<usize>,
    /// OME-Zarr channel: an index or an omero channel label (default the first).
    #[arg(long, value_name = "C")]
    pub zarr_channel: Option<String>,
    /// OME-Zarr time point (default the first).
    #[arg(long, value_name = "T")]
    pub zarr_time: Option<u64>,
    /// Memory the default OME-Zarr level may take, e.g. 512M or 8G (default 4G).
    #[arg(long, value_name = "BYTES")]
    pub zarr_budget: Option<String>,
    /// Connect and read timeout of an http:// OME-Zarr URL, in seconds (default: the
    /// VRT_HTTP_TIMEOUT environment variable, else 10). A chunk that does not arrive in time is
    /// refilled from a coarser level, with a warning naming it.
    #[arg(long, value_name = "SECONDS")]
    pub http_timeout: Option<f64>,
    /// Stream an OME-Zarr from its own levels (set by `--bricks streamed`, not a flag).
    #[arg(skip)]
    pub stream: bool,
}

impl ZarrArgs {
    pub fn options(&self) -> Result<ZarrOptions> {
        let channel = self.zarr_channel.as_ref().map(|c| match c.parse::<u64>() {
            Ok(i) => Channel::Index(i),
            Err(_) => Channel::Label(c.clone()),
        });
        let level_budget = match &self.zarr_budget {
            Some(b) => Some(super::parse_bytes(b).with_context(|| format!("--zarr-budget {b:?}"))?),
            None => None,
        };
        let http_timeout = match self.http_timeout {
            Some(t) if t > 0.0 && t.is_finite() => Some(std::time::Duration::from_secs_f64(t)),
            Some(t) => anyhow::bail!("--http-timeout {t}: give a positive number of seconds"),
            None => None,
        };
        Ok(ZarrOptions { level: self.zarr_level, channel, time: self.zarr_time, level_budget, http_timeout, stream: self.stream })
    }
}
