//! The run-time view of the command modes: `hover_core::command::NamedMode` (the one list of modes) and
//! the element masks they select over the runtime's [`CommandLayout`].

use hover_core::command::{CommandLayout as CoreLayout, NamedMode};

use crate::command_source::{CommandElement, CommandError, CommandLayout};

/// The runtime's command layout for core's: the same elements, names and widths, in the same order.
pub fn runtime_layout(core: &CoreLayout) -> Result<CommandLayout, CommandError> {
    CommandLayout::new(
        core.elements
            .iter()
            .map(|e| CommandElement {
                name: e.name.clone(),
                width: e.value_len,
            })
            .collect(),
    )
}

/// The element mask of every mode, for one command layout.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ModeMasks {
    masks: Vec<Vec<bool>>,
}

impl ModeMasks {
    /// The masks core's mode definitions give over `layout`.
    pub fn for_layout(layout: &CoreLayout) -> Result<ModeMasks, CommandError> {
        let mut masks = Vec::with_capacity(NamedMode::ALL.len());
        for mode in NamedMode::ALL {
            let mask = mode
                .mask(layout)
                .map_err(|e| CommandError::Layout(format!("mode '{}': {e}", mode.name())))?;
            if mask.is_all_off() {
                return Err(CommandError::Layout(format!(
                    "mode '{}' selects no element",
                    mode.name()
                )));
            }
            masks.push(mask.bits().collect());
        }
        Ok(ModeMasks { masks })
    }

    pub fn mask(&self, mode: NamedMode) -> &[bool] {
        let index = NamedMode::ALL
            .iter()
            .position(|&m| m == mode)
            .expect("ALL lists every mode");
        &self.masks[index]
    }
}
