//! Per-episode command masks, drawn from a seeded RNG, and optional mode switches within an episode.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::validation::{check_finite, check_positive, check_probability, ValidationError};

use super::layout::{CommandLayout, ElementKind, Half};
use super::mask::CommandMask;
use super::modes::NamedMode;

/// How many redraws an empty mask gets before one random allowed element is turned on instead.
const MAX_REDRAWS: usize = 10_000;

/// Where masks come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaskSamplerConfig {
    /// The paper's sampler (Sec. "Command Mask"): for each half, each of its mode groups (upper:
    /// kinematic, joint; lower: kinematic, joint, root) is on with `mode_probability`; then each element
    /// of an enabled group stays on with `keep_probability` (the sparsity mask). Empty masks are redrawn.
    Paper {
        #[serde(default = "half_probability")]
        mode_probability: f64,
        #[serde(default = "half_probability")]
        keep_probability: f64,
    },
    /// The official code's sampler: one named mode per episode, picked with probability proportional to
    /// its weight, then, when `keep_probability` is given, each of its elements kept with that
    /// probability. Empty masks are redrawn.
    NamedModes {
        modes: Vec<WeightedMode>,
        #[serde(default)]
        keep_probability: Option<f64>,
    },
    /// Always the same named mode (a specialist's command space, or evaluation of one mode).
    Fixed { mode: NamedMode },
    /// The paper's sampler for most episodes and named modes for the rest: with `named_probability` an
    /// episode takes one of `modes` (by weight, every element of it on), otherwise the paper's mask. The
    /// paper's sampler almost never draws a mask as sparse as one hand or the head alone, the modes a
    /// headset or a joystick sends.
    PaperWithModes {
        #[serde(default = "half_probability")]
        mode_probability: f64,
        #[serde(default = "half_probability")]
        keep_probability: f64,
        named_probability: f64,
        modes: Vec<WeightedMode>,
    },
}

