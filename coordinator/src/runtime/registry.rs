//! Participants of the run: who registered, their last heartbeat and stats, and who is alive.

use std::collections::HashMap;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use hover_proto::{ParticipantInfo, ParticipantStats, Role};

#[derive(Clone, Debug)]
struct Participant {
    role: Role,
    instance_id: String,
    last_heartbeat: Instant,
    last_heartbeat_unix_ms: i64,
    stats: ParticipantStats,
    advertise_address: String,
}

/// Participants by assigned id.
#[derive(Debug, Default)]
pub struct Registry {
    participants: HashMap<String, Participant>,
    next_actor: u64,
}

fn unix_ms() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as i64)
}

impl Registry {
    /// Registers (or registers again) `instance_id`; the same instance keeps its id.
    pub fn register(&mut self, role: Role, instance_id: &str, advertise_address: &str) -> String {
        let existing = self
            .participants
            .iter()
            .find(|(_, p)| p.instance_id == instance_id && p.role == role)
            .map(|(id, _)| id.clone());
        let id = existing.unwrap_or_else(|| match role {
            Role::Learner => format!("learner-{instance_id}"),
            _ => {
                self.next_actor += 1;
                format!("actor-{}", self.next_actor)
            }
        });
        self.participants.insert(
            id.clone(),
            Participant {
                role,
                instance_id: instance_id.to_string(),
                last_heartbeat: Instant::now(),
                last_heartbeat_unix_ms: unix_ms(),
                stats: ParticipantStats::default(),
                advertise_address: advertise_address.to_string(),
            },
        );
        id
    }

    /// Records a heartbeat; false when the id is unknown (the participant must register again).
    pub fn heartbeat(&mut self, id: &str, stats: Option<ParticipantStats>) -> bool {
        match self.participants.get_mut(id) {
            Some(p) => {
                p.last_heartbeat = Instant::now();
                p.last_heartbeat_unix_ms = unix_ms();
                if let Some(stats) = stats {
                    p.stats = stats;
                }
                true
            }
            None => false,
        }
    }

    /// Whether `id` is registered and heard from within `timeout`.
    pub fn is_alive(&self, id: &str, timeout: Duration) -> bool {
        self.participants
            .get(id)
            .is_some_and(|p| p.last_heartbeat.elapsed() < timeout)
    }

    /// The role `id` registered with, if it is registered.
    pub fn role_of(&self, id: &str) -> Option<Role> {
        self.participants.get(id).map(|p| p.role)
    }

    /// The address of the most recently heard-from live learner.
    pub fn learner_address(&self, timeout: Duration) -> Option<String> {
        self.participants
            .values()
            .filter(|p| p.role == Role::Learner && p.last_heartbeat.elapsed() < timeout)
            .max_by_key(|p| p.last_heartbeat)
            .map(|p| p.advertise_address.clone())
    }

    /// The live learner's stats.
    pub fn learner_stats(&self, timeout: Duration) -> Option<ParticipantStats> {
        self.participants
            .values()
            .filter(|p| p.role == Role::Learner && p.last_heartbeat.elapsed() < timeout)
            .max_by_key(|p| p.last_heartbeat)
            .map(|p| p.stats.clone())
    }

    /// Drops participants silent for longer than `forget_after`.
    pub fn forget_silent(&mut self, forget_after: Duration) -> Vec<String> {
        let gone: Vec<String> = self
            .participants
            .iter()
            .filter(|(_, p)| p.last_heartbeat.elapsed() > forget_after)
            .map(|(id, _)| id.clone())
            .collect();
        for id in &gone {
            self.participants.remove(id);
        }
        gone
    }

    /// Everyone, sorted by id, alive when heard from within `timeout`.
    pub fn infos(&self, timeout: Duration) -> Vec<ParticipantInfo> {
        let mut infos: Vec<ParticipantInfo> = self
            .participants
            .iter()
            .map(|(id, p)| ParticipantInfo {
                assigned_id: id.clone(),
                role: p.role as i32,
                instance_id: p.instance_id.clone(),
                last_heartbeat_unix_ms: p.last_heartbeat_unix_ms,
                alive: p.last_heartbeat.elapsed() < timeout,
                stats: Some(p.stats.clone()),
            })
            .collect();
        infos.sort_by(|a, b| a.assigned_id.cmp(&b.assigned_id));
        infos
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_instance_keeps_its_id_and_unknown_ids_must_register() {
        let mut registry = Registry::default();
        let a = registry.register(Role::Actor, "host-1", "");
        let b = registry.register(Role::Actor, "host-2", "");
        assert_ne!(a, b);
        assert_eq!(registry.register(Role::Actor, "host-1", ""), a);
        assert!(registry.heartbeat(&a, None));
        assert!(!registry.heartbeat("actor-99", None));
        registry.register(Role::Learner, "gpu", "http://l:1");
        assert_eq!(
            registry.learner_address(Duration::from_secs(5)).as_deref(),
            Some("http://l:1")
        );
        assert_eq!(registry.infos(Duration::from_secs(5)).len(), 3);
        assert!(registry.is_alive(&a, Duration::from_secs(5)));
        assert!(!registry.is_alive(&a, Duration::ZERO));
        assert!(!registry.is_alive("actor-99", Duration::from_secs(5)));
        assert_eq!(registry.role_of(&b), Some(Role::Actor));
    }
}
