<?xml version="1.0" encoding="UTF-8"?>
<fmiTerminalsAndIcons fmiVersion="3.0">
  <Terminals>
    <Terminal terminalKind="org.fmi-ls-bus.network-terminal" matchingRule="org.fmi-ls-bus.transceiver" name="vehicle"
        description="vehicle CAN (500 kbit/s)">
      <TerminalMemberVariable variableKind="signal" variableName="vehicle.Rx_Clock" memberName="Rx_Clock"/>
      <TerminalMemberVariable variableKind="signal" variableName="vehicle.Rx_Data" memberName="Rx_Data"/>
      <TerminalMemberVariable variableKind="signal" variableName="vehicle.Tx_Clock" memberName="Tx_Clock"/>
      <TerminalMemberVariable variableKind="signal" variableName="vehicle.Tx_Data" memberName="Tx_Data"/>
      <Terminal terminalKind="org.fmi-ls-bus.network-terminal.configuration" name="Configuration" matchingRule="bus">
        <TerminalMemberVariable variableKind="signal" variableName="vehicle.BusNotifications" memberName="BusNotifications"/>
      </Terminal>
    </Terminal>
    <Terminal terminalKind="org.fmi-ls-bus.network-terminal" matchingRule="org.fmi-ls-bus.transceiver" name="plant"
        description="the mechatronic unit's CAN (1 Mbit/s)">
      <TerminalMemberVariable variableKind="signal" variableName="plant.Rx_Clock" memberName="Rx_Clock"/>
      <TerminalMemberVariable variableKind="signal" variableName="plant.Rx_Data" memberName="Rx_Data"/>
      <TerminalMemberVariable variableKind="signal" variableName="plant.Tx_Clock" memberName="Tx_Clock"/>
      <TerminalMemberVariable variableKind="signal" variableName="plant.Tx_Data" memberName="Tx_Data"/>
      <Terminal terminalKind="org.fmi-ls-bus.network-terminal.configuration" name="Configuration" matchingRule="bus">
        <TerminalMemberVariable variableKind="signal" variableName="plant.BusNotifications" memberName="BusNotifications"/>
      </Terminal>
    </Terminal>
  </Terminals>
</fmiTerminalsAndIcons>