fn half_probability() -> f64 {
    0.5
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightedMode {
    pub mode: NamedMode,
    #[serde(default = "unit_weight")]
    pub weight: f64,
}

fn unit_weight() -> f64 {
    1.0
}

/// Whether and how often the mask is redrawn within an episode, so that mode transitions are trained and
/// can be measured. The paper keeps masks fixed for the whole episode (`never`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ModeSwitch {
    #[default]
    Never,
    /// Redraw with this probability at every policy step.
    PerStep { probability: f64 },
    /// Redraw at a rate of once per `steps` policy steps on average (probability `1 / steps` per step).
    MeanInterval { steps: f64 },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaskConfig {
    #[serde(default = "default_sampler")]
    pub sampler: MaskSamplerConfig,
    #[serde(default)]
    pub switch: ModeSwitch,
}

fn default_sampler() -> MaskSamplerConfig {
    MaskSamplerConfig::Paper {
        mode_probability: 0.5,
        keep_probability: 0.5,
    }
}

impl Default for MaskConfig {
    fn default() -> Self {
        MaskConfig {
            sampler: default_sampler(),
            switch: ModeSwitch::Never,
        }
    }
}

/// A sampler resolved against a command layout.
#[derive(Clone, Debug)]
pub struct MaskSampler {
    num_elements: usize,
    kind: SamplerKind,
    switch_probability: f64,
}

#[derive(Clone, Debug)]
enum SamplerKind {
    Paper {
        groups: Vec<Vec<usize>>,
        mode_probability: f64,
        keep_probability: f64,
    },
    Named {
        modes: Vec<NamedMode>,
        masks: Vec<CommandMask>,
        cumulative_weights: Vec<f64>,
        keep_probability: Option<f64>,
    },
    /// `named` with `named_probability`, else `paper`.
    Mixed {
        paper: Box<SamplerKind>,
        named: Box<SamplerKind>,
        named_probability: f64,
    },
}

impl MaskSampler {
    pub fn new(config: &MaskConfig, layout: &CommandLayout) -> Result<MaskSampler, ValidationError> {
        let kind = match &config.sampler {
            MaskSamplerConfig::Paper {
                mode_probability,
                keep_probability,
            } => paper_kind(layout, *mode_probability, *keep_probability)?,
            MaskSamplerConfig::NamedModes {
                modes,
                keep_probability,
            } => named_kind(layout, modes, *keep_probability)?,
            MaskSamplerConfig::Fixed { mode } => named_kind(
                layout,
                &[WeightedMode {
                    mode: *mode,
                    weight: 1.0,
                }],
                None,
            )?,
            MaskSamplerConfig::PaperWithModes {
                mode_probability,
                keep_probability,
                named_probability,
                modes,
            } => {
                check_positive_probability("mask.sampler.named_probability", *named_probability)?;
                SamplerKind::Mixed {
                    paper: Box::new(paper_kind(layout, *mode_probability, *keep_probability)?),
                    named: Box::new(named_kind(layout, modes, None)?),
                    named_probability: *named_probability,
                }
            }
        };
        Ok(MaskSampler {
            num_elements: layout.num_elements(),
            kind,
            switch_probability: switch_probability(&config.switch)?,
        })
    }

    /// The probability of a mask redraw at each policy step.
    pub fn switch_probability(&self) -> f64 {
        self.switch_probability
    }

    /// Draws an episode's mask; never all off.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> CommandMask {
        self.sample_with_mode(rng).1
    }

    /// Like [`Self::sample`], also naming the mode the mask came from (none for the paper's sampler), so
    /// that results can be reported per mode.
    pub fn sample_with_mode<R: Rng + ?Sized>(&self, rng: &mut R) -> (Option<NamedMode>, CommandMask) {
        for _ in 0..MAX_REDRAWS {
            let (mode, mask) = self.draw(rng);
            if !mask.is_all_off() {
                return (mode, mask);
            }
        }
        (None, self.fallback(rng))
    }

    /// Called once per policy step: with the switch probability, redraws `mask` and returns true.
    pub fn maybe_switch<R: Rng + ?Sized>(&self, mask: &mut CommandMask, rng: &mut R) -> bool {
        if self.switch_probability > 0.0 && rng.random_bool(self.switch_probability) {
            *mask = self.sample(rng);
            true
        } else {
            false
        }
    }

    fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> (Option<NamedMode>, CommandMask) {
        self.kind.draw(self.num_elements, rng)
    }

    /// One element, uniformly among those the sampler can turn on.
    fn fallback<R: Rng + ?Sized>(&self, rng: &mut R) -> CommandMask {
        let allowed = self.kind.allowed(self.num_elements);
        let mut mask = CommandMask::none(self.num_elements);
        if !allowed.is_empty() {
            mask.set(allowed[rng.random_range(0..allowed.len())], true);
        }
        mask
    }
}

impl SamplerKind {
    fn draw<R: Rng + ?Sized>(&self, num_elements: usize, rng: &mut R) -> (Option<NamedMode>, CommandMask) {
        let mut mask = CommandMask::none(num_elements);
        match self {
            SamplerKind::Paper {
                groups,
                mode_probability,
                keep_probability,
            } => {
                for group in groups {
                    if rng.random_bool(*mode_probability) {
                        for &e in group {
                            mask.set(e, rng.random_bool(*keep_probability));
                        }
                    }
                }
                (None, mask)
            }
            SamplerKind::Named {
                modes,
                masks,
                cumulative_weights,
                keep_probability,
            } => {
                let pick = pick_weighted(cumulative_weights, rng);
                for (e, on) in masks[pick].bits().enumerate() {
                    let keep = keep_probability.is_none_or(|p| rng.random_bool(p));
                    mask.set(e, on && keep);
                }
                (Some(modes[pick]), mask)
            }
            SamplerKind::Mixed {
                paper,
                named,
                named_probability,
            } => {
                if rng.random_bool(*named_probability) {
                    named.draw(num_elements, rng)
                } else {
                    paper.draw(num_elements, rng)
                }
            }
        }
    }

