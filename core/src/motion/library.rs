//! A named collection of clips, and the draw of (clip, start time) that begins each episode.

use rand::Rng;

use super::{MotionClip, MotionError};

#[derive(Clone, Debug, Default)]
pub struct MotionLibrary {
    clips: Vec<MotionClip>,
    /// The running sum of the clips' weights, clip by clip: an episode's draw searches it instead of
    /// reading every clip (a library of thousands of clips is drawn from at every reset).
    cumulative_weights: Vec<f64>,
}

impl MotionLibrary {
    pub fn new() -> MotionLibrary {
        MotionLibrary::default()
    }

    /// Adds a clip; names are unique within a library.
    pub fn push(&mut self, clip: MotionClip) -> Result<(), MotionError> {
        if self.index_of(&clip.name).is_some() {
            return Err(MotionError::invalid(
                &clip.name,
                "the library already has a clip of this name",
            ));
        }
        if !(clip.weight.is_finite() && clip.weight >= 0.0) {
            return Err(MotionError::invalid(
                &clip.name,
                format!("weight {} is not >= 0", clip.weight),
            ));
        }
        let total = self.cumulative_weights.last().copied().unwrap_or(0.0);
        self.cumulative_weights.push(total + clip.weight);
        self.clips.push(clip);
        Ok(())
    }

    /// The clips whose names start with one of `prefixes` (all clips when `prefixes` is empty); an error
    /// names a prefix that matches nothing, so a typo does not silently train on fewer motions.
    pub fn with_prefixes(&self, prefixes: &[String]) -> Result<MotionLibrary, MotionError> {
        if prefixes.is_empty() {
            return Ok(self.clone());
        }
        if let Some(unmatched) = prefixes
            .iter()
            .find(|p| !self.clips.iter().any(|c| c.name.starts_with(p.as_str())))
        {
            return Err(MotionError::invalid(
                unmatched,
                "no clip of the library starts with this prefix",
            ));
        }
        let mut library = MotionLibrary::new();
        for clip in self
            .clips
            .iter()
            .filter(|c| prefixes.iter().any(|p| c.name.starts_with(p.as_str())))
        {
            library.push(clip.clone())?;
        }
        Ok(library)
    }

    pub fn clips(&self) -> &[MotionClip] {
        &self.clips
    }

    pub fn len(&self) -> usize {
        self.clips.len()
    }

    pub fn is_empty(&self) -> bool {
        self.clips.is_empty()
    }

    pub fn get(&self, index: usize) -> Option<&MotionClip> {
        self.clips.get(index)
    }

    pub fn by_name(&self, name: &str) -> Option<&MotionClip> {
        self.index_of(name).map(|i| &self.clips[i])
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.clips.iter().position(|c| c.name == name)
    }

    /// `base`, or `base_2`, `base_3`, ... when the library already has a clip of that name.
    pub fn unique_name(&self, base: &str) -> String {
        let mut name = base.to_string();
        let mut n = 1;
        while self.index_of(&name).is_some() {
            n += 1;
            name = format!("{base}_{n}");
        }
        name
    }

    /// A text table of the clips: name, frames, rate, duration, looping, weight and retarget fit.
    pub fn summary_table(&self) -> String {
        let width = self.clips.iter().map(|c| c.name.len()).max().unwrap_or(4).max(4);
        let mut out = format!(
            "{:<width$}  {:>7}  {:>5}  {:>8}  {:>4}  {:>6}  {:>8}  {:>8}  {:>7}\n",
            "clip", "frames", "fps", "duration", "loop", "weight", "mean mm", "max mm", "clamped"
        );
        for c in &self.clips {
            let (mean, max, clamped) = match c.fit {
                Some(f) => (
                    format!("{:.1}", f.mean_error_mm),
                    format!("{:.1}", f.max_error_mm),
                    f.clamped_frames.to_string(),
                ),
                None => ("-".into(), "-".into(), "-".into()),
            };
            out.push_str(&format!(
                "{:<width$}  {:>7}  {:>5.1}  {:>7.2}s  {:>4}  {:>6.2}  {mean:>8}  {max:>8}  {clamped:>7}\n",
                c.name,
                c.num_frames(),
                c.fps,
                c.duration(),
                if c.looping { "yes" } else { "no" },
                c.weight,
            ));
        }
        out.push_str(&format!(
            "{} clips, {:.1} s in all\n",
            self.len(),
            self.total_duration()
        ));
        out
    }

    /// Sum of all clip durations in seconds.
    pub fn total_duration(&self) -> f64 {
        self.clips.iter().map(MotionClip::duration).sum()
    }

    /// Draws a clip index with probability proportional to its weight (uniformly when every weight is
    /// zero). `None` for an empty library.
    pub fn sample_clip<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<usize> {
        let total = *self.cumulative_weights.last()?;
        if total <= 0.0 {
            return Some(rng.random_range(0..self.clips.len()));
        }
        let x = rng.random::<f64>() * total;
        // The first clip whose running sum passes x: a zero-weight clip's sum equals its predecessor's,
        // so it is never the first.
        match self.cumulative_weights.partition_point(|&sum| sum <= x) {
            i if i < self.clips.len() => Some(i),
            // x rounded up to the total.
            _ => self.clips.iter().rposition(|c| c.weight > 0.0),
        }
    }

