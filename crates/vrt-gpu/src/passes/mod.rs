//! One module per GPU pass: its bind-group layout, pipeline and dispatch.
pub mod primary;
pub mod trivial;
pub mod macrocells;
pub mod ao_volume;
