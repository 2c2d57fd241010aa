//! OpenEXR images as linear RGB (environment maps of the path tracer), through the `exr` crate.
//!
//! What is read: the first valid layer (part) of the file, scanline or tiled, every compression
//! the crate decodes (NONE, RLE, ZIPS, ZIP, PIZ, PXR24, B44, B44A; not DWAA/DWAB), its largest
//! resolution level. Colour: the channels `R`, `G` and `B` (an `A` and any other channel are
//! ignored); a file with `Y` (luminance) and no `R`/`G`/`B` is read as grey. Sample types HALF
//! and FLOAT; a colour channel of type UINT is refused (it holds no radiance), and so are deep
//! data, subsampled colour channels, truncated or corrupt chunks (read pedantically: a missing
//! chunk is an error, not black). Rows come top first, as the file's data window stores them.

use std::io::Cursor;

use exr::prelude::{read, FlatSamples, ReadChannels, ReadLayers};

/// A decoded image: `width` x `height` linear RGB texels, row-major, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct ExrRgb {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<[f32; 3]>,
}

/// What is wrong with an EXR file (the caller adds the file's name).
#[derive(Debug, thiserror::Error)]
pub enum ExrError {
    #[error("not a readable OpenEXR image: {0}")]
    Decode(String),
    #[error("has no R, G, B (or Y) channels; its channels are {0:?}")]
    NoColour(Vec<String>),
    #[error("channel {0} holds UINT samples, not HALF or FLOAT radiance")]
    UintChannel(String),
    #[error("channel {name} has {len} samples for {width}x{height} pixels (subsampled channels are not read)")]
    ChannelSize { name: String, len: usize, width: usize, height: usize },
}

/// Decodes an OpenEXR file's bytes into linear RGB.
pub fn read_exr_rgb(bytes: &[u8]) -> Result<ExrRgb, ExrError> {
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .non_parallel()
        .pedantic()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| ExrError::Decode(e.to_string()))?;
    let layer = image.layer_data;
    let (width, height) = (layer.size.width(), layer.size.height());
    let channels = &layer.channel_data.list;
    let find = |name: &str| channels.iter().find(|c| c.name.to_string() == name);
    let picked: Vec<_> = match (find("R"), find("G"), find("B"), find("Y")) {
        (Some(r), Some(g), Some(b), _) => vec![r, g, b],
        (None, None, None, Some(y)) => vec![y, y, y],
        _ => return Err(ExrError::NoColour(channels.iter().map(|c| c.name.to_string()).collect())),
    };
    let mut planes: Vec<Vec<f32>> = Vec::with_capacity(3);
    for c in picked {
        let name = c.name.to_string();
        let values: Vec<f32> = match &c.sample_data {
            FlatSamples::F16(v) => v.iter().map(|h| h.to_f32()).collect(),
            FlatSamples::F32(v) => v.clone(),
            FlatSamples::U32(_) => return Err(ExrError::UintChannel(name)),
        };
        if values.len() != width * height {
            return Err(ExrError::ChannelSize { name, len: values.len(), width, height });
        }
        planes.push(values);
    }
    let texels = (0..width * height).map(|k| [planes[0][k], planes[1][k], planes[2][k]]).collect();
    Ok(ExrRgb { width: width as u32, height: height as u32, texels })
}
