<?xml version="1.0"?>
<!-- The four-bar of models/linkages/four-bar.toml as an open chain: base_link - crank -
     coupler - rocker; the ground's second pivot O4 = (4, 0) is the fixed link o4_pivot.
     The loop is closed in four-bar-urdf.toml by a closure joint rocker -> o4_pivot. -->
<robot name="fourbar">
  <link name="base_link"/>
  <link name="crank"/>
  <link name="coupler"/>
  <link name="rocker"/>
  <link name="o4_pivot"/>
  <joint name="O2" type="continuous">
    <parent link="base_link"/>
    <child link="crank"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="A" type="continuous">
    <parent link="crank"/>
    <child link="coupler"/>
    <origin xyz="1.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="B" type="continuous">
    <parent link="coupler"/>
    <child link="rocker"/>
    <origin xyz="3.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="ground_pivot" type="fixed">
    <parent link="base_link"/>
    <child link="o4_pivot"/>
    <origin xyz="4.0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
