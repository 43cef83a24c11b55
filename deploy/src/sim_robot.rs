//! The simulated H1 as a [`RobotInterface`] backend: one world of the configured engine (rapier or MuJoCo)
//! with the training environment's physics settings.
//!
//! A position command runs the simulator's PD law with the command's gains for one control period
//! (`decimation` physics steps, 4 × 5 ms by default: 50 Hz), as the training environment does; a damping
//! command sets every stiffness to zero and keeps only the damping. Each state is stamped with the clock
//! of the loop: the simulated time (control periods stepped so far) or the wall clock.

use std::time::Instant;

use hover_actor::sim::{simulator, PhysicsParams, SimConfig, SimError, Simulator};
use hover_core::robot::RobotModel;
use hover_core::state::RobotState;

use crate::robot_interface::{JointCommand, RobotInterface, StateSample};

/// Where state timestamps come from.
#[derive(Clone, Copy, Debug)]
pub enum StampClock {
    /// Simulated seconds: the number of control periods stepped times the period.
    Simulated,
    /// Seconds since this instant (the loop's start), read when the physics step ends.
    Wall(Instant),
}

/// The simulated robot.
pub struct SimRobot {
    sim: Box<dyn Simulator>,
    nominal: PhysicsParams,
    params: PhysicsParams,
    clock: StampClock,
    steps: u64,
    sample: StateSample,
    efforts: Vec<f64>,
    /// Wall seconds the last `write_command` spent stepping physics.
    last_step_seconds: f64,
}

impl SimRobot {
    /// A robot in `initial` state, stepped with `config` (the training environment's simulation settings).
    pub fn new(
        model: &RobotModel,
        config: &SimConfig,
        initial: &RobotState,
        clock: StampClock,
    ) -> Result<SimRobot, SimError> {
        let nominal = PhysicsParams::nominal(model);
        let mut sim = simulator(model, config, &nominal)?;
        sim.reset(initial)?;
        let mut robot = SimRobot {
            params: nominal.clone(),
            nominal,
            clock,
            steps: 0,
            sample: StateSample {
                state: sim.state(),
                timestamp: 0.0,
            },
            efforts: vec![0.0; model.num_joints()],
            last_step_seconds: 0.0,
            sim,
        };
        robot.sample.timestamp = robot.now();
        Ok(robot)
    }

    /// Switches the clock the states are stamped with (the current state is stamped anew): build the
    /// robot, start the loop's clock, then hand it here, so that building does not eat into the first
    /// period.
    pub fn set_stamp_clock(&mut self, clock: StampClock) {
        self.clock = clock;
        self.sample.timestamp = self.now();
    }

    /// Seconds of one control period.
    pub fn control_period(&self) -> f64 {
        self.sim.config().control_dt()
    }

    /// Wall seconds the last command's physics steps took.
    pub fn last_step_seconds(&self) -> f64 {
        self.last_step_seconds
    }

    /// True while a body other than a foot touches the ground.
    pub fn non_foot_ground_contact(&self) -> bool {
        self.sim.non_foot_ground_contact()
    }

    fn now(&self) -> f64 {
        match self.clock {
            StampClock::Simulated => self.steps as f64 * self.control_period(),
            StampClock::Wall(start) => start.elapsed().as_secs_f64(),
        }
    }

    /// Gain scales relative to the model's gains; a joint whose model gain is zero keeps scale 1.
    fn set_gains(&mut self, stiffness: Option<&[f64]>, damping: &[f64]) -> Result<(), SimError> {
        let model = self.sim.model();
        let n = model.num_joints();
        let mut params = self.nominal.clone();
        for j in 0..n {
            let joint = &model.joints[j];
            let ratio = |wanted: f64, base: f64| if base > 0.0 { wanted / base } else { 1.0 };
            params.stiffness_scales[j] = stiffness.map_or(0.0, |k| ratio(k[j], joint.stiffness));
            params.damping_scales[j] = ratio(damping[j], joint.damping);
        }
        if params != self.params {
            self.sim.set_physics_params(&params)?;
            self.params = params;
        }
        Ok(())
    }
}

impl RobotInterface for SimRobot {
    type Error = SimError;

    fn read_state(&mut self) -> Result<StateSample, SimError> {
        Ok(self.sample.clone())
    }

    fn efforts(&self) -> Option<&[f64]> {
        Some(&self.efforts)
    }

    fn restart(&mut self, state: &RobotState) -> Result<bool, SimError> {
        self.sim.reset(state)?;
        self.efforts.fill(0.0);
        self.sample = StateSample {
            state: self.sim.state(),
            timestamp: self.now(),
        };
        Ok(true)
    }

    fn write_command(&mut self, command: &JointCommand) -> Result<(), SimError> {
        let n = self.sim.model().num_joints();
        let started = Instant::now();
        match command {
            JointCommand::Position {
                targets,
                stiffness,
                damping,
            } => {
                for (what, len) in [
                    ("targets", targets.len()),
                    ("stiffness", stiffness.len()),
                    ("damping", damping.len()),
                ] {
                    if len != n {
                        return Err(SimError::Length {
                            what,
                            expected: n,
                            got: len,
                        });
                    }
                }
                self.set_gains(Some(stiffness.as_slice()), damping)?;
                self.sim.set_joint_targets(targets)?;
            }
            JointCommand::Damping { damping } => {
                if damping.len() != n {
                    return Err(SimError::Length {
                        what: "damping",
                        expected: n,
                        got: damping.len(),
                    });
                }
                self.set_gains(None, damping)?;
                // With zero stiffness the target only matters through the velocity term, which is zero.
                let here = self.sim.joint_positions();
                self.sim.set_joint_targets(&here)?;
            }
        }
        let decimation = self.sim.config().decimation;
        self.efforts.fill(0.0);
        for _ in 0..decimation {
            self.sim.step();
            for (sum, t) in self.efforts.iter_mut().zip(self.sim.applied_torques()) {
                *sum += t / decimation as f64;
            }
        }
        self.steps += 1;
        self.last_step_seconds = started.elapsed().as_secs_f64();
        self.sample = StateSample {
            state: self.sim.state(),
            timestamp: self.now(),
        };
        Ok(())
    }
}
