<?xml version="1.0"?>
<!-- A table top, 1.2 x 1.2 m, its upper surface at z = 0 of its frame. Rigid hydroelastic
     (laminated wood is orders of magnitude stiffer than food); it only catches food that
     leaves the plate. -->
<robot name="table" xmlns:drake="http://drake.mit.edu">
  <material name="wood"><color rgba="0.55 0.42 0.30 1"/></material>
  <link name="table">
    <visual name="top_visual"><origin xyz="0 -0.3 -0.02"/><geometry><box size="1.2 1.2 0.04"/></geometry><material name="wood"/></visual>
    <collision name="top"><origin xyz="0 -0.3 -0.02"/><geometry><box size="1.2 1.2 0.04"/></geometry>
      <drake:proximity_properties><drake:rigid_hydroelastic/><drake:mu_dynamic value="1.0"/><drake:mu_static value="1.0"/></drake:proximity_properties>
    </collision>
  </link>
</robot>
