<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="osc2" guid="{osc2-0000-smcosim-test}"
  description="harmonic oscillator x'' = -w^2 x + u (smcosim test FMU)"
  generationTool="smcosim tests" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="osc2" completedIntegratorStepNotNeeded="true"/>
  <ModelVariables>
    <ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="der(x)" valueReference="4" causality="local" variability="continuous" initial="calculated"><Real derivative="1"/></ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="5" causality="local" variability="continuous" initial="calculated"><Real derivative="2"/></ScalarVariable>
    <ScalarVariable name="w" valueReference="6" causality="parameter" variability="fixed" initial="exact"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="7" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="v0" valueReference="8" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="t_event" valueReference="9" causality="parameter" variability="fixed" initial="exact"><Real start="-1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="1"/>
      <Unknown index="2" dependencies="2"/>
      <Unknown index="4" dependencies="1 3"/>
    </Outputs>
    <Derivatives>
      <Unknown index="5" dependencies="2"/>
      <Unknown index="6" dependencies="1 3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="1" dependencies="8"/>
      <Unknown index="2" dependencies="9"/>
      <Unknown index="4" dependencies="3 8"/>
      <Unknown index="5" dependencies="9"/>
      <Unknown index="6" dependencies="3 7 8"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
