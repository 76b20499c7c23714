// One admitted packet as the live message surgsync/SyncedFrame (msg/SyncedFrame.msg). Pure
// conversion, no node: tested without a master. Images are copied into the message as received
// (raw bgr8 or the JPEG bytes), so build one only when somebody subscribes.
#pragma once

#include <vector>

#include <surgsync/SyncedFrame.h>

#include "surgsync/online/packet.h"
#include "surgsync/recorder/stream_table.h"

namespace surgsync {
namespace online {

// `arms`: the recorded arms, in the order their ArmSample entries take.
SyncedFramePtr toSyncedFrame(const Packet& packet, const std::vector<recorder::StreamSpec>& streams,
                             const std::vector<std::string>& arms);

}  // namespace online
}  // namespace surgsync
