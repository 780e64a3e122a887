<!--
  ANYmal B collision model, reduced from MuJoCo Menagerie `anybotics_anymal_b/anymal_b.xml`
  (Copyright ANYbotics AG; MuJoCo Menagerie, Copyright DeepMind Technologies Limited),
  distributed under the BSD 3-Clause License: see LICENSE-anymal_b next to this file.
  Changes: visual meshes, textures and materials removed; the base is unrotated (faces +x).
-->
<mujoco model="anymal_b">
  <compiler angle="radian" autolimits="true"/>
  <option cone="elliptic" impratio="100"/>
  <default>
    <default class="anymal_b">
      <joint type="hinge" damping="1" frictionloss="0.1"/>
      <default class="HAA"><joint axis="1 0 0"/></default>
      <default class="HFE"><joint axis="0 1 0"/></default>
      <default class="KFE"><joint axis="0 1 0"/></default>
      <geom mass="0"/>
      <default class="collision">
        <geom group="3"/>
        <default class="haa_actuator"><geom type="cylinder" size="0.05 0.05" euler="0 1.57079632679 0"/></default>
        <default class="belly_plate_bump"><geom type="box" size="0.05 0.05 0.035"/></default>
        <default class="protector"><geom type="cylinder" size="0.08 0.05"/></default>
        <default class="heatfins"><geom type="cylinder" size="0.045 0.015"/></default>
        <default class="thigh_with_fins"><geom type="box" size="0.04 0.02 0.125"/></default>
        <default class="kfe_actuator"><geom type="cylinder" size="0.06 0.06"/></default>
        <default class="upper_protector"><geom type="cylinder" size="0.066 0.06"/></default>
        <default class="shank"><geom type="box" size="0.04 0.034 0.065" euler="0 1.57079632679 0"/></default>
        <default class="adapter"><geom type="cylinder" size="0.015 0.14" pos="0 0 -0.14"/></default>
        <default class="foot"><geom type="sphere" size="0.031" pos="0 0 0.02325" priority="1" solimp="0.015 1 0.031" condim="6" friction="0.8 0.02 0.01"/></default>
      </default>
      <default class="affine"><position kp="100" ctrlrange="-6.28 6.28" forcerange="-40 40"/></default>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.58" childclass="anymal_b">
      <freejoint/>
      <inertial mass="19.2035" pos="0.0025 0 0.0502071" quat="0.5 0.5 0.5 0.5" diaginertia="0.639559 0.624031 0.217374"/>
      <geom class="collision" size="0.2655 0.135 0.12" pos="0 0 0.08" type="box"/>
      <geom class="haa_actuator" pos="0.227 0.116 0"/>
      <geom class="haa_actuator" pos="0.227 -0.116 0"/>
      <geom class="haa_actuator" pos="-0.227 0.116 0"/>
      <geom class="haa_actuator" pos="-0.227 -0.116 0"/>
      <geom class="belly_plate_bump" pos="0.2155 0 -0.09"/>
      <geom class="belly_plate_bump" pos="-0.2155 0 -0.09"/>
      <geom class="collision" size="0.2655 0.01 0.035" pos="0 0 -0.09" type="box"/>
      <body name="LF_HIP" pos="0.277 0.116 0">
        <inertial mass="1.42462" pos="0.0645163 -0.0037871 -0.000152184" quat="0.996866 0.0379822 0.0252009 -0.0646548" diaginertia="0.00243341 0.00230249 0.00197758"/>
        <joint name="LF_HAA" class="HAA"/>
        <geom class="protector" pos="0.0635 -0.009 0" quat="1 1 0 0"/>
        <geom class="heatfins" pos="0.0635 -0.074 0" quat="1 1 0 0"/>
        <body name="LF_THIGH" pos="0.0635 0.041 0">
          <inertial mass="1.63498" pos="-0.00389797 0.0542266 -0.214583" quat="0.74395 -0.0633414 0.0362707 0.664237" diaginertia="0.0122697 0.0120427 0.00228302"/>
          <joint name="LF_HFE" class="HFE"/>
          <geom class="thigh_with_fins" pos="0 0.035 -0.125" quat="0.997373 0.0724365 0 0"/>
          <geom class="kfe_actuator" pos="0 0.069 -0.25" quat="1 1 0 0"/>
          <geom class="upper_protector" pos="0 -0.005 0" quat="0.654029 0.75647 0 0"/>
          <body name="LF_SHANK" pos="0 0.109 -0.25">
            <inertial mass="0.472163" pos="0.0696396 -0.0132494 -0.150905" quat="0.677954 -0.0950614 -0.0578104 0.726636" diaginertia="0.0116034 0.0110666 0.000723761"/>
            <joint name="LF_KFE" class="KFE"/>
            <geom class="shank" pos="0.065 -0.015 0.01" quat="1 0 1 0"/>
            <geom class="adapter" pos="0.1 -0.02 -0.160625"/>
            <geom class="foot" pos="0.1 -0.02 -0.298"/>
          </body>
        </body>
      </body>
      <body name="RF_HIP" pos="0.277 -0.116 0">
        <inertial mass="1.42462" pos="0.0645163 0.0037871 -0.000152184" quat="0.996866 -0.0379822 0.0252009 0.0646548" diaginertia="0.00243341 0.00230249 0.00197758"/>
        <joint name="RF_HAA" class="HAA"/>
        <geom class="protector" pos="0.0635 0.009 0" quat="1 1 0 0"/>
        <geom class="heatfins" pos="0.0635 0.074 0" quat="1 1 0 0"/>
        <body name="RF_THIGH" pos="0.0635 -0.041 0">
          <inertial mass="1.63498" pos="-0.00389797 -0.0542266 -0.214583" quat="0.664237 0.0362707 -0.0633414 0.74395" diaginertia="0.0122697 0.0120427 0.00228302"/>
          <joint name="RF_HFE" class="HFE"/>
          <geom class="thigh_with_fins" pos="0 -0.035 -0.125" quat="0.997373 -0.0724365 0 0"/>
          <geom class="kfe_actuator" pos="0 -0.069 -0.25" quat="1 1 0 0"/>
          <geom class="upper_protector" pos="0 0.005 0" quat="0.654029 -0.75647 0 0"/>
          <body name="RF_SHANK" pos="0 -0.109 -0.25">
            <inertial mass="0.472163" pos="0.0696396 0.0132494 -0.150905" quat="0.726636 -0.0578104 -0.0950614 0.677954" diaginertia="0.0116034 0.0110666 0.000723761"/>
            <joint name="RF_KFE" class="KFE"/>
            <geom class="shank" pos="0.065 0.015 0.01" quat="1 0 1 0"/>
            <geom class="adapter" pos="0.1 0.02 -0.160625"/>
            <geom class="foot" pos="0.1 0.02 -0.298"/>
          </body>
        </body>
      </body>
      <body name="LH_HIP" pos="-0.277 0.116 0">
        <inertial mass="1.42462" pos="-0.0645163 -0.0037871 -0.000152184" quat="0.996866 0.0379822 -0.0252009 0.0646548" diaginertia="0.00243341 0.00230249 0.00197758"/>
        <joint name="LH_HAA" class="HAA"/>
        <geom class="protector" pos="-0.0635 -0.009 0" quat="1 -1 0 0"/>
        <geom class="heatfins" pos="-0.0635 -0.074 0" quat="1 -1 0 0"/>
        <body name="LH_THIGH" pos="-0.0635 0.041 0">
          <inertial mass="1.63498" pos="0.00389797 0.0542266 -0.214583" quat="0.664237 -0.0362707 0.0633414 0.74395" diaginertia="0.0122697 0.0120427 0.00228302"/>
          <joint name="LH_HFE" class="HFE"/>
          <geom class="thigh_with_fins" pos="0 0.035 -0.125" quat="0.997373 0.0724365 0 0"/>
          <geom class="kfe_actuator" pos="0 0.069 -0.25" quat="1 1 0 0"/>
          <geom class="upper_protector" pos="0 -0.005 0" quat="0.654029 0.75647 0 0"/>
          <body name="LH_SHANK" pos="0 0.109 -0.25">
            <inertial mass="0.472163" pos="-0.0696396 -0.0132494 -0.150905" quat="0.726636 0.0578104 0.0950615 0.677954" diaginertia="0.0116034 0.0110666 0.000723761"/>
            <joint name="LH_KFE" class="KFE"/>
            <geom class="shank" pos="-0.065 -0.015 0.01" quat="1 0 1 0"/>
            <geom class="adapter" pos="-0.1 -0.02 -0.160625"/>
            <geom class="foot" pos="-0.1 -0.02 -0.298"/>
          </body>
        </body>
      </body>
      <body name="RH_HIP" pos="-0.277 -0.116 0">
        <inertial mass="1.42462" pos="-0.0645163 0.0037871 -0.000152184" quat="0.996866 -0.0379822 -0.0252009 -0.0646548" diaginertia="0.00243341 0.00230249 0.00197758"/>
        <joint name="RH_HAA" class="HAA"/>
        <geom class="protector" pos="-0.0635 0.009 0" quat="1 -1 0 0"/>
        <geom class="heatfins" pos="-0.0635 0.074 0" quat="1 -1 0 0"/>
        <body name="RH_THIGH" pos="-0.0635 -0.041 0">
          <inertial mass="1.63498" pos="0.00389797 -0.0542266 -0.214583" quat="0.74395 0.0633414 -0.0362707 0.664237" diaginertia="0.0122697 0.0120427 0.00228302"/>
          <joint name="RH_HFE" class="HFE"/>
          <geom class="thigh_with_fins" pos="0 -0.035 -0.125" quat="0.997373 -0.0724365 0 0"/>
          <geom class="kfe_actuator" pos="0 -0.069 -0.25" quat="1 1 0 0"/>
          <geom class="upper_protector" pos="0 0.005 0" quat="0.654029 -0.75647 0 0"/>
          <body name="RH_SHANK" pos="0 -0.109 -0.25">
            <inertial mass="0.472163" pos="-0.0696396 0.0132494 -0.150905" quat="0.677954 0.0950614 0.0578104 0.726636" diaginertia="0.0116034 0.0110666 0.000723761"/>
            <joint name="RH_KFE" class="KFE"/>
            <geom class="shank" pos="-0.065 0.015 0.01" quat="1 0 1 0"/>
            <geom class="adapter" pos="-0.1 0.02 -0.160625"/>
            <geom class="foot" pos="-0.1 0.02 -0.298"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="base" body2="LF_THIGH"/>
    <exclude body1="base" body2="RF_THIGH"/>
    <exclude body1="base" body2="LH_THIGH"/>
    <exclude body1="base" body2="RH_THIGH"/>
  </contact>
  <actuator>
    <position class="affine" joint="LF_HAA" name="LF_HAA"/>
    <position class="affine" joint="LF_HFE" name="LF_HFE"/>
    <position class="affine" joint="LF_KFE" name="LF_KFE"/>
    <position class="affine" joint="RF_HAA" name="RF_HAA"/>
    <position class="affine" joint="RF_HFE" name="RF_HFE"/>
    <position class="affine" joint="RF_KFE" name="RF_KFE"/>
    <position class="affine" joint="LH_HAA" name="LH_HAA"/>
    <position class="affine" joint="LH_HFE" name="LH_HFE"/>
    <position class="affine" joint="LH_KFE" name="LH_KFE"/>
    <position class="affine" joint="RH_HAA" name="RH_HAA"/>
    <position class="affine" joint="RH_HFE" name="RH_HFE"/>
    <position class="affine" joint="RH_KFE" name="RH_KFE"/>
  </actuator>
</mujoco>
