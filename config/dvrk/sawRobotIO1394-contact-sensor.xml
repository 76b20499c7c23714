<?xml version="1.0"?>
<!-- surgsync contact sensor inputs, sawRobotIO1394 XML (config version 5, dVRK before 2.3).
     Same facts as sawRobotIO1394-contact-sensor.json: Arduino output HIGH on contact into bits
     2, 6, 10 of board 0; Pressed="0" = active high; events on both edges. -->
<Config Version="5">
  <DigitalIn BitID="2" BoardID="0" Debounce="0.001" Name="PSM1_contact" Pressed="0" Trigger="all"/>
  <DigitalIn BitID="6" BoardID="0" Debounce="0.001" Name="PSM2_contact" Pressed="0" Trigger="all"/>
  <DigitalIn BitID="10" BoardID="0" Debounce="0.001" Name="PSM3_contact" Pressed="0" Trigger="all"/>
</Config>
