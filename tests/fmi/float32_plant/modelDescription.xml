<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DctHilTestFloat32Plant" instantiationToken="{3b0f6a52-8c1e-4e0a-9d3c-f32f32f32001}"
    description="dct-hil test plant FMU with Float32, UInt8 and Enumeration variables"
    generationTool="dct-hil tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="float32_plant" canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUState="false" canSerializeFMUState="false"
      providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false"/>
  <TypeDefinitions>
    <EnumerationType name="Gear">
      <Item name="first" value="1"/>
      <Item name="second" value="2"/>
    </EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float32 name="Driver.Pedal" valueReference="1" causality="input" variability="continuous" start="0"/>
    <Float32 name="Engine.n" valueReference="2" causality="output" variability="continuous" initial="exact" start="800"/>
    <Float64 name="Body.v" valueReference="3" causality="output" variability="continuous" initial="exact" start="0"/>
    <Float32 name="Body.s" valueReference="4" causality="output" variability="continuous" initial="exact" start="0"/>
    <Enumeration name="Gbx.gear" valueReference="5" declaredType="Gear" causality="output" variability="discrete" initial="exact" start="1"/>
    <UInt8 name="Driver.Selector" valueReference="6" causality="input" variability="discrete" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
    <Output valueReference="3"/>
    <Output valueReference="4"/>
    <Output valueReference="5"/>
  </ModelStructure>
</fmiModelDescription>
