//! Command inputs at run time, and the per-element masking of inputs that stop updating.
//!
//! A command is a fixed list of named elements (HOVER's is 49: 23 keypoint positions of 3 numbers, 19
//! joint angles and 7 root terms of one number each). Sources — a VR headset, a joystick, a motion
//! player — each provide some elements and stamp every value with the time it was measured. The
//! [`CommandBuffer`] keeps the latest value of each element and masks an element out once its last
//! update is older than a timeout, so that a headset that loses a hand leaves that hand unconstrained
//! instead of frozen at its last position.
//!
//! Nothing here knows HOVER's 49 elements: the layout is passed in as a [`CommandLayout`] of names and
//! widths. The run-time wiring builds it from the element table of `hover_core::command`, and the mode
//! masks ([`crate::command_mode::ModeMasks`]) from that module's mode definitions.

use serde::Serialize;

/// Errors of command layouts and element updates.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CommandError {
    #[error("command layout: {0}")]
    Layout(String),
    #[error("command element {element} does not exist (the layout has {len})")]
    UnknownElement { element: usize, len: usize },
    #[error("command element '{name}': expected {expected} values, got {got}")]
    WrongWidth { name: String, expected: usize, got: usize },
    #[error("command element '{name}': value {index} is not finite ({value})")]
    NonFiniteValue { name: String, index: usize, value: f64 },
    #[error("command element '{name}': the timestamp is not finite ({timestamp})")]
    NonFiniteTimestamp { name: String, timestamp: f64 },
}

/// One element of the command: a name and how many numbers it holds.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct CommandElement {
    pub name: String,
    pub width: usize,
}

/// The elements of the command, in order, and where each one's numbers lie in the flat command vector.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CommandLayout {
    elements: Vec<CommandElement>,
    offsets: Vec<usize>,
    width: usize,
}

impl CommandLayout {
    /// A layout of uniquely named elements, each at least one number wide.
    pub fn new(elements: Vec<CommandElement>) -> Result<CommandLayout, CommandError> {
        if elements.is_empty() {
            return Err(CommandError::Layout("it has no elements".into()));
        }
        let mut offsets = Vec::with_capacity(elements.len());
        let mut width = 0;
        for (i, element) in elements.iter().enumerate() {
            if element.name.is_empty() {
                return Err(CommandError::Layout(format!("element {i} has no name")));
            }
            if element.width == 0 {
                return Err(CommandError::Layout(format!("element '{}' has width 0", element.name)));
            }
            if elements[..i].iter().any(|e| e.name == element.name) {
                return Err(CommandError::Layout(format!(
                    "element '{}' appears twice",
                    element.name
                )));
            }
            offsets.push(width);
            width += element.width;
        }
        Ok(CommandLayout {
            elements,
            offsets,
            width,
        })
    }

    /// The number of elements (one mask bit each).
    pub fn len(&self) -> usize {
        self.elements.len()
    }

    pub fn is_empty(&self) -> bool {
        self.elements.is_empty()
    }

    /// The length of the flat command vector.
    pub fn width(&self) -> usize {
        self.width
    }

    pub fn elements(&self) -> &[CommandElement] {
        &self.elements
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.elements.iter().map(|e| e.name.as_str())
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.elements.iter().position(|e| e.name == name)
    }

    /// Where element `index`'s numbers lie in the flat command vector.
    pub fn range(&self, index: usize) -> std::ops::Range<usize> {
        self.offsets[index]..self.offsets[index] + self.elements[index].width
    }
}

/// A value of one command element and the time it was measured.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementSample {
    /// Index into the [`CommandLayout`].
    pub element: usize,
    /// Seconds on the loop's monotonic clock.
    pub timestamp: f64,
    pub values: Vec<f64>,
}

/// An input device or program that provides some of the command's elements.
pub trait CommandSource {
    type Error: std::error::Error + Send + Sync + 'static;

