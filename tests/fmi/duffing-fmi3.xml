<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Duffing" instantiationToken="{6b0f3f2e-hybridsim-duffing-3}"
  description="A hardening spring: x' = v, v' = f - u - c x^3 - d v">
  <ModelExchange modelIdentifier="HsDuffing3"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="exact" start="1"/>
    <Float64 name="v" valueReference="2" causality="local" variability="continuous" initial="exact" start="0"/>
    <Float64 name="der(x)" valueReference="3" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="der(v)" valueReference="4" causality="local" variability="continuous" derivative="2"/>
    <Float64 name="u" valueReference="5" causality="input" variability="continuous" start="0"/>
    <Float64 name="f" valueReference="6" causality="input" variability="continuous" start="0"/>
    <Float64 name="c" valueReference="7" causality="parameter" variability="fixed" initial="exact" start="0.5"/>
    <Float64 name="d" valueReference="8" causality="parameter" variability="fixed" initial="exact" start="0.2"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1"/>
    <ContinuousStateDerivative valueReference="3"/>
    <ContinuousStateDerivative valueReference="4"/>
  </ModelStructure>
</fmiModelDescription>
