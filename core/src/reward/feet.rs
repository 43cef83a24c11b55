//! Foot contact bookkeeping across steps: air time and the highest lift of the current swing.

use crate::math::{DQuat, DVec3};

/// One foot's state at a policy step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootState {
    /// World-frame net contact force on the foot (N).
    pub contact_force: DVec3,
    /// World-frame linear velocity of the foot body.
    pub linear_velocity: DVec3,
    /// World rotation of the foot body.
    pub rotation: DQuat,
    /// Height of the foot body above the ground (m).
    pub height: f64,
}

/// What happened to one foot at this step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FootEvent {
    pub in_contact: bool,
    /// The foot touched down at this step after being in the air.
    pub first_contact: bool,
    /// Duration of the swing that ended at this step (touchdown step included); 0 without touchdown.
    pub last_air_time: f64,
    /// Highest foot height during that swing, touchdown step included; 0 without touchdown.
    pub max_height_in_air: f64,
}

/// Per-environment foot state carried between steps. Feet start on the ground.
#[derive(Clone, Debug, PartialEq)]
pub struct FeetTracker {
    in_contact: Vec<bool>,
    air_time: Vec<f64>,
    max_height: Vec<f64>,
}

impl FeetTracker {
    pub fn new(num_feet: usize) -> FeetTracker {
        FeetTracker {
            in_contact: vec![true; num_feet],
            air_time: vec![0.0; num_feet],
            max_height: vec![0.0; num_feet],
        }
    }

    pub fn num_feet(&self) -> usize {
        self.in_contact.len()
    }

    /// Back to both feet on the ground (at an episode's start).
    pub fn reset(&mut self) {
        self.in_contact.fill(true);
        self.air_time.fill(0.0);
        self.max_height.fill(0.0);
    }

    /// Advances one policy step of `dt` seconds; `events` receives one event per foot.
    pub fn update(&mut self, feet: &[FootState], contact_threshold: f64, dt: f64, events: &mut [FootEvent]) {
        for (i, (foot, event)) in feet.iter().zip(events.iter_mut()).enumerate().take(self.num_feet()) {
            let contact = foot.contact_force.length() > contact_threshold;
            let was_in_contact = self.in_contact[i];
            self.max_height[i] = self.max_height[i].max(foot.height);
            *event = FootEvent {
                in_contact: contact,
                ..FootEvent::default()
            };
            if contact {
                if !was_in_contact {
                    event.first_contact = true;
                    event.last_air_time = self.air_time[i] + dt;
                    event.max_height_in_air = self.max_height[i];
                }
                self.air_time[i] = 0.0;
                self.max_height[i] = 0.0;
            } else {
                self.air_time[i] += dt;
            }
            self.in_contact[i] = contact;
        }
    }
}
