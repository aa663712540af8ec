<!-- The look of one gripper (visual only: no contacts, no mass). deformbench.physics.scene
     attaches a copy to each gripper body, turned so that its jaws lie along the held edge
     (the local +x axis is the object's tangent at the grasp). -->
<mujoco model="gripper">
  <asset>
    <material name="palm" rgba="0.2 0.35 0.8 1" specular="0.3"/>
    <material name="jaw" rgba="0.15 0.15 0.2 1"/>
  </asset>
  <default>
    <geom contype="0" conaffinity="0" mass="0" group="1"/>
  </default>
  <worldbody>
    <geom name="palm" type="cylinder" size="0.03 0.004" pos="0 0 0.02" material="palm"/>
    <geom name="jaw_left" type="box" size="0.03 0.005 0.01" pos="0.01 0.016 0.006" material="jaw"/>
    <geom name="jaw_right" type="box" size="0.03 0.005 0.01" pos="0.01 -0.016 0.006" material="jaw"/>
  </worldbody>
</mujoco>
