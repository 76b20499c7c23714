// Declarations of the CapacitiveSensor library's public API (as documented), for the compile check
// of firmware/contact_sensor in test/python/test_contact_firmware.py. The library is not packaged
// in Debian; on a lab machine install the real one from the Arduino Library Manager. Compiling
// against this header checks the sketch's syntax and types for the UNO; it is never linked.
#ifndef CapacitiveSensor_h
#define CapacitiveSensor_h

#include <Arduino.h>

class CapacitiveSensor {
 public:
  CapacitiveSensor(uint8_t sendPin, uint8_t receivePin);
  long capacitiveSensorRaw(uint8_t samples);
  long capacitiveSensor(uint8_t samples);
  void set_CS_Timeout_Millis(unsigned long timeout_millis);
  void reset_CS_AutoCal();
  void set_CS_AutocaL_Millis(unsigned long autoCal_millis);
};

#endif
