<?xml version="1.0" encoding="UTF-8"?>
<fmiTerminalsAndIcons fmiVersion="3.0">
  <Terminals>
    <Terminal terminalKind="org.fmi-ls-bus.network-terminal" matchingRule="org.fmi-ls-bus.transceiver"
        name="@TERMINAL@" description="CAN bus terminal">
      <TerminalMemberVariable variableKind="signal" variableName="CanChannel.Rx_Clock" memberName="Rx_Clock"/>
      <TerminalMemberVariable variableKind="signal" variableName="CanChannel.Rx_Data" memberName="Rx_Data"/>
      <TerminalMemberVariable variableKind="signal" variableName="CanChannel.Tx_Clock" memberName="Tx_Clock"/>
      <TerminalMemberVariable variableKind="signal" variableName="CanChannel.Tx_Data" memberName="Tx_Data"/>
      <Terminal terminalKind="org.fmi-ls-bus.network-terminal.configuration" name="Configuration" matchingRule="bus">
        <TerminalMemberVariable variableKind="signal" variableName="BusNotifications" memberName="BusNotifications"/>
      </Terminal>
    </Terminal>
  </Terminals>
</fmiTerminalsAndIcons>
