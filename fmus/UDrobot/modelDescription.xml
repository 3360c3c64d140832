<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="UDrobot" guid="{3d2aec6c-5d20-4592-a558-200e25544498}"
  description="UDrobot underwater drone: 6-DOF plant of Cely et al. (kinematics (1)-(4), dynamics (16)), thrusters, tether, payload and pool. Parameters from bench/udrobot.toml."
  author="udrobot-bench" version="0.1.0" generationTool="udrobot-bench" variableNamingConvention="flat" numberOfEventIndicators="0">

  <CoSimulation modelIdentifier="UDrobot" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true">
    <SourceFiles>
      <File name="model.c"/>
      <File name="dynamics.c"/>
      <File name="instance.c"/>
      <File name="fmi2Functions.c"/>
    </SourceFiles>
  </CoSimulation>

  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m3"><BaseUnit m="3"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="N.s2/m2"><BaseUnit kg="1" m="-1"/></Unit>
    <Unit name="N.m.s2"><BaseUnit kg="1" m="2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N.m.s"><BaseUnit kg="1" m="2" s="-1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="N/rpm2"><BaseUnit kg="1" m="1" rad="-2" factor="91.18906527810401"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
    <Unit name="N.m"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="rpm"><BaseUnit rad="1" s="-1" factor="0.10471975511965977"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/></Unit>
    <Unit name="rad/s2"><BaseUnit rad="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
  </UnitDefinitions>

  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>

  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous" description="simulation time">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="m" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="dry mass of the vehicle">
      <Real unit="kg" min="0" start="6.0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="volume" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="displaced volume; (rho*volume - m)*g = +0.5 N net buoyancy in fresh water">
      <Real unit="m3" min="0" start="0.0060631"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="r_com_x" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="centre of mass in {b}, x">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="r_com_y" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="centre of mass in {b}, y">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="r_com_z" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="centre of mass in {b}, z (below the centre of buoyancy)">
      <Real unit="m" start="0.02"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="r_cob_x" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="centre of buoyancy in {b}, x (body origin, Section 3)">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="r_cob_y" valueReference="7" causality="parameter" variability="fixed" initial="exact" description="centre of buoyancy in {b}, y">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="r_cob_z" valueReference="8" causality="parameter" variability="fixed" initial="exact" description="centre of buoyancy in {b}, z">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="Ixx" valueReference="9" causality="parameter" variability="fixed" initial="exact" description="rigid-body inertia about x at the body origin">
      <Real unit="kg.m2" min="0" start="0.06"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="Iyy" valueReference="10" causality="parameter" variability="fixed" initial="exact" description="rigid-body inertia about y">
      <Real unit="kg.m2" min="0" start="0.06"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="Izz" valueReference="11" causality="parameter" variability="fixed" initial="exact" description="rigid-body inertia about z">
      <Real unit="kg.m2" min="0" start="0.1"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="X_udot" valueReference="12" causality="parameter" variability="fixed" initial="exact" description="added mass in surge, C_mx*rho*volume of (9); rotational added mass is I_ii as (9) states">
      <Real unit="kg" min="0" start="3.0"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="Y_vdot" valueReference="13" causality="parameter" variability="fixed" initial="exact" description="added mass in sway, C_my*rho*volume of (9)">
      <Real unit="kg" min="0" start="6.6"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="Z_wdot" valueReference="14" causality="parameter" variability="fixed" initial="exact" description="added mass in heave, C_mz*rho*volume of (9)">
      <Real unit="kg" min="0" start="7.8"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="K_qu" valueReference="15" causality="parameter" variability="fixed" initial="exact" description="quadratic damping in surge, (11)">
      <Real unit="N.s2/m2" min="0" start="11.8"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="K_qv" valueReference="16" causality="parameter" variability="fixed" initial="exact" description="quadratic damping in sway, (11)">
      <Real unit="N.s2/m2" min="0" start="14.0"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="K_qw" valueReference="17" causality="parameter" variability="fixed" initial="exact" description="quadratic damping in heave, (11)">
      <Real unit="N.s2/m2" min="0" start="24.0"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="K_qp" valueReference="18" causality="parameter" variability="fixed" initial="exact" description="quadratic damping in roll, (11)">
      <Real unit="N.m.s2" min="0" start="0.52"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="K_qq" valueReference="19" causality="parameter" variability="fixed" initial="exact" description="quadratic damping in pitch, (11)">
      <Real unit="N.m.s2" min="0" start="0.52"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="K_qr" valueReference="20" causality="parameter" variability="fixed" initial="exact" description="quadratic damping in yaw, (11)">
      <Real unit="N.m.s2" min="0" start="0.52"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="K_lu" valueReference="21" causality="parameter" variability="fixed" initial="exact" description="linear damping in surge (every real ROV has some)">
      <Real unit="N.s/m" min="0" start="2.6"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="K_lv" valueReference="22" causality="parameter" variability="fixed" initial="exact" description="linear damping in sway">
      <Real unit="N.s/m" min="0" start="4.0"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="K_lw" valueReference="23" causality="parameter" variability="fixed" initial="exact" description="linear damping in heave">
      <Real unit="N.s/m" min="0" start="3.4"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="K_lp" valueReference="24" causality="parameter" variability="fixed" initial="exact" description="linear damping in roll">
      <Real unit="N.m.s" min="0" start="0.03"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="K_lq" valueReference="25" causality="parameter" variability="fixed" initial="exact" description="linear damping in pitch">
      <Real unit="N.m.s" min="0" start="0.03"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="K_lr" valueReference="26" causality="parameter" variability="fixed" initial="exact" description="linear damping in yaw">
      <Real unit="N.m.s" min="0" start="0.03"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="alpha" valueReference="27" causality="parameter" variability="fixed" initial="exact" description="thruster tilt of (15): 5 degrees">
      <Real unit="rad" start="0.08726646259971647"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="x_bar" valueReference="28" causality="parameter" variability="fixed" initial="exact" description="thruster arm along x of (15)">
      <Real unit="m" min="0" start="0.15"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="y_bar" valueReference="29" causality="parameter" variability="fixed" initial="exact" description="thruster arm along y of (15)">
      <Real unit="m" min="0" start="0.12"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="K_f" valueReference="30" causality="parameter" variability="fixed" initial="exact" description="T200 forward thrust coefficient, F = K_f*n*|n| (51 N at 3533 rpm)">
      <Real unit="N/rpm2" min="0" start="4.1e-06"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="K_r" valueReference="31" causality="parameter" variability="fixed" initial="exact" description="T200 reverse thrust coefficient, F = K_r*n*|n| for n &lt; 0">
      <Real unit="N/rpm2" min="0" start="3.3e-06"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="gripper_x_b" valueReference="32" causality="parameter" variability="fixed" initial="exact" description="gripper (grasp point) in {b}, x">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="gripper_y_b" valueReference="33" causality="parameter" variability="fixed" initial="exact" description="gripper (grasp point) in {b}, y">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="gripper_z_b" valueReference="34" causality="parameter" variability="fixed" initial="exact" description="gripper (grasp point) in {b}, z: below the body origin">
      <Real unit="m" start="0.25"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="sensor_x" valueReference="35" causality="parameter" variability="fixed" initial="exact" description="depth sensor port in {b}, x">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="sensor_y" valueReference="36" causality="parameter" variability="fixed" initial="exact" description="depth sensor port in {b}, y">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="sensor_z" valueReference="37" causality="parameter" variability="fixed" initial="exact" description="depth sensor port in {b}, z (on the upper enclosure)">
      <Real unit="m" start="-0.05"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="rho" valueReference="38" causality="parameter" variability="fixed" initial="exact" description="fresh water density">
      <Real unit="kg/m3" min="0" start="998.0"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="g" valueReference="39" causality="parameter" variability="fixed" initial="exact" description="gravity">
      <Real unit="m/s2" min="0" start="9.81"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="p_atm" valueReference="40" causality="parameter" variability="fixed" initial="exact" description="air pressure at the water surface">
      <Real unit="Pa" min="0" start="101325.0"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="height" valueReference="41" causality="parameter" variability="fixed" initial="exact" description="vertical extent of the hull about the body origin, for the breach of the surface">
      <Real unit="m" min="0" start="0.2"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="floor_depth" valueReference="42" causality="parameter" variability="fixed" initial="exact" description="depth of the pool floor below the surface">
      <Real unit="m" start="2.0"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="floor_k" valueReference="43" causality="parameter" variability="fixed" initial="exact" description="floor contact stiffness (stiff spring-damper)">
      <Real unit="N/m" min="0" start="5000.0"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="floor_c" valueReference="44" causality="parameter" variability="fixed" initial="exact" description="floor contact damping">
      <Real unit="N.s/m" min="0" start="200.0"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="skid_z" valueReference="45" causality="parameter" variability="fixed" initial="exact" description="lowest point of the frame (skids, gripper fingers) in {b}, z: touches the floor">
      <Real unit="m" start="0.27"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="tether_k" valueReference="46" causality="parameter" variability="fixed" initial="exact" description="tether twist stiffness: tau_cable = -tether_k*(psi - tether_psi0) + tether_bias, (20)">
      <Real unit="N.m/rad" min="0" start="0.05"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="tether_psi0" valueReference="47" causality="parameter" variability="fixed" initial="exact" description="yaw angle at which the tether is untwisted">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="tether_bias" valueReference="48" causality="parameter" variability="fixed" initial="exact" description="constant tether yaw torque (Figure 10 uses 1 N m)">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="h_int" valueReference="49" causality="parameter" variability="fixed" initial="exact" description="internal fixed RK4 step, at most 1 ms, independent of the communication step">
      <Real unit="s" min="0" max="0.001" start="0.001"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="x0" valueReference="50" causality="parameter" variability="fixed" initial="exact" description="initial x in {i}">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="y0" valueReference="51" causality="parameter" variability="fixed" initial="exact" description="initial y in {i}">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="z0" valueReference="52" causality="parameter" variability="fixed" initial="exact" description="initial depth z in {i}">
      <Real unit="m" start="1.0"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="phi0" valueReference="53" causality="parameter" variability="fixed" initial="exact" description="initial roll">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="theta0" valueReference="54" causality="parameter" variability="fixed" initial="exact" description="initial pitch (|theta0| &lt;= 1.5 rad)">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="psi0" valueReference="55" causality="parameter" variability="fixed" initial="exact" description="initial yaw">
      <Real unit="rad" start="0.0"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="n1" valueReference="56" causality="input" variability="continuous" description="rotor speed of thruster 1 (signed)">
      <Real unit="rpm" start="0.0"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="n2" valueReference="57" causality="input" variability="continuous" description="rotor speed of thruster 2 (signed)">
      <Real unit="rpm" start="0.0"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="n3" valueReference="58" causality="input" variability="continuous" description="rotor speed of thruster 3 (signed)">
      <Real unit="rpm" start="0.0"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="n4" valueReference="59" causality="input" variability="continuous" description="rotor speed of thruster 4 (signed)">
      <Real unit="rpm" start="0.0"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="F_ext_x" valueReference="60" causality="input" variability="continuous" description="external force on the body origin, x of {n} (north)">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="F_ext_y" valueReference="61" causality="input" variability="continuous" description="external force on the body origin, y of {n} (east)">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="F_ext_z" valueReference="62" causality="input" variability="continuous" description="external force on the body origin, z of {n} (down)">
      <Real unit="N" start="0.0"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="M_ext_x" valueReference="63" causality="input" variability="continuous" description="external moment about the body origin, x of {b}">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="M_ext_y" valueReference="64" causality="input" variability="continuous" description="external moment about the body origin, y of {b}">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="M_ext_z" valueReference="65" causality="input" variability="continuous" description="external moment about the body origin, z of {b}">
      <Real unit="N.m" start="0.0"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="payload_m" valueReference="66" causality="input" variability="continuous" description="mass of the payload held at the gripper (0: no payload)">
      <Real unit="kg" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="payload_V" valueReference="67" causality="input" variability="continuous" description="volume of the payload (its buoyancy is rho*payload_V*g)">
      <Real unit="m3" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="payload_x" valueReference="68" causality="input" variability="continuous" description="payload position in {b}, x">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="payload_y" valueReference="69" causality="input" variability="continuous" description="payload position in {b}, y">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="payload_z" valueReference="70" causality="input" variability="continuous" description="payload position in {b}, z">
      <Real unit="m" start="0.0"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="payload_ma" valueReference="71" causality="input" variability="continuous" description="isotropic translational added mass of the payload">
      <Real unit="kg" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="payload_Kq" valueReference="72" causality="input" variability="continuous" description="isotropic quadratic drag of the payload, acting at its position">
      <Real unit="N.s2/m2" min="0" start="0.0"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="x" valueReference="73" causality="output" variability="continuous" description="NED position x of the body origin (eta_1)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="y" valueReference="74" causality="output" variability="continuous" description="NED position y (eta_1)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="z" valueReference="75" causality="output" variability="continuous" description="NED position z = depth of the body origin (eta_1)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="phi" valueReference="76" causality="output" variability="continuous" description="roll (eta_2)">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="theta" valueReference="77" causality="output" variability="continuous" description="pitch (eta_2)">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="psi" valueReference="78" causality="output" variability="continuous" description="yaw (eta_2), not wrapped">
      <Real unit="rad"/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="u" valueReference="79" causality="output" variability="continuous" description="surge velocity (nu_1)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="v" valueReference="80" causality="output" variability="continuous" description="sway velocity (nu_1)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="w" valueReference="81" causality="output" variability="continuous" description="heave velocity (nu_1)">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="p" valueReference="82" causality="output" variability="continuous" description="roll rate (nu_2)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="q" valueReference="83" causality="output" variability="continuous" description="pitch rate (nu_2)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="r" valueReference="84" causality="output" variability="continuous" description="yaw rate (nu_2)">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="du" valueReference="85" causality="output" variability="continuous" description="du/dt (nu')">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="dv" valueReference="86" causality="output" variability="continuous" description="dv/dt (nu')">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="dw" valueReference="87" causality="output" variability="continuous" description="dw/dt (nu')">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="dp" valueReference="88" causality="output" variability="continuous" description="dp/dt (nu')">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 90 -->
    <ScalarVariable name="dq" valueReference="89" causality="output" variability="continuous" description="dq/dt (nu')">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 91 -->
    <ScalarVariable name="dr" valueReference="90" causality="output" variability="continuous" description="dr/dt (nu')">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 92 -->
    <ScalarVariable name="f_x" valueReference="91" causality="output" variability="continuous" description="specific force at the body origin in {b}, x: what an accelerometer measures (a - g)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 93 -->
    <ScalarVariable name="f_y" valueReference="92" causality="output" variability="continuous" description="specific force in {b}, y">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 94 -->
    <ScalarVariable name="f_z" valueReference="93" causality="output" variability="continuous" description="specific force in {b}, z (-g at rest)">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 95 -->
    <ScalarVariable name="depth" valueReference="94" causality="output" variability="continuous" description="depth of the depth sensor port (negative above the surface)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 96 -->
    <ScalarVariable name="pressure" valueReference="95" causality="output" variability="continuous" description="absolute pressure at the depth sensor port">
      <Real unit="Pa"/>
    </ScalarVariable>
    <!-- 97 -->
    <ScalarVariable name="thrust1" valueReference="96" causality="output" variability="continuous" description="thrust of thruster 1 (column 1 of B(alpha))">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 98 -->
    <ScalarVariable name="thrust2" valueReference="97" causality="output" variability="continuous" description="thrust of thruster 2">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 99 -->
    <ScalarVariable name="thrust3" valueReference="98" causality="output" variability="continuous" description="thrust of thruster 3">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 100 -->
    <ScalarVariable name="thrust4" valueReference="99" causality="output" variability="continuous" description="thrust of thruster 4">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 101 -->
    <ScalarVariable name="gripper_x" valueReference="100" causality="output" variability="continuous" description="grasp point in {i}, x">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 102 -->
    <ScalarVariable name="gripper_y" valueReference="101" causality="output" variability="continuous" description="grasp point in {i}, y">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 103 -->
    <ScalarVariable name="gripper_z" valueReference="102" causality="output" variability="continuous" description="grasp point in {i}, z (depth)">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 104 -->
    <ScalarVariable name="contact" valueReference="103" causality="output" variability="continuous" description="1 while the skid point touches the floor, else 0">
      <Real />
    </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="95"/>
      <Unknown index="96"/>
      <Unknown index="97"/>
      <Unknown index="98"/>
      <Unknown index="99"/>
      <Unknown index="100"/>
      <Unknown index="101"/>
      <Unknown index="102"/>
      <Unknown index="103"/>
      <Unknown index="104"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="95"/>
      <Unknown index="96"/>
      <Unknown index="97"/>
      <Unknown index="98"/>
      <Unknown index="99"/>
      <Unknown index="100"/>
      <Unknown index="101"/>
      <Unknown index="102"/>
      <Unknown index="103"/>
      <Unknown index="104"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
