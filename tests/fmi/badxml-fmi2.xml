<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PaperPlant" guid="{6b0f3f2e-hybridsim-paper-2}"
  description="The paper's loop plant: x' = xdot, xdot' = f - k u" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="HsPaper2" needsCompletedIntegratorStep="false"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="local" variability="continuous" initial="exact" description="position"><Real start="1" unit="m"/></ScalarVariable>
    <ScalarVariable name="xdot" valueReference="1" causality="local" variability="continuous" initial="exact"><Real start="0" unit="m/s"/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="2" causality="local" variability="continuous"><R