# expect: line 5: buses.vehicle: bus spec 'vehicle=nonsense': expected INTERFACE:CHANNEL
scenario: bad_bus_spec
duration_s: 5
buses:
  vehicle: nonsense
