//! A test double of a robot backend: a pure first-order kinematic model, not a simulation. Under a
//! position command each joint approaches its target with time constant `tau`; under damping its
//! velocity decays with time constant `tau`. It keeps a clock of its own, advanced by `advance`.

use std::convert::Infallible;

use hover_core::robot::RobotModel;
use hover_core::state::RobotState;
use hover_deploy::robot_interface::{JointCommand, RobotInterface, StateSample};

pub struct FirstOrderRobot {
    pub state: RobotState,
    pub tau: f64,
    pub clock: f64,
    /// When false the backend stops measuring: `read_state` repeats the last sample and its timestamp.
    pub measuring: bool,
    last_sample: StateSample,
    command: Option<JointCommand>,
}

impl FirstOrderRobot {
    pub fn standing(model: &RobotModel, tau: f64) -> FirstOrderRobot {
        let state = RobotState::default_standing(model);
        FirstOrderRobot {
            last_sample: StateSample {
                state: state.clone(),
                timestamp: 0.0,
            },
            state,
            tau,
            clock: 0.0,
            measuring: true,
            command: None,
        }
    }

    /// Integrates the last command over `dt` seconds.
    pub fn advance(&mut self, dt: f64) {
        let alpha = 1.0 - (-dt / self.tau).exp();
        match &self.command {
            Some(JointCommand::Position { targets, .. }) => {
                for ((q, qd), &target) in self.state.q.iter_mut().zip(&mut self.state.qd).zip(targets) {
                    let next = *q + alpha * (target - *q);
                    *qd = (next - *q) / dt;
                    *q = next;
                }
            }
            Some(JointCommand::Damping { .. }) | None => {
                for (q, qd) in self.state.q.iter_mut().zip(&mut self.state.qd) {
                    *qd *= 1.0 - alpha;
                    *q += *qd * dt;
                }
            }
        }
        self.clock += dt;
    }

    pub fn last_command(&self) -> Option<&JointCommand> {
        self.command.as_ref()
    }
}

impl RobotInterface for FirstOrderRobot {
    type Error = Infallible;

    fn read_state(&mut self) -> Result<StateSample, Infallible> {
        if self.measuring {
            self.last_sample = StateSample {
                state: self.state.clone(),
                timestamp: self.clock,
            };
        }
        Ok(self.last_sample.clone())
    }

    fn write_command(&mut self, command: &JointCommand) -> Result<(), Infallible> {
        self.command = Some(command.clone());
        Ok(())
    }
}