    /// Draws the start of an episode: a clip by weight and a start time uniform over the clip (reference
    /// state initialisation). A non-looping clip's start leaves at least `min_remaining` seconds of it
    /// where the clip is that long.
    pub fn sample_episode_start<R: Rng + ?Sized>(&self, rng: &mut R, min_remaining: f64) -> Option<(usize, f64)> {
        let index = self.sample_clip(rng)?;
        let clip = &self.clips[index];
        let span = if clip.looping {
            clip.duration()
        } else {
            (clip.duration() - min_remaining.max(0.0)).max(0.0)
        };
        let start = if span > 0.0 { rng.random::<f64>() * span } else { 0.0 };
        Some((index, start))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::builtin;
    use rand::SeedableRng;

    #[test]
    fn episode_starts_are_deterministic_for_a_seed() {
        let lib = builtin::library();
        let draw = |seed| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            (0..20)
                .map(|_| lib.sample_episode_start(&mut rng, 1.0).unwrap())
                .collect::<Vec<_>>()
        };
        assert_eq!(draw(7), draw(7));
        assert_ne!(draw(7), draw(8));
    }

    #[test]
    fn clips_are_drawn_by_weight_and_starts_stay_inside() {
        let mut lib = builtin::library();
        let mut clips: Vec<MotionClip> = lib.clips().iter().take(3).cloned().collect();
        clips[0].weight = 0.0;
        clips[1].weight = 1.0;
        clips[2].weight = 3.0;
        lib = MotionLibrary::new();
        for c in clips {
            lib.push(c).unwrap();
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut counts = [0usize; 3];
        for _ in 0..4000 {
            let (i, t) = lib.sample_episode_start(&mut rng, 1.0).unwrap();
            counts[i] += 1;
            let clip = lib.get(i).unwrap();
            assert!(t >= 0.0 && t <= clip.duration());
            if !clip.looping {
                assert!(t <= clip.duration() - 1.0 + 1e-9);
            }
        }
        assert_eq!(counts[0], 0);
        let ratio = counts[2] as f64 / counts[1] as f64;
        assert!((2.6..3.4).contains(&ratio), "{counts:?}");
    }

    /// The draw searches the running sums of the weights; it picks the clip that walking the clips and
    /// subtracting each weight picks, zero weights (first, between and last) included.
    #[test]
    fn a_draw_by_running_sums_picks_the_clip_a_walk_over_the_weights_picks() {
        let weights = [0.0, 1.0, 3.0, 0.0, 2.5, 0.5, 0.0];
        let mut lib = MotionLibrary::new();
        for (clip, &weight) in builtin::library().clips().iter().zip(&weights) {
            let mut clip = clip.clone();
            clip.weight = weight;
            lib.push(clip).unwrap();
        }
        let walk = |rng: &mut rand_chacha::ChaCha8Rng| {
            let mut x = rng.random::<f64>() * weights.iter().sum::<f64>();
            for (i, w) in weights.iter().enumerate() {
                if x < *w {
                    return i;
                }
                x -= w;
            }
            unreachable!("x is below the total")
        };
        let (mut searched, mut walked) = (
            rand_chacha::ChaCha8Rng::seed_from_u64(5),
            rand_chacha::ChaCha8Rng::seed_from_u64(5),
        );
        for _ in 0..10_000 {
            assert_eq!(lib.sample_clip(&mut searched), Some(walk(&mut walked)));
        }
        assert_eq!(MotionLibrary::new().sample_clip(&mut searched), None);
    }

    #[test]
    fn prefixes_select_clips_and_a_prefix_matching_nothing_is_named() {
        let lib = builtin::library();
        let standing = lib.with_prefixes(&["wave_".into(), "reach_".into()]).unwrap();
        assert!(!standing.is_empty());
        assert!(standing
            .clips()
            .iter()
            .all(|c| c.name.starts_with("wave_") || c.name.starts_with("reach_")));
        assert_eq!(lib.with_prefixes(&[]).unwrap().len(), lib.len());
        let error = lib.with_prefixes(&["wav_".into()]).unwrap_err().to_string();
        assert!(error.contains("wav_"), "{error}");
    }

    #[test]
    fn names_are_unique() {
        let lib = builtin::library();
        let mut again = MotionLibrary::new();
        again.push(lib.clips()[0].clone()).unwrap();
        assert!(again.push(lib.clips()[0].clone()).is_err());
        let name = &lib.clips()[0].name;
        assert_eq!(again.unique_name(name), format!("{name}_2"));
        assert_eq!(again.unique_name("other"), "other");
    }

    #[test]
    fn summary_table_lists_every_clip() {
        let lib = builtin::library();
        let table = lib.summary_table();
        assert_eq!(table.lines().count(), lib.len() + 2);
        assert!(table.contains("walk_0.5mps"));
    }
}
