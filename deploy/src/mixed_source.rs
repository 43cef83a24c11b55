//! Two command sources mixed by element: one (a teleoperator) owns some elements, the other (a motion
//! clip) provides the rest. An owned element comes only from its owner, so when the teleoperator stops
//! sending it, the command buffer masks it out after the timeout; the clip never fills it in with a
//! target the operator did not ask for.

use hover_core::command::NamedMode;

use crate::command_mode::ModeMasks;
use crate::command_source::{CommandError, CommandLayout, CommandSource, ElementSample};

/// `owner`'s elements from `owner`, every other element from `rest`.
pub struct MixedSource<A, B> {
    owner: A,
    rest: B,
    owned: Vec<bool>,
    scratch: Vec<ElementSample>,
}

/// Either side's error, named by the side.
#[derive(Debug, thiserror::Error)]
pub enum MixedSourceError<A: std::error::Error + 'static, B: std::error::Error + 'static> {
    #[error("owning command source: {0}")]
    Owner(#[source] A),
    #[error("command source of the other elements: {0}")]
    Rest(#[source] B),
}

impl<A: CommandSource, B: CommandSource> MixedSource<A, B> {
    /// `owned` holds one flag per element of the command layout: true where `owner` provides it.
    pub fn new(owner: A, rest: B, owned: Vec<bool>) -> MixedSource<A, B> {
        MixedSource {
            owner,
            rest,
            owned,
            scratch: Vec::new(),
        }
    }

    pub fn owned(&self) -> &[bool] {
        &self.owned
    }
}

impl<A: CommandSource, B: CommandSource> CommandSource for MixedSource<A, B> {
    type Error = MixedSourceError<A::Error, B::Error>;

    fn poll(&mut self, now: f64, out: &mut Vec<ElementSample>) -> Result<(), Self::Error> {
        let owns = |owned: &[bool], s: &ElementSample| owned.get(s.element).copied().unwrap_or(false);
        self.scratch.clear();
        self.owner
            .poll(now, &mut self.scratch)
            .map_err(MixedSourceError::Owner)?;
        out.extend(self.scratch.drain(..).filter(|s| owns(&self.owned, s)));
        self.rest.poll(now, &mut self.scratch).map_err(MixedSourceError::Rest)?;
        out.extend(self.scratch.drain(..).filter(|s| !owns(&self.owned, s)));
        Ok(())
    }
}

/// The elements a list of names selects: each name is an element of `layout` or a mode (whose elements
/// are those its mask selects), e.g. `omnih2o` for a VR headset's head and hands, or
/// `root_lin_vel_x,root_lin_vel_y,root_ang_vel_z` for a joystick.
pub fn owned_elements(names: &[String], layout: &CommandLayout, masks: &ModeMasks) -> Result<Vec<bool>, CommandError> {
    let mut owned = vec![false; layout.len()];
    for name in names.iter().map(|n| n.trim()).filter(|n| !n.is_empty()) {
        if let Some(index) = layout.index_of(name) {
            owned[index] = true;
        } else if let Some(mode) = NamedMode::from_name(name) {
            select_mode(&mut owned, masks, mode);
        } else {
            return Err(CommandError::Layout(format!(
                "'{name}' is neither a command element ({}) nor a mode ({})",
                layout.names().collect::<Vec<_>>().join(", "),
                NamedMode::names().join(", ")
            )));
        }
    }
    if !owned.contains(&true) {
        return Err(CommandError::Layout("no command element was named".into()));
    }
    Ok(owned)
}

fn select_mode(owned: &mut [bool], masks: &ModeMasks, mode: NamedMode) {
    for (flag, &on) in owned.iter_mut().zip(masks.mask(mode)) {
        *flag |= on;
    }
}
