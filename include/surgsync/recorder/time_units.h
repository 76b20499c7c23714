// The recorders' names for the one set of time units (surgsync/time_units.h): recorder::msToNs and
// the others are surgsync::msToNs, not a second definition. New code includes surgsync/time_units.h.
#pragma once

#include "surgsync/time_units.h"

namespace surgsync {
namespace recorder {

using surgsync::kNsPerMs;
using surgsync::kNsPerSec;
using surgsync::msToNs;
using surgsync::nsToMs;
using surgsync::nsToSec;
using surgsync::SecNsec;
using surgsync::secToNs;
using surgsync::splitNs;

}  // namespace recorder
}  // namespace surgsync
