//! Per-frame inverse kinematics: the root pose and joint angles that bring robot points to target
//! positions, by Levenberg–Marquardt on the weighted keypoint error with the analytic Jacobian.
//!
//! Why Levenberg–Marquardt: the problem is a small (6 + 19 unknowns), smooth least-squares problem
//! warm-started from the previous frame, where Gauss–Newton steps converge in a handful of iterations;
//! the damping makes it robust far from the solution (the first frame). Adam would need hundreds of
//! steps per frame. Joint limits are box constraints handled by projection with an active set: a joint
//! at a limit whose step points outward is held for that step.

use crate::kinematics;
use crate::math::{DQuat, DVec3, Pose};
use crate::robot::RobotModel;

/// A robot point: a body and an offset in its frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPoint {
    pub body: usize,
    pub offset: DVec3,
}

/// The unknowns of one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct IkState {
    pub root: Pose,
    pub q: Vec<f64>,
}

/// Weights of the terms besides the point error.
#[derive(Clone, Copy, Debug)]
pub struct IkWeights {
    /// On the squared joint-angle change from the previous frame (rad²).
    pub smoothness: f64,
    /// On the squared distance of the joint angles from the default pose: resolves directions the
    /// points do not determine.
    pub posture: f64,
}

pub struct IkSolver<'a> {
    model: &'a RobotModel,
    points: Vec<BodyPoint>,
    weights: Vec<f64>,
    /// `moves[point][joint]`: the joint lies on the chain from the root to the point's body.
    moves: Vec<Vec<bool>>,
    terms: IkWeights,
    default_q: Vec<f64>,
}

/// What one solve did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOutcome {
    pub iterations: usize,
    /// Some joint ended at a limit.
    pub at_limit: bool,
}

const DOF_ROOT: usize = 6;

