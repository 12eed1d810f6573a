<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="c_tcu" instantiationToken="{3f1e2d4c-5b6a-4978-8a9b-0c1d2e3f4a5b}"
    description="The dct-hil C example dual-clutch TCU (examples/c_tcu/tcu.c) as an FMI-LS-BUS Network FMU: CAN terminals vehicle and plant, 10 ms tick"
    generationTool="dct-hil examples/c_tcu Makefile" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="tcu" canHandleVariableCommunicationStepSize="false"
      hasEventMode="true" canBeInstantiatedOnlyOncePerProcess="true" canGetAndSetFMUState="false"
      canSerializeFMUState="false" providesIntermediateUpdate="false" canReturnEarlyAfterIntermediateUpdate="false"/>
  <LogCategories>
    <Category name="logEvents" description="the firmware's own messages (its stderr in lock-step)"/>
    <Category name="logStatusError" description="why a call returned fmi3Error"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Binary name="vehicle.Rx_Data" valueReference="1" causality="input" variability="discrete" clocks="3"
        mimeType="application/org.fmi-standard.fmi-ls-bus.can; version=&quot;1.0.0&quot;" maxSize="65536"><Start value=""/></Binary>
    <Binary name="vehicle.Tx_Data" valueReference="2" causality="output" variability="discrete" clocks="4" initial="calculated"
        mimeType="application/org.fmi-standard.fmi-ls-bus.can; version=&quot;1.0.0&quot;" maxSize="4096"/>
    <Clock name="vehicle.Rx_Clock" valueReference="3" causality="input" intervalVariability="triggered"/>
    <Clock name="vehicle.Tx_Clock" valueReference="4" causality="output" intervalVariability="triggered"/>
    <Binary name="plant.Rx_Data" valueReference="5" causality="input" variability="discrete" clocks="7"
        mimeType="application/org.fmi-standard.fmi-ls-bus.can; version=&quot;1.0.0&quot;" maxSize="65536"><Start value=""/></Binary>
    <Binary name="plant.Tx_Data" valueReference="6" causality="output" variability="discrete" clocks="8" initial="calculated"
        mimeType="application/org.fmi-standard.fmi-ls-bus.can; version=&quot;1.0.0&quot;" maxSize="4096"/>
    <Clock name="plant.Rx_Clock" valueReference="7" causality="input" intervalVariability="triggered"/>
    <Clock name="plant.Tx_Clock" valueReference="8" causality="output" intervalVariability="triggered"/>
    <Boolean name="vehicle.BusNotifications" valueReference="20" causality="parameter" variability="fixed" start="false"/>
    <Boolean name="plant.BusNotifications" valueReference="21" causality="parameter" variability="fixed" start="false"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2"/>
    <Output valueReference="4"/>
    <Output valueReference="6"/>
    <Output valueReference="8"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="8"/>
  </ModelStructure>
</fmiModelDescription>
