<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="PaperPlant" instantiationToken="{6b0f3f2e-hybridsim-paper-3}"
  description="The paper's loop plant: x[1]' = x[2], x[2]' = f - k u">
  <CoSimulation modelIdentifier="HsPaper3"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="local" variability="continuous" initial="exact" start="1 0" description="position and velocity">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="der(x)" valueReference="2" causality="local" variability="continuous" derivative="1">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="u" valueReference="3" causality="input" variability="continuous" start="0"/>
    <Float64 name="f" valueReference="4" causality="input" variability="continuous" start="0"/>
    <Float64 name="k" valueReference="5" causality="parameter" variability="fixed" initial="exact" start="1"/>
    <Float64 name="y" valueReference="6" causality="output" variability="continuous" unit="m"/>
    <Float64 name="yf" valueReference="7" causality="output" variability="continuous"/>
    <Float64 name="w" valueReference="8" causality="parameter" variability="tunable" start="0 0" description="unused weights">
      <Dimension start="2"/>
    </Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="6" dependencies="1"/>
    <Output valueReference="7" dependencies="1 3"/>
    <ContinuousStateDerivative valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
