//! One module per GPU pass: its bind-group layout, pipeline and dispatch.
pub mod ao_volume;
pub mod light_volume;
pub mod macrocells;
pub mod primary;
pub mod trivial;
