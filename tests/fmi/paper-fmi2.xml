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
    <ScalarVariable name="der(x)" valueReference="2" causality="local" variability="continuous"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(xdot)" valueReference="3" causality="local" variability="continuous"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="u" valueReference="4" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="f" valueReference="5" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="6" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="7" causality="output" variability="continuous"><Real unit="m"/></ScalarVariable>
    <ScalarVariable name="yf" valueReference="8" causality="output" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="time" valueReference="9" causality="independent" variability="continuous"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="8" dependencies="1"/>
      <Unknown index="9" dependencies="1 5"/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="2"/>
      <Unknown index="4" dependencies="5 6"/>
    </Derivatives>
  </ModelStructure>
</fmiModelDescription>