    /// The elements some draw can turn on.
    fn allowed(&self, num_elements: usize) -> Vec<usize> {
        match self {
            SamplerKind::Paper { groups, .. } => groups.iter().flatten().copied().collect(),
            SamplerKind::Named { masks, .. } => (0..num_elements).filter(|&e| masks.iter().any(|m| m.get(e))).collect(),
            SamplerKind::Mixed { paper, named, .. } => {
                let mut allowed = paper.allowed(num_elements);
                allowed.extend(named.allowed(num_elements));
                allowed.sort_unstable();
                allowed.dedup();
                allowed
            }
        }
    }
}

/// The paper's groups: every non-empty (half, kind) pair of the layout.
fn paper_kind(
    layout: &CommandLayout,
    mode_probability: f64,
    keep_probability: f64,
) -> Result<SamplerKind, ValidationError> {
    check_positive_probability("mask.sampler.mode_probability", mode_probability)?;
    check_positive_probability("mask.sampler.keep_probability", keep_probability)?;
    let mut groups = Vec::new();
    for half in [Half::Upper, Half::Lower] {
        for kind in [ElementKind::Kinematic, ElementKind::Joint, ElementKind::Root] {
            let group = layout.group(half, kind);
            if !group.is_empty() {
                groups.push(group);
            }
        }
    }
    Ok(SamplerKind::Paper {
        groups,
        mode_probability,
        keep_probability,
    })
}

fn named_kind(
    layout: &CommandLayout,
    modes: &[WeightedMode],
    keep_probability: Option<f64>,
) -> Result<SamplerKind, ValidationError> {
    if modes.is_empty() {
        return Err(ValidationError::invalid(
            "mask.sampler.modes",
            "needs at least one mode",
        ));
    }
    if let Some(p) = keep_probability {
        check_positive_probability("mask.sampler.keep_probability", p)?;
    }
    let mut masks = Vec::with_capacity(modes.len());
    let mut cumulative_weights = Vec::with_capacity(modes.len());
    let mut total = 0.0;
    for (i, m) in modes.iter().enumerate() {
        check_positive(&format!("mask.sampler.modes[{i}].weight"), m.weight)?;
        total += m.weight;
        cumulative_weights.push(total);
        masks.push(m.mode.mask(layout)?);
    }
    Ok(SamplerKind::Named {
        modes: modes.iter().map(|m| m.mode).collect(),
        masks,
        cumulative_weights,
        keep_probability,
    })
}

fn switch_probability(switch: &ModeSwitch) -> Result<f64, ValidationError> {
    match *switch {
        ModeSwitch::Never => Ok(0.0),
        ModeSwitch::PerStep { probability } => {
            check_probability("mask.switch.probability", probability)?;
            Ok(probability)
        }
        ModeSwitch::MeanInterval { steps } => {
            check_finite("mask.switch.steps", steps)?;
            if steps < 1.0 {
                return Err(ValidationError::invalid(
                    "mask.switch.steps",
                    format!("{steps} is below one step"),
                ));
            }
            Ok(1.0 / steps)
        }
    }
}

fn pick_weighted<R: Rng + ?Sized>(cumulative: &[f64], rng: &mut R) -> usize {
    let total = cumulative.last().copied().unwrap_or(0.0);
    let u = rng.random::<f64>() * total;
    cumulative.iter().position(|&c| u < c).unwrap_or(cumulative.len() - 1)
}

fn check_positive_probability(field: &str, p: f64) -> Result<(), ValidationError> {
    check_probability(field, p)?;
    if p == 0.0 {
        return Err(ValidationError::invalid(
            field,
            "must be above 0, or no mask could ever be drawn",
        ));
    }
    Ok(())
}
