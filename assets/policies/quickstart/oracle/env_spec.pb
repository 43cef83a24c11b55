h1left_hip_yawleft_hip_rollleft_hip_pitch	left_knee
left_ankleright_hip_yawright_hip_rollright_hip_pitch
right_kneeright_ankletorsoleft_shoulder_pitchleft_shoulder_rollleft_shoulder_yaw
left_elbowright_shoulder_pitchright_shoulder_rollright_shoulder_yawright_elbow"±
teacher‘
body_positionsB
body_rotationsBŠ
body_linear_velocitiesÌE
body_angular_velocities‘E
diff_positionsÖE
diff_rotations›Š
diff_linear_velocities¥E
diff_angular_velocitiesêE
reference_positions¯E
reference_rotationsôŠ
last_actionþ"œ
criticÛ
body_positionsB
body_rotationsBŠ
body_linear_velocitiesÌE
body_angular_velocities‘E
diff_positionsÖE
diff_rotations›Š
diff_linear_velocities¥E
diff_angular_velocitiesêE
reference_positions¯E
reference_rotationsôŠ
last_actionþ
friction_scale‘
mass_scales’
torso_com_offset¦
	kp_scales©
	kd_scales¼
control_delay_stepsÏ
torque_noise_scaleÐ
feet_contact_forcesÑ
root_height×
root_linear_velocityØ"°
studentö
joint_positions
joint_velocities
base_angular_velocity&
projected_gravity)
command,_
mask‹1
last_action¼
historyÏ§" 
reference_action

joints*š	
command_

pelvis
left_hip_yaw_link
left_hip_roll_link
left_hip_pitch_link	
left_knee_link
left_ankle_link
right_hip_yaw_link
right_hip_roll_link
right_hip_pitch_link
right_knee_link
right_ankle_link

torso_link!
left_shoulder_pitch_link$
left_shoulder_roll_link'
left_shoulder_yaw_link*
left_elbow_link-
right_shoulder_pitch_link0
right_shoulder_roll_link3
right_shoulder_yaw_link6
right_elbow_link9
left_hand_keypoint<
right_hand_keypoint?
head_keypointB
left_hip_yawE
left_hip_rollF
left_hip_pitchG
	left_kneeH

left_ankleI
right_hip_yawJ
right_hip_rollK
right_hip_pitchL

right_kneeM
right_ankleN
torsoO
left_shoulder_pitchP
left_shoulder_rollQ
left_shoulder_yawR

left_elbowS
right_shoulder_pitchT
right_shoulder_rollU
right_shoulder_yawV
right_elbowW
root_linear_velocity_xX
root_linear_velocity_yY
root_linear_velocity_zZ
	root_roll[

root_pitch\
root_yaw_delta]
root_height^0:@583e6aad4e96aa495ff9d80633ec500ee638eed79d21efcfddbbd6a0f35bb762