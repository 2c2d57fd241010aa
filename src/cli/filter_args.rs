//! `vrt render --filter`: filters (`vrt_core::filters`) applied to every volume of the scene after
//! loading, each volume's first picture then chosen again for the filtered values.

use anyhow::{anyhow, Result};
use clap::Args;
use vrt_core::{Filter, Scene};

#[derive(Args, Debug, Clone, Default)]
pub struct FilterArgs {
    /// Filter every volume before rendering, in order (comma-separated or repeated):
    /// gaussian:SIGMA (voxels), gaussian:SIGMA:world (world units, e.g. Å), median (3x3x3),
    /// bin:F (means of F^3 blocks), invert, normalise (mean 0, sd 1). The transfer function
    /// and isosurface are then chosen for the filtered values.
    #[arg(long, value_name = "FILTER[,FILTER...]")]
    pub filter: Vec<String>,
}

impl FilterArgs {
    /// Applies the filters; returns whether any volume changed.
    pub fn apply(&self, scene: &mut Scene) -> Result<bool> {
        let filters: Vec<Filter> =
            self.filter.iter().map(|t| Filter::parse_list(t)).collect::<Result<Vec<_>, _>>().map_err(|e| anyhow!("--filter: {e}"))?.concat();
        if filters.is_empty() {
            return Ok(false);
        }
        for (i, v) in scene.volumes.iter_mut().enumerate() {
            let t0 = std::time::Instant::now();
            *v = vrt_core::filters::apply_all(v, &filters).map_err(|e| anyhow!("--filter: volume {} ({}): {e}", i, v.name))?;
            let auto = vrt_core::auto_representation(v);
            eprintln!("{}: filtered in {:.2} s; {}", v.name, t0.elapsed().as_secs_f64(), auto.reason);
            for vi in scene.volume_instances.iter_mut().filter(|vi| vi.volume == i) {
                vi.transfer = auto.transfer.clone();
                vi.display.isosurfaces = auto.display.isosurfaces.clone();
                vi.display.dvr = auto.display.dvr;
            }
        }
        Ok(true)
    }
}
