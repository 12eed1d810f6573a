<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DctHilTestCanNode" instantiationToken="{6d7c3f0e-1b1a-4c59-9d0e-dc7ba1f1e001}"
    description="dct-hil test Network FMU: FMI-LS-BUS CAN node, id 0x1 every 300 ms on a triggered clock"
    generationTool="dct-hil tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="can_node" canHandleVariableCommunicationStepSize="true"
      hasEventMode="true" canGetAndSetFMUState="false" canSerializeFMUState="false"
      providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false"/>
  <DefaultExperiment startTime="0" stepSize="@STEP@"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Binary name="CanChannel.Rx_Data" valueReference="1" causality="input" variability="discrete" clocks="3"
        mimeType="application/org.fmi-standard.fmi-ls-bus.can; version=&quot;1.0.0&quot;" maxSize="65536">
      <Start value=""/>
    </Binary>
    <Binary name="CanChannel.Tx_Data" valueReference="2" causality="output" variability="discrete" clocks="4"
        initial="calculated" mimeType="application/org.fmi-standard.fmi-ls-bus.can; version=&quot;1.0.0&quot;" maxSize="4096"/>
    <Clock name="CanChannel.Rx_Clock" valueReference="3" causality="input" intervalVariability="triggered"/>
    <Clock name="CanChannel.Tx_Clock" valueReference="4" causality="output" intervalVariability="triggered"/>
    <Boolean name="BusNotifications" valueReference="10" causality="parameter" variability="fixed" start="false"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
    <Output valueReference="4"/>
    <InitialUnknown valueReference="4"/>
  </ModelStructure>
</fmiModelDescription>
