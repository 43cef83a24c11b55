//! The HOVER command space: layout, values, masks, named modes and mask samplers.

mod layout;
mod mask;
mod modes;
mod sampler;
mod values;

pub use layout::{CommandElement, CommandLayout, ElementKind, Half, RootTerm, NUM_ROOT_TERMS};
pub use mask::CommandMask;
pub use modes::{NamedMode, UnknownMode};
pub use sampler::{MaskConfig, MaskSampler, MaskSamplerConfig, ModeSwitch, WeightedMode};
pub use values::{apply_mask, write_command, write_masked_command, CommandInput};

#[cfg(test)]
mod tests;
