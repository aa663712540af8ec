<!-- deformbench base scene: what every physics scene shares (look, materials, light).
     deformbench.physics.scene loads this file and adds the object, grippers, ghosts, camera,
     options and the off-screen frame size. -->
<mujoco model="deformbench">
  <compiler autolimits="true" angle="radian"/>
  <visual>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <map znear="0.01"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.93 0.93 0.93" rgb2="0.86 0.86 0.86"
             width="256" height="256" mark="edge" markrgb="0.75 0.75 0.75"/>
    <material name="ground" texture="grid" texrepeat="8 8" texuniform="true" reflectance="0"/>
    <material name="object" rgba="0.85 0.35 0.15 1" specular="0.2"/>
    <material name="ghost" rgba="0.1 0.7 0.3 0.45"/>
    <material name="obstacle" rgba="0.45 0.45 0.5 1" specular="0.1"/>
    <material name="gripper_palm" rgba="0.2 0.35 0.8 1" specular="0.3"/>
    <material name="gripper_jaw" rgba="0.15 0.15 0.2 1"/>
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 5" dir="0 0 -1" diffuse="0.5 0.5 0.5"/>
  </worldbody>
</mujoco>
