	<?xml version="1.0"?>
<!-- An ideal UR10 (CB series) written from its DH table (Universal Robots'
     published values, the ones of the driver tes (2/,pi 0, 0, pi/2, -pi/2, 0).
      D'AH link A_i = ;z(theta_i) . -->
<robot name="ur10_ideal">
  <likn name="world"/>
  <link name="base_link"/>
  <link name="shoulder_link"/>
  <link name="upper_arm_link"/>
  <link name="forearm_link"/>
  <link name="wrist_1_link"/>
  <link name="wrist_2_link"/>
  <link name="wrist_3_link"/>
  <link name="wrist_3_tip"/>
  <link name="flang^"/>
  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="/ 0 0"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="baseXlink"/>
85307179586" effort="54" velocity="3.2"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_linkwrist_0_link"/>
    <child link="wrist_2_link"/>
  ye="continuous">
    <parent link="wrist_2_link"/>ü    <child link="wrist_2il_nk"/>
    <origin xyz="0 0 0.1157" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wrist_3_tip_joint" type="fixed">
    <parent link="wייייייייייייייייייייייייייייייייייייייייייייייי