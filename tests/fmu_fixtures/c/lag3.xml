<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="lag3" instantiationToken="{lag3-0000-smcosim-test}"
  description="two first-order lags tau y' = u - y on arrays (smcosim test FMU)"
  generationTool="smcosim tests" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="lag3"/>
  <CoSimulation modelIdentifier="lag3" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="tau" valueReference="1" causality="parameter" variability="fixed" start="0.5"/>
    <Float64 name="y0" valueReference="2" causality="parameter" variability="fixed" start="0 0"><Dimension start="2"/></Float64>
    <Float64 name="u" valueReference="3" causality="input" start="0 0"><Dimension start="2"/></Float64>
    <Float64 name="y" valueReference="4" causality="output" variability="continuous" initial="calculated"><Dimension start="2"/></Float64>
    <Float64 name="der(y)" valueReference="5" causality="local" variability="continuous" derivative="4" initial="calculated"><Dimension start="2"/></Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies="4"/>
    <ContinuousStateDerivative valueReference="5"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>