impl<'a> IkSolver<'a> {
    pub fn new(model: &'a RobotModel, points: Vec<BodyPoint>, weights: Vec<f64>, terms: IkWeights) -> IkSolver<'a> {
        let moves = points
            .iter()
            .map(|p| model.joints.iter().map(|j| model.is_ancestor(j.body, p.body)).collect())
            .collect();
        IkSolver {
            model,
            points,
            weights,
            moves,
            terms,
            default_q: model.default_q(),
        }
    }

    /// World positions of the solver's points for a state.
    pub fn point_positions(&self, state: &IkState) -> Vec<DVec3> {
        let poses = kinematics::body_poses(self.model, &state.root, &state.q);
        self.points
            .iter()
            .map(|p| poses[p.body].transform_point(p.offset))
            .collect()
    }

    fn cost(&self, state: &IkState, targets: &[DVec3], previous_q: Option<&[f64]>) -> f64 {
        let positions = self.point_positions(state);
        let mut cost: f64 = positions
            .iter()
            .zip(targets)
            .zip(&self.weights)
            .map(|((p, t), w)| w * (*p - *t).length_squared())
            .sum();
        cost += self.regularisation(&state.q, previous_q);
        cost
    }

    fn regularisation(&self, q: &[f64], previous_q: Option<&[f64]>) -> f64 {
        let mut cost = 0.0;
        for (j, v) in q.iter().enumerate() {
            cost += self.terms.posture * (v - self.default_q[j]).powi(2);
            if let Some(prev) = previous_q {
                cost += self.terms.smoothness * (v - prev[j]).powi(2);
            }
        }
        cost
    }

    /// Improves `state` in place towards the targets; `previous_q` anchors the smoothness term.
    pub fn solve(
        &self,
        state: &mut IkState,
        targets: &[DVec3],
        previous_q: Option<&[f64]>,
        max_iterations: usize,
    ) -> IkOutcome {
        let nj = self.model.num_joints();
        let n = DOF_ROOT + nj;
        let mut lambda = 1e-3;
        let mut cost = self.cost(state, targets, previous_q);
        let mut iterations = 0;
        let mut normal = vec![0.0; n * n];
        let mut gradient = vec![0.0; n];
        while iterations < max_iterations {
            iterations += 1;
            self.normal_equations(state, targets, previous_q, &mut normal, &mut gradient);
            let mut improved = false;
            // Retry with more damping until the cost falls (or damping is hopeless).
            for _ in 0..8 {
                let Some(step) = self.constrained_step(state, &normal, &gradient, lambda) else {
                    lambda *= 10.0;
                    continue;
                };
                let candidate = self.apply(state, &step);
                let candidate_cost = self.cost(&candidate, targets, previous_q);
                if candidate_cost < cost {
                    let converged = cost - candidate_cost < 1e-12 * (1.0 + cost);
                    *state = candidate;
                    cost = candidate_cost;
                    lambda = (lambda * 0.3).max(1e-7);
                    improved = !converged;
                    break;
                }
                lambda *= 5.0;
            }
            if !improved {
                break;
            }
        }
        let at_limit = state
            .q
            .iter()
            .zip(&self.model.joints)
            .any(|(v, j)| *v <= j.lower + 1e-9 || *v >= j.upper - 1e-9);
        IkOutcome { iterations, at_limit }
    }

    /// JᵀWJ and JᵀWr of the whole cost, in the order (root translation, root rotation, joints).
    fn normal_equations(
        &self,
        state: &IkState,
        targets: &[DVec3],
        previous_q: Option<&[f64]>,
        normal: &mut [f64],
        gradient: &mut [f64],
    ) {
        let nj = self.model.num_joints();
        let n = DOF_ROOT + nj;
        normal.iter_mut().for_each(|v| *v = 0.0);
        gradient.iter_mut().for_each(|v| *v = 0.0);
        let poses = kinematics::body_poses(self.model, &state.root, &state.q);
        let axes = kinematics::joint_axes(self.model, &poses);
        let mut columns = vec![DVec3::ZERO; n];
        for (k, point) in self.points.iter().enumerate() {
            let w = self.weights[k];
            if w == 0.0 {
                continue;
            }
            let p = poses[point.body].transform_point(point.offset);
            let residual = p - targets[k];
            let arm = p - state.root.translation;
            columns[0] = DVec3::X;
            columns[1] = DVec3::Y;
            columns[2] = DVec3::Z;
            columns[3] = DVec3::X.cross(arm);
            columns[4] = DVec3::Y.cross(arm);
            columns[5] = DVec3::Z.cross(arm);
            for (j, (axis, anchor)) in axes.iter().enumerate() {
                columns[DOF_ROOT + j] = if self.moves[k][j] {
                    axis.cross(p - *anchor)
                } else {
                    DVec3::ZERO
                };
            }
            for a in 0..n {
                if columns[a] == DVec3::ZERO {
                    continue;
                }
                gradient[a] += w * columns[a].dot(residual);
                for b in a..n {
                    normal[a * n + b] += w * columns[a].dot(columns[b]);
                }
            }
        }
        for j in 0..nj {
            let d = DOF_ROOT + j;
            normal[d * n + d] += self.terms.posture;
            gradient[d] += self.terms.posture * (state.q[j] - self.default_q[j]);
            if let Some(prev) = previous_q {
                normal[d * n + d] += self.terms.smoothness;
                gradient[d] += self.terms.smoothness * (state.q[j] - prev[j]);
            }
        }
        for a in 0..n {
            for b in 0..a {
                normal[a * n + b] = normal[b * n + a];
            }
        }
    }

    /// The damped Gauss–Newton step, holding joints at a limit whose step would leave it.
    fn constrained_step(&self, state: &IkState, normal: &[f64], gradient: &[f64], lambda: f64) -> Option<Vec<f64>> {
        let n = gradient.len();
        let mut held = vec![false; n];
        for _ in 0..3 {
            let mut a = normal.to_vec();
            let mut b: Vec<f64> = gradient.iter().map(|g| -g).collect();
            for i in 0..n {
                a[i * n + i] += lambda * (a[i * n + i] + 1e-6);
                if held[i] {
                    for k in 0..n {
                        a[i * n + k] = 0.0;
                        a[k * n + i] = 0.0;
                    }
                    a[i * n + i] = 1.0;
                    b[i] = 0.0;
                }
            }
            let step = solve_spd(&mut a, &mut b, n)?;
            let mut changed = false;
            for (j, joint) in self.model.joints.iter().enumerate() {
                let i = DOF_ROOT + j;
                let v = state.q[j];
                let leaving = (v <= joint.lower + 1e-9 && step[i] < 0.0) || (v >= joint.upper - 1e-9 && step[i] > 0.0);
                if leaving && !held[i] {
                    held[i] = true;
                    changed = true;
                }
            }
            if !changed {
                return Some(step);
            }
        }
        None
    }

    fn apply(&self, state: &IkState, step: &[f64]) -> IkState {
        let translation = state.root.translation + DVec3::new(step[0], step[1], step[2]);
        let rotation =
            (DQuat::from_scaled_axis(DVec3::new(step[3], step[4], step[5])) * state.root.rotation).normalize();
        let q = state
            .q
            .iter()
            .zip(&self.model.joints)
            .enumerate()
            .map(|(j, (v, joint))| (v + step[DOF_ROOT + j]).clamp(joint.lower, joint.upper))
            .collect();
        IkState {
            root: Pose::new(translation, rotation),
            q,
        }
    }
}

/// Solves `a x = b` for a symmetric positive definite `a` (row-major, n × n) by Cholesky; `None` when
/// `a` is not positive definite. Overwrites both.
fn solve_spd(a: &mut [f64], b: &mut [f64], n: usize) -> Option<Vec<f64>> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 1e-15 {
            return None;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    Some(b.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::quat_from_rpy;

    #[test]
    fn recovers_a_known_pose_from_every_keypoint() {
        let model = RobotModel::h1();
        let points: Vec<BodyPoint> = model
            .keypoints
            .iter()
            .map(|k| BodyPoint {
                body: k.body,
                offset: k.offset,
            })
            .collect();
        let solver = IkSolver::new(
            &model,
            points.clone(),
            vec![1.0; points.len()],
            IkWeights {
                smoothness: 0.0,
                posture: 0.0,
            },
        );
        let mut truth_q = model.default_q();
        truth_q[model.joint_index("left_knee").unwrap()] = 1.2;
        truth_q[model.joint_index("torso").unwrap()] = 0.4;
        truth_q[model.joint_index("right_shoulder_roll").unwrap()] = -0.8;
        let truth = IkState {
            root: Pose::new(DVec3::new(0.3, -0.1, 0.95), quat_from_rpy(0.1, 0.05, 0.6)),
            q: truth_q,
        };
        let targets = solver.point_positions(&truth);
        let mut state = IkState {
            root: Pose::from_translation(DVec3::new(0.0, 0.0, 1.0)),
            q: model.default_q(),
        };
        solver.solve(&mut state, &targets, None, 100);
        let error = solver
            .point_positions(&state)
            .iter()
            .zip(&targets)
            .map(|(a, b)| (*a - *b).length())
            .fold(0.0, f64::max);
        assert!(error < 1e-6, "max error {error}");
    }

    #[test]
    fn joints_stay_within_limits_when_targets_are_out_of_reach() {
        let model = RobotModel::h1();
        let body = |n: &str| model.body_index(n).unwrap();
        let point = |n: &str| BodyPoint {
            body: body(n),
            offset: DVec3::ZERO,
        };
        // The pelvis and hips are pinned (heavy weights); the left ankle is asked to be in front of and
        // above the hip, which needs the hip to pitch past its limit.
        let solver = IkSolver::new(
            &model,
            vec![
                point("pelvis"),
                point("left_hip_roll_link"),
                point("right_hip_roll_link"),
                point("left_ankle_link"),
            ],
            vec![100.0, 100.0, 100.0, 1.0],
            IkWeights {
                smoothness: 0.0,
                posture: 1e-4,
            },
        );
        let rest = IkState {
            root: Pose::from_translation(DVec3::new(0.0, 0.0, 1.0)),
            q: model.default_q(),
        };
        let mut targets = solver.point_positions(&rest);
        targets[3] = DVec3::new(0.6, 0.2, 1.3);
        let mut state = rest.clone();
        let outcome = solver.solve(&mut state, &targets, None, 50);
        for (v, j) in state.q.iter().zip(&model.joints) {
            assert!(*v >= j.lower && *v <= j.upper, "{} = {v}", j.name);
        }
        assert!(outcome.at_limit);
        let hip = model.joint_index("left_hip_pitch").unwrap();
        assert_eq!(state.q[hip], model.joints[hip].lower);
    }
}
