// surgsync capacitive tool-tissue contact sensor, Arduino UNO.
//
// Up to three sensors: each is a wire wrapped on an instrument (connector or rotation coupling)
// behind a 2 MOhm resistor between a send and a receive pin. The board drives one digital output
// per sensor HIGH while the instrument touches tissue; that output goes into a spare digital input
// of a dVRK controller (see README.md here for wiring and config/dvrk/ for the dVRK side).
// Over USB serial it prints one line per cycle for tuning and for surgsync's serial source:
//   t_ms,raw1..rawN,s1..sN      (N = NUM_CHANNELS; raw < 0 is a library error code)
// Requires the CapacitiveSensor library (Paul Badger / Paul Stoffregen), Library Manager.

#include <CapacitiveSensor.h>

#include "contact_logic.h"

// ---------------- configuration: edit here, then reflash ----------------
const uint8_t NUM_CHANNELS = 2;                    // sensors in use, 1..3 (PSM1, PSM2, PSM3)
const uint8_t SEND_PIN[3] = {4, 4, 4};             // shared send pin
const uint8_t RECEIVE_PIN[3] = {2, 6, 8};          // sensor side of each 2 MOhm resistor
const uint8_t OUTPUT_PIN[3] = {10, 11, 12};        // to the dVRK digital input, HIGH = contact
const uint8_t SAMPLES[3] = {10, 10, 10};           // capacitiveSensor(samples)
const long THRESHOLD[3] = {205, 205, 205};         // contact at reading >= threshold
const long HYSTERESIS[3] = {20, 20, 20};           // released at reading < threshold - hysteresis
const unsigned long TIMEOUT_MS = 50;               // per reading; library default 2000 ms would
                                                   // freeze the other channels on a broken wire
const unsigned long SERIAL_BAUD = 115200;
const uint8_t STATUS_LED_PIN = LED_BUILTIN;        // lit while any channel is in contact
// -------------------------------------------------------------------------

// Constructed for all three slots; only the first NUM_CHANNELS are ever read.
CapacitiveSensor sensors[3] = {
    CapacitiveSensor(SEND_PIN[0], RECEIVE_PIN[0]),
    CapacitiveSensor(SEND_PIN[1], RECEIVE_PIN[1]),
    CapacitiveSensor(SEND_PIN[2], RECEIVE_PIN[2]),
};
contact_logic::Channel channels[3];
long readings[3];

void setup() {
  Serial.begin(SERIAL_BAUD);
  pinMode(STATUS_LED_PIN, OUTPUT);
  for (uint8_t i = 0; i < NUM_CHANNELS; ++i) {
    // Auto-calibration off: the library would otherwise re-zero its baseline after 20 s, which
    // turns a long contact (holding tissue) into "no contact".
    sensors[i].set_CS_AutocaL_Millis(0xFFFFFFFF);
    sensors[i].set_CS_Timeout_Millis(TIMEOUT_MS);
    channels[i] = contact_logic::make_channel(THRESHOLD[i], HYSTERESIS[i]);
    pinMode(OUTPUT_PIN[i], OUTPUT);
    digitalWrite(OUTPUT_PIN[i], LOW);
  }
  Serial.print(F("# surgsync contact_sensor channels="));
  Serial.print(NUM_CHANNELS);
  Serial.println(F(" format=t_ms,raw1..rawN,s1..sN"));
}

void print_cycle(unsigned long t_ms) {
  Serial.print(t_ms);
  for (uint8_t i = 0; i < NUM_CHANNELS; ++i) {
    Serial.print(',');
    Serial.print(readings[i]);
  }
  for (uint8_t i = 0; i < NUM_CHANNELS; ++i) {
    Serial.print(',');
    Serial.print(channels[i].contact ? 1 : 0);
  }
  Serial.println();
}

void loop() {
  const unsigned long t_ms = millis();
  bool any_contact = false;
  // One sensor at a time: charging two receive pins at once couples the wires.
  for (uint8_t i = 0; i < NUM_CHANNELS; ++i) {
    readings[i] = sensors[i].capacitiveSensor(SAMPLES[i]);
    const bool contact = contact_logic::update(channels[i], readings[i]);
    digitalWrite(OUTPUT_PIN[i], contact ? HIGH : LOW);
    any_contact = any_contact || contact;
  }
  digitalWrite(STATUS_LED_PIN, any_contact ? HIGH : LOW);
  print_cycle(t_ms);
}
