<?xml version="1.0"?>
<!-- Unitree H1 (19 actuated joints) for HOVER-rs. Dynamics (masses, centres of mass, inertias),
     joint origins, axes, position and effort limits follow Unitree's BSD-3 H1 model as used by HOVER;
     velocity limits follow Unitree's H1 URDF. Collision shapes are primitives written for this project.
     <capsule radius length> is a capsule along the local z axis. See NOTICE. -->
<robot name="h1">
  <link name="pelvis">
    <inertial>
      <origin xyz="-0.0002 4e-05 -0.04522" rpy="0 0 0"/>
      <mass value="5.39"/>
      <inertia ixx="4.458198e-02" ixy="8.705088e-05" ixz="-1.989560e-05" iyy="8.246399e-03" iyz="4.004006e-06" izz="4.902101e-02"/>
    </inertial>
  </link>
  <link name="left_hip_yaw_link">
    <inertial>
      <origin xyz="-0.04923 0.0001 0.0072" rpy="0 0 0"/>
      <mass value="2.244"/>
      <inertia ixx="2.573098e-03" ixy="9.159773e-06" ixz="-5.194805e-04" iyy="3.044404e-03" iyz="1.949213e-06" izz="2.288299e-03"/>
    </inertial>
    <collision>
      <origin xyz="-0.067 0 0" rpy="0 1.57074966 0"/>
      <geometry><cylinder radius="0.06" length="0.07"/></geometry>
    </collision>
  </link>
  <joint name="left_hip_yaw" type="revolute">
    <origin xyz="0 0.0875 -0.1742" rpy="0 0 0"/>
    <parent link="pelvis"/>
    <child link="left_hip_yaw_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.43" upper="0.43" effort="200" velocity="23"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="left_hip_roll_link">
    <inertial>
      <origin xyz="-0.0058 -0.00319 -9e-05" rpy="0 0 0"/>
      <mass value="2.232"/>
      <inertia ixx="2.060302e-03" ixy="3.211542e-05" ixz="2.877811e-06" iyy="2.248205e-03" iyz="-7.812892e-06" izz="2.432303e-03"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.02 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder radius="0.05" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="left_hip_roll" type="revolute">
    <origin xyz="0.039468 0 0" rpy="0 0 0"/>
    <parent link="left_hip_yaw_link"/>
    <child link="left_hip_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.43" upper="0.43" effort="200" velocity="23"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="left_hip_pitch_link">
    <inertial>
      <origin xyz="0.00746 -0.02346 -0.08193" rpy="0 0 0"/>
      <mass value="4.152"/>
      <inertia ixx="8.261798e-02" ixy="-6.665200e-04" ixz="4.072497e-03" iyy="8.157901e-02" iyz="7.202404e-03" izz="6.008099e-03"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.19" rpy="0.0949517063 0 -1.57079633"/>
      <geometry><capsule radius="0.03" length="0.4219"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.02 0 -0.19" rpy="0 0 -1.57079633"/>
      <geometry><capsule radius="0.03" length="0.42"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.07 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder radius="0.05" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="left_hip_pitch" type="revolute">
    <origin xyz="0 0.11536 0" rpy="0 0 0"/>
    <parent link="left_hip_roll_link"/>
    <child link="left_hip_pitch_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="1.57" effort="200" velocity="23"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="left_knee_link">
    <inertial>
      <origin xyz="-0.00136 -0.00512 -0.1384" rpy="0 0 0"/>
      <mass value="1.721"/>
      <inertia ixx="1.220501e-02" ixy="-6.842894e-05" ixz="1.086201e-03" iyy="1.250900e-02" iyz="2.254898e-04" izz="2.062895e-03"/>
    </inertial>
    <collision>
      <origin xyz="0.02 0 -0.2" rpy="0 0 -1.57079633"/>
      <geometry><capsule radius="0.025" length="0.4"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.115" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="left_knee" type="revolute">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="left_hip_pitch_link"/>
    <child link="left_knee_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.26" upper="2.05" effort="300" velocity="14"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="left_ankle_link">
    <inertial>
      <origin xyz="0.06722 0.00015 -0.04497" rpy="0 0 0"/>
      <mass value="0.446"/>
      <inertia ixx="2.566897e-04" ixy="4.196407e-06" ixz="2.865596e-04" iyy="2.208204e-03" iyz="-2.869584e-06" izz="2.147398e-03"/>
    </inertial>
    <collision>
      <origin xyz="0.0525 0 -0.055" rpy="0 0 0"/>
      <geometry><box size="0.205 0.07 0.03"/></geometry>
    </collision>
  </link>
  <joint name="left_ankle" type="revolute">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="left_knee_link"/>
    <child link="left_ankle_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.87" upper="0.52" effort="40" velocity="9"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="right_hip_yaw_link">
    <inertial>
      <origin xyz="-0.04923 -0.0001 0.0072" rpy="0 0 0"/>
      <mass value="2.244"/>
      <inertia ixx="2.573098e-03" ixy="-9.159773e-06" ixz="-5.194805e-04" iyy="3.044404e-03" iyz="-1.949213e-06" izz="2.288299e-03"/>
    </inertial>
    <collision>
      <origin xyz="-0.067 0 0" rpy="0 1.57074966 0"/>
      <geometry><cylinder radius="0.06" length="0.07"/></geometry>
    </collision>
  </link>
  <joint name="right_hip_yaw" type="revolute">
    <origin xyz="0 -0.0875 -0.1742" rpy="0 0 0"/>
    <parent link="pelvis"/>
    <child link="right_hip_yaw_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.43" upper="0.43" effort="200" velocity="23"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="right_hip_roll_link">
    <inertial>
      <origin xyz="-0.0058 0.00319 -9e-05" rpy="0 0 0"/>
      <mass value="2.232"/>
      <inertia ixx="2.060302e-03" ixy="-3.211542e-05" ixz="2.877811e-06" iyy="2.248205e-03" iyz="7.812892e-06" izz="2.432303e-03"/>
    </inertial>
    <collision>
      <origin xyz="0 0.02 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder radius="0.05" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="right_hip_roll" type="revolute">
    <origin xyz="0.039468 0 0" rpy="0 0 0"/>
    <parent link="right_hip_yaw_link"/>
    <child link="right_hip_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.43" upper="0.43" effort="200" velocity="23"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="right_hip_pitch_link">
    <inertial>
      <origin xyz="0.00746 0.02346 -0.08193" rpy="0 0 0"/>
      <mass value="4.152"/>
      <inertia ixx="8.261798e-02" ixy="6.665200e-04" ixz="4.072497e-03" iyy="8.157901e-02" iyz="-7.202404e-03" izz="6.008099e-03"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.19" rpy="0.0949517063 0 -1.57079633"/>
      <geometry><capsule radius="0.03" length="0.4219"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.02 0 -0.19" rpy="0 0 -1.57079633"/>
      <geometry><capsule radius="0.03" length="0.42"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.07 0" rpy="1.57079633 0 0"/>
      <geometry><cylinder radius="0.05" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="right_hip_pitch" type="revolute">
    <origin xyz="0 -0.11536 0" rpy="0 0 0"/>
    <parent link="right_hip_roll_link"/>
    <child link="right_hip_pitch_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.57" upper="1.57" effort="200" velocity="23"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="right_knee_link">
    <inertial>
      <origin xyz="-0.00136 0.00512 -0.1384" rpy="0 0 0"/>
      <mass value="1.721"/>
      <inertia ixx="1.220501e-02" ixy="6.842894e-05" ixz="1.086201e-03" iyy="1.250900e-02" iyz="-2.254898e-04" izz="2.062895e-03"/>
    </inertial>
    <collision>
      <origin xyz="0.02 0 -0.2" rpy="0 0 -1.57079633"/>
      <geometry><capsule radius="0.025" length="0.4"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.115" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <joint name="right_knee" type="revolute">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="right_hip_pitch_link"/>
    <child link="right_knee_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.26" upper="2.05" effort="300" velocity="14"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="right_ankle_link">
    <inertial>
      <origin xyz="0.06722 -0.00015 -0.04497" rpy="0 0 0"/>
      <mass value="0.446"/>
      <inertia ixx="2.566897e-04" ixy="-4.196407e-06" ixz="2.865596e-04" iyy="2.208204e-03" iyz="2.869584e-06" izz="2.147398e-03"/>
    </inertial>
    <collision>
      <origin xyz="0.0525 0 -0.055" rpy="0 0 0"/>
      <geometry><box size="0.205 0.07 0.03"/></geometry>
    </collision>
  </link>
  <joint name="right_ankle" type="revolute">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="right_knee_link"/>
    <child link="right_ankle_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.87" upper="0.52" effort="40" velocity="9"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="torso_link">
    <inertial>
      <origin xyz="0.000489 0.002797 0.20484" rpy="0 0 0"/>
      <mass value="17.789"/>
      <inertia ixx="4.872998e-01" ixy="-5.376303e-04" ixz="2.027599e-03" iyy="4.096298e-01" iyz="-7.458060e-04" izz="1.278504e-01"/>
    </inertial>
    <collision>
      <origin xyz="0.05 0 0.64" rpy="3.14159265 0 1.57079633"/>
      <geometry><capsule radius="0.06" length="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.045 0 0.68" rpy="0 0 0"/>
      <geometry><sphere radius="0.073"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry><box size="0.14 0.2 0.44"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 -1.57079633 0"/>
      <geometry><capsule radius="0.05" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="torso" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="pelvis"/>
    <child link="torso_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.35" upper="2.35" effort="200" velocity="23"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="left_shoulder_pitch_link">
    <inertial>
      <origin xyz="0.005045 0.053657 -0.015715" rpy="0 0 0"/>
      <mass value="1.033"/>
      <inertia ixx="1.298501e-03" ixy="-1.733301e-05" ixz="8.683006e-06" iyy="8.727904e-04" iyz="3.965577e-05" izz="9.733801e-04"/>
    </inertial>
  </link>
  <joint name="left_shoulder_pitch" type="revolute">
    <origin xyz="0.0055 0.15535 0.42999" rpy="0.436329165 0 0"/>
    <parent link="torso_link"/>
    <child link="left_shoulder_pitch_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.87" upper="2.87" effort="40" velocity="9"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="left_shoulder_roll_link">
    <inertial>
      <origin xyz="0.000679 0.00115 -0.094076" rpy="0 0 0"/>
      <mass value="0.793"/>
      <inertia ixx="1.574201e-03" ixy="2.297475e-06" ixz="-7.226497e-05" iyy="1.697298e-03" iyz="-6.369068e-05" izz="1.018301e-03"/>
    </inertial>
    <collision>
      <origin xyz="0 -0.03 -0.006" rpy="3.14159265 1.23412151 1.57079633"/>
      <geometry><capsule radius="0.04" length="0.0847585"/></geometry>
    </collision>
  </link>
  <joint name="left_shoulder_roll" type="revolute">
    <origin xyz="-0.0055 0.0565 -0.0165" rpy="-0.436329165 0 0"/>
    <parent link="left_shoulder_pitch_link"/>
    <child link="left_shoulder_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.34" upper="3.11" effort="40" velocity="9"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="left_shoulder_yaw_link">
    <inertial>
      <origin xyz="0.01365 0.002767 -0.16266" rpy="0 0 0"/>
      <mass value="0.839"/>
      <inertia ixx="3.664003e-03" ixy="-1.067136e-05" ixz="3.473300e-04" iyy="4.078904e-03" iyz="7.021358e-05" izz="6.638298e-04"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.025" rpy="3.14159265 0 1.57079633"/>
      <geometry><capsule radius="0.03" length="0.35"/></geometry>
    </collision>
  </link>
  <joint name="left_shoulder_yaw" type="revolute">
    <origin xyz="0 0 -0.1343" rpy="0 0 0"/>
    <parent link="left_shoulder_roll_link"/>
    <child link="left_shoulder_yaw_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3" upper="4.45" effort="18" velocity="20"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="left_elbow_link">
    <inertial>
      <origin xyz="0.15908 -0.000144 -0.015776" rpy="0 0 0"/>
      <mass value="0.669"/>
      <inertia ixx="4.238800e-04" ixy="-3.608181e-05" ixz="2.929299e-04" iyy="6.006202e-03" iyz="4.663790e-06" izz="6.002302e-03"/>
    </inertial>
    <collision>
      <origin xyz="0.14 0 -0.0075" rpy="3.14159265 1.51727606 3.14159265"/>
      <geometry><capsule radius="0.025" length="0.280401"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.28 0 -0.015" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
  </link>
  <joint name="left_elbow" type="revolute">
    <origin xyz="0.0185 0 -0.198" rpy="0 0 0"/>
    <parent link="left_shoulder_yaw_link"/>
    <child link="left_elbow_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.25" upper="2.61" effort="18" velocity="20"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="right_shoulder_pitch_link">
    <inertial>
      <origin xyz="0.005045 -0.053657 -0.015715" rpy="0 0 0"/>
      <mass value="1.033"/>
      <inertia ixx="1.298501e-03" ixy="1.733301e-05" ixz="8.683006e-06" iyy="8.727904e-04" iyz="-3.965577e-05" izz="9.733801e-04"/>
    </inertial>
  </link>
  <joint name="right_shoulder_pitch" type="revolute">
    <origin xyz="0.0055 -0.15535 0.42999" rpy="-0.436329165 0 0"/>
    <parent link="torso_link"/>
    <child link="right_shoulder_pitch_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.87" upper="2.87" effort="40" velocity="9"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="right_shoulder_roll_link">
    <inertial>
      <origin xyz="0.000679 -0.00115 -0.094076" rpy="0 0 0"/>
      <mass value="0.793"/>
      <inertia ixx="1.574201e-03" ixy="-2.297475e-06" ixz="-7.226497e-05" iyy="1.697298e-03" iyz="6.369068e-05" izz="1.018301e-03"/>
    </inertial>
    <collision>
      <origin xyz="0 0.03 -0.006" rpy="3.14159265 -1.23412151 1.57079633"/>
      <geometry><capsule radius="0.04" length="0.0847585"/></geometry>
    </collision>
  </link>
  <joint name="right_shoulder_roll" type="revolute">
    <origin xyz="-0.0055 -0.0565 -0.0165" rpy="0.436329165 0 0"/>
    <parent link="right_shoulder_pitch_link"/>
    <child link="right_shoulder_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.11" upper="0.34" effort="40" velocity="9"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="right_shoulder_yaw_link">
    <inertial>
      <origin xyz="0.01365 -0.002767 -0.16266" rpy="0 0 0"/>
      <mass value="0.839"/>
      <inertia ixx="3.664003e-03" ixy="1.067136e-05" ixz="3.473300e-04" iyy="4.078904e-03" iyz="-7.021358e-05" izz="6.638298e-04"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.025" rpy="3.14159265 0 1.57079633"/>
      <geometry><capsule radius="0.03" length="0.35"/></geometry>
    </collision>
  </link>
  <joint name="right_shoulder_yaw" type="revolute">
    <origin xyz="0 0 -0.1343" rpy="0 0 0"/>
    <parent link="right_shoulder_roll_link"/>
    <child link="right_shoulder_yaw_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.45" upper="1.3" effort="18" velocity="20"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="right_elbow_link">
    <inertial>
      <origin xyz="0.15908 0.000144 -0.015776" rpy="0 0 0"/>
      <mass value="0.669"/>
      <inertia ixx="4.238800e-04" ixy="3.608181e-05" ixz="2.929299e-04" iyy="6.006202e-03" iyz="-4.663790e-06" izz="6.002302e-03"/>
    </inertial>
    <collision>
      <origin xyz="0.14 0 -0.0075" rpy="3.14159265 1.51727606 3.14159265"/>
      <geometry><capsule radius="0.025" length="0.280401"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.28 0 -0.015" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
  </link>
  <joint name="right_elbow" type="revolute">
    <origin xyz="0.0185 0 -0.198" rpy="0 0 0"/>
    <parent link="right_shoulder_yaw_link"/>
    <child link="right_elbow_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.25" upper="2.61" effort="18" velocity="20"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="left_hand_keypoint"/>
  <joint name="left_hand_keypoint_fixed" type="fixed">
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <parent link="left_elbow_link"/>
    <child link="left_hand_keypoint"/>
  </joint>
  <link name="right_hand_keypoint"/>
  <joint name="right_hand_keypoint_fixed" type="fixed">
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <parent link="right_elbow_link"/>
    <child link="right_hand_keypoint"/>
  </joint>
  <link name="head_keypoint"/>
  <joint name="head_keypoint_fixed" type="fixed">
    <origin xyz="0 0 0.75" rpy="0 0 0"/>
    <parent link="pelvis"/>
    <child link="head_keypoint"/>
  </joint>
</robot>
