//! Backpressure on the trajectory stream: the learner grants credit (how many chunks may be in flight)
//! in every ack; the actor sends only while it has credit left.

use crate::v1::TrajectoryAck;

/// An ack that does not belong to the stream.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum CreditError {
    #[error("ack.sequence: {got} acknowledges no chunk in flight (expected {expected:?})")]
    UnexpectedAck { expected: Option<u64>, got: u64 },
}

/// Actor-side window: chunks `[first_unacked, next_sequence)` are in flight.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CreditWindow {
    credit: u32,
    first_unacked: u64,
    next_sequence: u64,
}

impl CreditWindow {
    /// Starts with `initial_credit` chunks allowed before the first ack.
    pub fn new(initial_credit: u32) -> Self {
        Self {
            credit: initial_credit,
            first_unacked: 0,
            next_sequence: 0,
        }
    }

    /// Chunks sent and not yet acknowledged.
    pub fn in_flight(&self) -> u64 {
        self.next_sequence - self.first_unacked
    }

    /// Whether one more chunk may be sent now.
    pub fn may_send(&self) -> bool {
        self.in_flight() < self.credit as u64
    }

    /// Takes the sequence number for the next chunk, or `None` while the credit is used up.
    pub fn next_to_send(&mut self) -> Option<u64> {
        if !self.may_send() {
            return None;
        }
        let sequence = self.next_sequence;
        self.next_sequence += 1;
        Some(sequence)
    }

    /// Applies an ack: acks arrive in the order the chunks were sent, each carrying the new credit.
    pub fn on_ack(&mut self, ack: &TrajectoryAck) -> Result<(), CreditError> {
        if self.in_flight() == 0 || ack.sequence != self.first_unacked {
            let expected = (self.in_flight() > 0).then_some(self.first_unacked);
            return Err(CreditError::UnexpectedAck {
                expected,
                got: ack.sequence,
            });
        }
        self.first_unacked += 1;
        self.credit = ack.credit;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ack(sequence: u64, credit: u32) -> TrajectoryAck {
        TrajectoryAck {
            sequence,
            credit,
            accepted: true,
            ..Default::default()
        }
    }

    #[test]
    fn sending_stops_when_credit_is_used_and_resumes_on_ack() {
        let mut window = CreditWindow::new(2);
        assert_eq!(window.next_to_send(), Some(0));
        assert_eq!(window.next_to_send(), Some(1));
        assert_eq!(window.next_to_send(), None);
        window.on_ack(&ack(0, 2)).unwrap();
        assert_eq!(window.next_to_send(), Some(2));
        assert_eq!(window.next_to_send(), None);
    }

    #[test]
    fn zero_credit_pauses_the_actor() {
        let mut window = CreditWindow::new(1);
        window.next_to_send().unwrap();
        window.on_ack(&ack(0, 0)).unwrap();
        assert!(!window.may_send());
    }

    #[test]
    fn acks_out_of_order_or_unsent_are_refused() {
        let mut window = CreditWindow::new(4);
        assert_eq!(
            window.on_ack(&ack(0, 4)),
            Err(CreditError::UnexpectedAck { expected: None, got: 0 })
        );
        window.next_to_send().unwrap();
        window.next_to_send().unwrap();
        assert_eq!(
            window.on_ack(&ack(1, 4)),
            Err(CreditError::UnexpectedAck {
                expected: Some(0),
                got: 1
            })
        );
    }
}