    /// Appends to `out` the elements this source provides at `now`, each with the time it was last
    /// updated. A source that has lost an element either leaves it out or repeats its old timestamp; it
    /// must never restamp an old value as new.
    fn poll(&mut self, now: f64, out: &mut Vec<ElementSample>) -> Result<(), Self::Error>;
}

/// The command the policy sees: values with masked-out elements zeroed, and the mask.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MaskedCommand {
    /// Flat, `CommandLayout::width` long.
    pub values: Vec<f64>,
    /// One bit per element: true where the element constrains the policy.
    pub mask: Vec<bool>,
    /// The newest update among the unmasked elements; `None` when all are masked.
    pub newest_update: Option<f64>,
}

/// The latest value of every element, and which ones are fresh.
#[derive(Clone, Debug)]
pub struct CommandBuffer {
    layout: CommandLayout,
    values: Vec<f64>,
    updated_at: Vec<Option<f64>>,
    timeout: f64,
}

impl CommandBuffer {
    /// An empty buffer: every element masked until a source provides it. An element is masked once its
    /// last update is more than `timeout` seconds old.
    pub fn new(layout: CommandLayout, timeout: f64) -> Result<CommandBuffer, CommandError> {
        if !(timeout.is_finite() && timeout > 0.0) {
            return Err(CommandError::Layout(format!(
                "the element timeout must be a positive number of seconds, got {timeout}"
            )));
        }
        Ok(CommandBuffer {
            values: vec![0.0; layout.width()],
            updated_at: vec![None; layout.len()],
            layout,
            timeout,
        })
    }

    pub fn layout(&self) -> &CommandLayout {
        &self.layout
    }

    /// Takes a sample in. A sample older than what the buffer holds is ignored (it arrived late); a bad
    /// sample is rejected with the element's name and leaves the buffer as it was.
    pub fn apply(&mut self, sample: &ElementSample) -> Result<(), CommandError> {
        let Some(element) = self.layout.elements.get(sample.element) else {
            return Err(CommandError::UnknownElement {
                element: sample.element,
                len: self.layout.len(),
            });
        };
        if sample.values.len() != element.width {
            return Err(CommandError::WrongWidth {
                name: element.name.clone(),
                expected: element.width,
                got: sample.values.len(),
            });
        }
        if let Some((index, &value)) = sample.values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CommandError::NonFiniteValue {
                name: element.name.clone(),
                index,
                value,
            });
        }
        if !sample.timestamp.is_finite() {
            return Err(CommandError::NonFiniteTimestamp {
                name: element.name.clone(),
                timestamp: sample.timestamp,
            });
        }
        if self.updated_at[sample.element].is_some_and(|t| t > sample.timestamp) {
            return Ok(());
        }
        let range = self.layout.range(sample.element);
        self.values[range].copy_from_slice(&sample.values);
        self.updated_at[sample.element] = Some(sample.timestamp);
        Ok(())
    }

    /// True for each element whose last update lies within the timeout of `now`.
    pub fn fresh_mask(&self, now: f64) -> Vec<bool> {
        self.updated_at
            .iter()
            .map(|t| t.is_some_and(|t| (now - t).abs() <= self.timeout))
            .collect()
    }

    /// The command at `now` for the elements `wanted` asks for (the active mode's mask): an element is
    /// unmasked when it is wanted and fresh. Masked elements read as zero, never as a stale value.
    pub fn masked_command(&self, now: f64, wanted: &[bool]) -> MaskedCommand {
        let fresh = self.fresh_mask(now);
        let mut values = vec![0.0; self.layout.width()];
        let mut mask = vec![false; self.layout.len()];
        let mut newest_update: Option<f64> = None;
        for i in 0..self.layout.len() {
            if fresh[i] && wanted.get(i).copied().unwrap_or(false) {
                mask[i] = true;
                let range = self.layout.range(i);
                values[range.clone()].copy_from_slice(&self.values[range]);
                let t = self.updated_at[i].expect("fresh elements have been updated");
                newest_update = Some(newest_update.map_or(t, |n| n.max(t)));
            }
        }
        MaskedCommand {
            values,
            mask,
            newest_update,
        }
    }
}
