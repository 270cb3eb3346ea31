<?xml version="1.0"?>
<!-- Franka Emika Panda with the Franka Hand, written for ngdf from shared/reference/robot-facts.md:
     joint origins, axes and limits of (1) (OMG-Planner panda_gripper.urdf, the Panda datasheet),
     finger joints and hand boxes of (2), collision spheres of links 0-7 from NVlabs/storm
     franka_real_robot.yml (MIT), (3). The hand and fingers collide as the boxes of
     geometry/gripper.h (FrankaHand) turned into this frame: fingers close along y here, along x in
     the ACRONYM grasp frame (grasp = hand * Rz(+90 deg)). Masses, inertias (diagonal, at the link
     origins) and the arm joints' damping 0.5 are those of OMG-Planner's panda_gripper.urdf, which the
     reference's shake test loads into pybullet; the planner reads none of them, the arm shake test
     (physics/arm_shake.h) all of them. -->
<robot name="panda">
  <link name="panda_link0">
    <inertial><mass value="3.06"/><inertia ixx="0.3" iyy="0.3" izz="0.3"/></inertial>
    <collision><origin xyz="-0.08 0 0.05"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 0.05"/><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <link name="panda_link1">
    <inertial><mass value="2.34"/><inertia ixx="0.3" iyy="0.3" izz="0.3"/></inertial>
    <collision><origin xyz="0 -0.08 0"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0 -0.03 0"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0 0 -0.12"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 -0.17"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <link name="panda_link2">
    <inertial><mass value="2.36"/><inertia ixx="0.3" iyy="0.3" izz="0.3"/></inertial>
    <collision><origin xyz="0 0 0.03"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0 0 0.08"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0 -0.12 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0 -0.17 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <link name="panda_link3">
    <inertial><mass value="2.38"/><inertia ixx="0.3" iyy="0.3" izz="0.3"/></inertial>
    <collision><origin xyz="0 0 -0.06"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0 0 -0.1"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0.08 0.06 0"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0.08 0.02 0"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <link name="panda_link4">
    <inertial><mass value="2.43"/><inertia ixx="0.3" iyy="0.3" izz="0.3"/></inertial>
    <collision><origin xyz="0 0 0.02"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0 0 0.06"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="-0.08 0.095 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="-0.08 0.06 0"/><geometry><sphere radius="0.055"/></geometry></collision>
  </link>
  <link name="panda_link5">
    <inertial><mass value="3.5"/><inertia ixx="0.3" iyy="0.3" izz="0.3"/></inertial>
    <collision><origin xyz="0 0.055 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0 0.085 0"/><geometry><sphere radius="0.055"/></geometry></collision>
    <collision><origin xyz="0 0 -0.22"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0 0.05 -0.18"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="0.015 0.08 -0.14"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.015 0.085 -0.11"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.015 0.09 -0.08"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.015 0.095 -0.05"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="-0.015 0.08 -0.14"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="-0.015 0.085 -0.11"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="-0.015 0.09 -0.08"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="-0.015 0.095 -0.05"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <link name="panda_link6">
    <inertial><mass value="1.47"/><inertia ixx="0.3" iyy="0.3" izz="0.3"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.08 0.035 0"/><geometry><sphere radius="0.052"/></geometry></collision>
    <collision><origin xyz="0.08 -0.01 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="panda_link7">
    <inertial><mass value="0.45"/><inertia ixx="0.3" iyy="0.3" izz="0.3"/></inertial>
    <collision><origin xyz="0 0 0.07"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.02 0.04 0.08"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="0.04 0.02 0.08"/><geometry><sphere radius="0.025"/></geometry></collision>
    <collision><origin xyz="0.04 0.06 0.085"/><geometry><sphere radius="0.02"/></geometry></collision>
    <collision><origin xyz="0.06 0.04 0.085"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <link name="panda_hand">
    <inertial><mass value="0.68"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial>
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.063 0.204 0.092"/></geometry></collision>
  </link>
  <link name="panda_leftfinger">
    <inertial><mass value="0.01"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial>
    <collision><origin xyz="0 0.01 0.0266"/><geometry><box size="0.021 0.02 0.054"/></geometry></collision>
  </link>
  <link name="panda_rightfinger">
    <inertial><mass value="0.01"/><inertia ixx="0.1" iyy="0.1" izz="0.1"/></inertial>
    <collision><origin xyz="0 -0.01 0.0266"/><geometry><box size="0.021 0.02 0.054"/></geometry></collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/><child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/><child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.570796327 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/><child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.570796327 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/><child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.570796327 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/><child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.570796327 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/><child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.570796327 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/><child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.570796327 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link7"/><child link="panda_hand"/>
    <origin xyz="0 0 0.107" rpy="0 0 -0.785398163397"/>
  </joint>
  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/><child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="20"/>
  </joint>
  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/><child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="20"/>
  </joint>
</robot>
